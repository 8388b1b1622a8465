//! The chromatic PSF from one monochromatic PSF (Ritschel et al. 2009 §5; MODEL.md §4).
//!
//! The mono PSF F₀ is computed at λ₀ on an angular grid of spacing λ₀/L. At λ the pattern is
//!   F_λ(x) = s²·F₀(s·x),   s = λ₀/λ,
//! with x measured from the centre sample (N/2, N/2): longer wavelengths give larger patterns, and the s²
//! factor conserves energy. Samples with s·x outside the grid are zero (for λ < λ₀ that is the part of the
//! window beyond the aperture's Nyquist angle λ/(2Δ), which the exact transform also leaves out).
//! The colour PSF sums these with the spectral samples' XYZ weights and converts to linear RGB:
//!   RGB(x) = M · Σᵢ wᵢ gᵢ sᵢ² F₀(sᵢ x).
//!
//! Interpolation: bilinear point samples of F₀ (the same point-sampling convention as the exact chirp-z
//! transform), separable: each output row blends its two source rows once (contiguous, vectorisable), then
//! each output column gathers from that blended row. Point samples of a pattern whose core spans a few
//! samples do not sum to its energy (s² Σₖ F₀(s k) ≠ Σ F₀), which would tint white light; so each
//! wavelength gets the gain gᵢ = (energy of F₀ inside the footprint it maps into the window) / (sum of its
//! point samples). The sum of its samples is the separable quadratic form Σᵢⱼ F₀[i, j] A(i) A(j), with
//! A(j) the total bilinear weight each source index receives; the footprint energy is a box sum of F₀.
//! Then every wavelength's PSF carries exactly its share of energy, and white light stays white up to the
//! light that leaves the window. The index tables are made once. [`rescale_naive`] is the slow oracle (one
//! bilinear sample per pixel and wavelength, gains from a direct sum).

use glam::{DMat3, DVec3};
use rayon::prelude::*;

use crate::spectrum::SpectralSample;

/// Where output index k samples the source along one axis for one wavelength.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisMap {
    /// Scale s = λ₀/λ.
    pub scale: f64,
    /// XYZ weight times s², per channel.
    pub weight: [f32; 3],
    /// First output index with a valid source sample.
    pub lo: usize,
    /// One past the last valid output index.
    pub hi: usize,
    /// Lower source index per output index (valid in lo..hi).
    pub index: Vec<u32>,
    /// Fraction toward index + 1 per output index.
    pub frac: Vec<f32>,
    /// Total bilinear weight A(j) each source index receives over all outputs.
    pub received: Vec<f32>,
}

impl AxisMap {
    /// The map for a grid of side `n` and scale `s`.
    pub fn new(n: usize, scale: f64, xyz: DVec3) -> Self {
        let c = (n / 2) as f64;
        let mut index = vec![0u32; n];
        let mut frac = vec![0f32; n];
        let mut received = vec![0f32; n];
        let (mut lo, mut hi) = (n, 0);
        for k in 0..n {
            let x = c + scale * (k as f64 - c);
            if x < 0.0 || x > (n - 1) as f64 {
                continue;
            }
            let i = (x.floor() as usize).min(n - 2);
            let f = x - i as f64;
            index[k] = i as u32;
            frac[k] = f as f32;
            received[i] += (1.0 - f) as f32;
            received[i + 1] += f as f32;
            lo = lo.min(k);
            hi = hi.max(k + 1);
        }
        let s2 = scale * scale;
        let weight = [
            (xyz.x * s2) as f32,
            (xyz.y * s2) as f32,
            (xyz.z * s2) as f32,
        ];
        Self {
            scale,
            weight,
            lo: lo.min(hi),
            hi,
            index,
            frac,
            received,
        }
    }

    /// The source index range [first, last] this map reads (empty maps read nothing).
    pub fn source_range(&self) -> Option<(usize, usize)> {
        (self.lo < self.hi).then(|| {
            (
                self.index[self.lo] as usize,
                self.index[self.hi - 1] as usize + 1,
            )
        })
    }
}

/// A dot product with eight independent accumulators (so it vectorises).
#[inline]
pub fn dot8(a: &[f32], b: &[f32]) -> f32 {
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f32 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    let mut acc = [0f32; 8];
    for (x, y) in ca.zip(cb) {
        for l in 0..8 {
            acc[l] += x[l] * y[l];
        }
    }
    acc.iter().sum::<f32>() + tail
}

/// The summed-area table of an N × N plane: `sat[(i)(n + 1) + j]` = Σ of rows < i, columns < j.
pub fn summed_area(plane: &[f32], n: usize, sat: &mut [f64]) {
    let w = n + 1;
    sat[..w].fill(0.0);
    for i in 0..n {
        let mut run = 0.0f64;
        sat[(i + 1) * w] = 0.0;
        for j in 0..n {
            run += f64::from(plane[i * n + j]);
            sat[(i + 1) * w + j + 1] = sat[i * w + j + 1] + run;
        }
    }
}

/// The energy gain of one wavelength: footprint energy over the sum of its point samples (1 if empty).
/// `sat` is the summed-area table of `mono` (see [`summed_area`]).
pub fn energy_gain(map: &AxisMap, mono: &[f32], n: usize, sat: &[f64]) -> f64 {
    let Some((first, last)) = map.source_range() else {
        return 1.0;
    };
    // Footprint: the source samples inside the window [−½, N − ½] mapped by x ↦ c + s(x − c).
    let c = (n / 2) as f64;
    let edge_lo = (c + map.scale * (-0.5 - c)).max(-0.5);
    let edge_hi = (c + map.scale * ((n - 1) as f64 + 0.5 - c)).min(n as f64 - 0.5);
    let box_lo = edge_lo.ceil().max(0.0) as usize;
    let box_hi = (edge_hi.floor().max(0.0) as usize).min(n - 1) + 1;
    let w = n + 1;
    let footprint = sat[box_hi * w + box_hi] - sat[box_lo * w + box_hi] - sat[box_hi * w + box_lo]
        + sat[box_lo * w + box_lo];
    // Sum of the point samples: Σᵢⱼ F₀[i, j] A(i) A(j), times s² (the weights carry s²).
    let received = &map.received[first..=last];
    let mut sampled = 0.0f64;
    for i in first..=last {
        let a = map.received[i];
        if a != 0.0 {
            sampled +=
                f64::from(a) * f64::from(dot8(&mono[i * n + first..=i * n + last], received));
        }
    }
    let sampled = sampled * map.scale * map.scale;
    if sampled > 0.0 {
        footprint / sampled
    } else {
        1.0
    }
}

/// The scaled chromatic integrator: per-wavelength maps and the XYZ → RGB matrix, made once.
#[derive(Clone, Debug)]
pub struct ScaledChromatic {
    /// Grid side N.
    pub n: usize,
    /// One map per spectral sample.
    pub maps: Vec<AxisMap>,
    /// XYZ → linear RGB.
    pub xyz_to_rgb: [[f32; 3]; 3],
    /// This frame's per-wavelength XYZ weights including the energy gain.
    gains: Vec<[f32; 3]>,
    /// Summed-area table of this frame's mono PSF, (N + 1)².
    sat: Vec<f64>,
    /// Per output row a blended source row and a gathered row (2N × N), so rows run in parallel
    /// without allocating.
    blend: Vec<f32>,
}

impl ScaledChromatic {
    /// Builds the maps for `samples` at reference wavelength `reference_nm`.
    pub fn new(n: usize, reference_nm: f64, samples: &[SpectralSample], xyz_to_rgb: DMat3) -> Self {
        let maps: Vec<AxisMap> = samples
            .iter()
            .map(|s| AxisMap::new(n, reference_nm / s.nm, s.xyz))
            .collect();
        let m = xyz_to_rgb.transpose().to_cols_array_2d();
        let xyz_to_rgb = m.map(|row| row.map(|v| v as f32));
        let gains = vec![[0.0; 3]; maps.len()];
        Self {
            n,
            maps,
            xyz_to_rgb,
            gains,
            sat: vec![0.0; (n + 1) * (n + 1)],
            blend: vec![0.0; 2 * n * n],
        }
    }

    /// Sums the rescaled `mono` PSF into `rgb` (three N × N planes, overwritten). Rows run in parallel.
    pub fn integrate(&mut self, mono: &[f32], rgb: &mut [Vec<f32>; 3]) {
        let n = self.n;
        // Per-wavelength energy gains (parallel over wavelengths; deterministic: each is one sum).
        summed_area(mono, n, &mut self.sat);
        let sat = &self.sat;
        self.gains
            .par_iter_mut()
            .zip(&self.maps)
            .for_each(|(g, map)| {
                let gain = energy_gain(map, mono, n, sat);
                *g = map.weight.map(|w| (f64::from(w) * gain) as f32);
            });
        let (maps, weights, m) = (&self.maps, &self.gains, &self.xyz_to_rgb);
        let [r_out, g_out, b_out] = rgb;
        // R, G and B rows accumulate X, Y and Z, converted in place at the end of each row.
        r_out
            .par_chunks_mut(n)
            .zip(g_out.par_chunks_mut(n))
            .zip(b_out.par_chunks_mut(n))
            .zip(self.blend.par_chunks_mut(2 * n))
            .enumerate()
            .for_each(|(row, (((x, y), z), scratch))| {
                integrate_row(row, n, mono, maps, weights, m, [x, y, z], scratch);
            });
    }
}

/// One output row of [`ScaledChromatic::integrate`]: every wavelength's bilinear sample of `mono`
/// accumulated as XYZ into `xyz` (three rows of N), then converted to RGB in place. `scratch` (2N) holds
/// the vertically blended source row and the gathered row. Dispatches to an AVX2 build of the same code
/// where the CPU has it (the same operations in the same order, so the same bits: Rust never fuses a
/// multiply and an add on its own).
#[allow(clippy::too_many_arguments, unsafe_code)]
fn integrate_row(
    row: usize,
    n: usize,
    mono: &[f32],
    maps: &[AxisMap],
    weights: &[[f32; 3]],
    m: &[[f32; 3]; 3],
    xyz: [&mut [f32]; 3],
    scratch: &mut [f32],
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2 (checked above).
        unsafe { integrate_row_avx2(row, n, mono, maps, weights, m, xyz, scratch) };
        return;
    }
    integrate_row_body(row, n, mono, maps, weights, m, xyz, scratch);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
fn integrate_row_avx2(
    row: usize,
    n: usize,
    mono: &[f32],
    maps: &[AxisMap],
    weights: &[[f32; 3]],
    m: &[[f32; 3]; 3],
    xyz: [&mut [f32]; 3],
    scratch: &mut [f32],
) {
    integrate_row_body(row, n, mono, maps, weights, m, xyz, scratch);
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn integrate_row_body(
    row: usize,
    n: usize,
    mono: &[f32],
    maps: &[AxisMap],
    weights: &[[f32; 3]],
    m: &[[f32; 3]; 3],
    xyz: [&mut [f32]; 3],
    scratch: &mut [f32],
) {
    let [xs, ys, zs] = xyz;
    xs.fill(0.0);
    ys.fill(0.0);
    zs.fill(0.0);
    let (blend, gathered) = scratch.split_at_mut(n);
    for (map, &[wx, wy, wz]) in maps.iter().zip(weights) {
        if row < map.lo || row >= map.hi {
            continue;
        }
        // Vertical: blend the two source rows over the columns this wavelength reads.
        let i0 = map.index[row] as usize;
        let fy = map.frac[row];
        let (j_lo, j_hi) = (
            map.index[map.lo] as usize,
            map.index[map.hi - 1] as usize + 2,
        );
        let top = &mono[i0 * n + j_lo..i0 * n + j_hi];
        let bottom = &mono[(i0 + 1) * n + j_lo..(i0 + 1) * n + j_hi];
        for ((out, &a), &b) in blend[j_lo..j_hi].iter_mut().zip(top).zip(bottom) {
            *out = a + fy * (b - a);
        }
        // Horizontal: gather along the blended row, then accumulate X, Y, Z over contiguous runs.
        let (lo, hi) = (map.lo, map.hi);
        for ((v, &j), &f) in gathered[lo..hi]
            .iter_mut()
            .zip(&map.index[lo..hi])
            .zip(&map.frac[lo..hi])
        {
            let j = j as usize;
            let (b0, b1) = (blend[j], blend[j + 1]);
            *v = b0 + f * (b1 - b0);
        }
        for (((x, y), z), &v) in xs[lo..hi]
            .iter_mut()
            .zip(&mut ys[lo..hi])
            .zip(&mut zs[lo..hi])
            .zip(&gathered[lo..hi])
        {
            *x += wx * v;
            *y += wy * v;
            *z += wz * v;
        }
    }
    for ((r, g), b) in xs.iter_mut().zip(ys.iter_mut()).zip(zs.iter_mut()) {
        let (x, y, z) = (*r, *g, *b);
        *r = m[0][0] * x + m[0][1] * y + m[0][2] * z;
        *g = m[1][0] * x + m[1][1] * y + m[1][2] * z;
        *b = m[2][0] * x + m[2][1] * y + m[2][2] * z;
    }
}

/// The oracle: one bilinear sample of the mono PSF per output pixel and wavelength, in f64, each wavelength
/// scaled so its samples sum to the mono PSF's energy inside its footprint; returns XYZ.
pub fn rescale_naive(
    mono: &[f32],
    n: usize,
    reference_nm: f64,
    samples: &[SpectralSample],
) -> [Vec<f64>; 3] {
    let c = (n / 2) as f64;
    let mut xyz = [vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n * n]];
    let at = |r: usize, k: usize| f64::from(mono[r * n + k]);
    for s in samples {
        let scale = reference_nm / s.nm;
        let mut plane = vec![0.0; n * n];
        for row in 0..n {
            for col in 0..n {
                let (y, x) = (c + scale * (row as f64 - c), c + scale * (col as f64 - c));
                if x < 0.0 || y < 0.0 || x > (n - 1) as f64 || y > (n - 1) as f64 {
                    continue;
                }
                let (i, j) = (
                    (y.floor() as usize).min(n - 2),
                    (x.floor() as usize).min(n - 2),
                );
                let (fy, fx) = (y - i as f64, x - j as f64);
                plane[row * n + col] = scale
                    * scale
                    * ((1.0 - fy) * ((1.0 - fx) * at(i, j) + fx * at(i, j + 1))
                        + fy * ((1.0 - fx) * at(i + 1, j) + fx * at(i + 1, j + 1)));
            }
        }
        // Footprint: source samples whose position lies inside the window mapped back by 1/s.
        let inside = |k: usize| {
            let out = c + (k as f64 - c) / scale;
            (-0.5..=n as f64 - 0.5).contains(&out)
        };
        let mut footprint = 0.0;
        for i in (0..n).filter(|&i| inside(i)) {
            for j in (0..n).filter(|&j| inside(j)) {
                footprint += at(i, j);
            }
        }
        let sampled: f64 = plane.iter().sum();
        let gain = if sampled > 0.0 {
            footprint / sampled
        } else {
            1.0
        };
        for (i, v) in plane.iter().enumerate() {
            xyz[0][i] += s.xyz.x * gain * v;
            xyz[1][i] += s.xyz.y * gain * v;
            xyz[2][i] += s.xyz.z * gain * v;
        }
    }
    xyz
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_dispatched_row_has_the_bits_of_the_portable_row() {
        let n = 96;
        let mono: Vec<f32> = (0..n * n)
            .map(|i| ((i * 7919 % 1013) as f32 / 1013.0).powi(3))
            .collect();
        let maps: Vec<AxisMap> = (0..16)
            .map(|i| AxisMap::new(n, 0.7 + 0.04 * i as f64, DVec3::new(0.3, 0.5, 0.2)))
            .collect();
        let weights: Vec<[f32; 3]> = (0..16).map(|i| [0.1 * i as f32, 0.2, 0.05]).collect();
        let m = [[3.2, -1.5, -0.5], [-0.97, 1.88, 0.04], [0.06, -0.2, 1.06]];
        for row in [0, 13, 48, 95] {
            let mut a = vec![vec![0f32; n]; 3];
            let mut b = vec![vec![0f32; n]; 3];
            let (mut sa, mut sb) = (vec![0f32; 2 * n], vec![0f32; 2 * n]);
            let [a0, a1, a2] = &mut a[..] else {
                unreachable!()
            };
            integrate_row(row, n, &mono, &maps, &weights, &m, [a0, a1, a2], &mut sa);
            let [b0, b1, b2] = &mut b[..] else {
                unreachable!()
            };
            integrate_row_body(row, n, &mono, &maps, &weights, &m, [b0, b1, b2], &mut sb);
            for c in 0..3 {
                assert!(
                    a[c].iter()
                        .zip(&b[c])
                        .all(|(x, y)| x.to_bits() == y.to_bits()),
                    "row {row}, channel {c}"
                );
            }
        }
    }

    #[test]
    fn gains_make_each_wavelength_keep_its_energy() {
        // A narrow Gaussian core (1.2 samples): point samples alone miss its energy by a few per cent.
        let n = 64;
        let c = 32.0;
        let mut mono: Vec<f32> = (0..n * n)
            .map(|i| {
                let (r, k) = ((i / n) as f64 - c, (i % n) as f64 - c);
                (-(r * r + k * k) / (2.0 * 1.2 * 1.2)).exp() as f32
            })
            .collect();
        let total: f32 = mono.iter().sum();
        mono.iter_mut().for_each(|v| *v /= total);
        for s in [0.75, 0.9, 1.1, 1.5] {
            let map = AxisMap::new(n, s, DVec3::new(0.0, 1.0, 0.0));
            let mut sat = vec![0.0; (n + 1) * (n + 1)];
            summed_area(&mono, n, &mut sat);
            let gain = energy_gain(&map, &mono, n, &sat);
            let mut sum = 0.0f64;
            for row in map.lo..map.hi {
                for k in map.lo..map.hi {
                    let (i, j) = (map.index[row] as usize, map.index[k] as usize);
                    let (fy, fx) = (f64::from(map.frac[row]), f64::from(map.frac[k]));
                    let at = |a: usize, b: usize| f64::from(mono[a * n + b]);
                    sum += (1.0 - fy) * ((1.0 - fx) * at(i, j) + fx * at(i, j + 1))
                        + fy * ((1.0 - fx) * at(i + 1, j) + fx * at(i + 1, j + 1));
                }
            }
            let energy = sum * s * s * gain;
            assert!(
                (energy - 1.0).abs() < 1e-4,
                "s {s}: energy {energy} (gain {gain})"
            );
        }
    }
}
