//! The colour PSF binned straight onto an image's pixel grid: the near kernel that the glare stage
//! convolves, from each band's monochromatic PSF in one step.
//!
//! Why: the glare stage reads the colour PSF only on the image's grid. At the default 40° field a 512²
//! PSF's ±0.84° window spans about 22 image pixels, so rescaling every wavelength onto the N × N PSF
//! grid ([`crate::spectral::chromatic`], one gathered sample per wavelength and PSF pixel) and then
//! averaging some 23 × 23 of those samples per image pixel (`glare::convolve::resample`) spends most of
//! a frame's colour work on samples that are summed away at once.
//!
//! Model. Each sample of a band's PSF F_b is a cell of light, the piecewise-constant reading that the
//! area-overlap resampler also gives the colour PSF's samples. At wavelength λ the pattern is
//! F_λ(x) = s²·F_b(s·x), s = λ₀/λ (Ritschel et al. 2009, *Temporal Glare*, §5), so cell (i, j) of F_b
//! lands, with all of its light (s² is the Jacobian), on a square of side 1/s reference samples, that is
//! w = q/s image pixels (q: image pixels per reference sample), centred at ((j − c)·w, (i − c)·w) from
//! the kernel's centre, c = N/2. Image pixel (a, b) of the kernel, half-width r, covers
//! [a − r − ½, a − r + ½] × [b − r − ½, b − r + ½], and wavelength λ gives it
//!   K_λ[a, b] = Σᵢⱼ β_λ(i, a)·β_λ(j, b)·F_b[i, j],
//! β_λ(i, a) the fraction of cell i's interval inside pixel a. The sum runs over λ's footprint (the
//! cells whose centres map into the reference window, [`crate::spectral::maps::AxisMap::footprint`]),
//! the light that the chromatic integrator's gains give each wavelength, so both integrators put the
//! same energy into each wavelength and differ only inside a cell (point samples of the bilinear F_b
//! against whole cells). The kernel is
//!   K = M · Σ_b Σ_{λ∈b} w_λ · K_λ(F_b / ΣF_b),
//! w_λ the sample's CIE XYZ weight, M the XYZ → linear RGB matrix, divided by its luminance (so it sums
//! to 1 as the colour PSF does).
//!
//! Cost: separable. Per wavelength and kernel row a, one row t = Σᵢ β(i, a)·F_b[i, ·] over the
//! footprint's columns (vector multiply-adds; about N² per wavelength in all), then k dot products of t
//! with β(·, b) (about k·N). At 512² and a 35-pixel kernel, at 2 threads, the stage took 10.0 ms with
//! it beside the N × N path against 9.3 ms without (`eyeglare bench`), and 5.8 ms with it alone against
//! 8.8 ms for the N × N path alone (criterion `spectral_binned` against `spectral`); for wide kernels
//! the N × N path is cheaper ([`binning_pays`]). [`binned_naive`] is the oracle: the double sum over
//! cells and pixels, one at a time.

use std::ops::Range;

use glam::DMat3;
use multiversion::multiversion;
use rayon::prelude::*;

use crate::spectral::maps::AxisMap;
use crate::spectral::spectrum::SpectralSample;

/// One wavelength's cells along an axis: for each kernel pixel, the footprint's cells that overlap it
/// and the share of each cell inside it.
#[derive(Clone, Debug)]
struct CellAxis {
    /// The sample's CIE XYZ weight.
    xyz: [f64; 3],
    /// The footprint [first, end): the source columns (and rows) this wavelength reads.
    footprint: (usize, usize),
    /// Per kernel pixel, (first cell, offset into `shares`, count).
    spans: Vec<(u32, u32, u32)>,
    /// The shares β(i, a), kernel pixel after kernel pixel, cells in increasing order.
    shares: Vec<f32>,
}

impl CellAxis {
    /// The cells of kernel pixel `a`: the first one and the shares of it and the ones after it.
    #[inline(always)]
    fn span(&self, a: usize) -> (usize, &[f32]) {
        let (first, at, len) = self.spans[a];
        (
            first as usize,
            &self.shares[at as usize..(at + len) as usize],
        )
    }
}

/// 1-D area-overlap weights: for each source sample (centred at n/2, width q in target pixels) the
/// target pixels (centred at r, width 1) it overlaps, as (first target, weights). Weights sum to 1 per
/// source sample. The resampler (`glare::convolve::resample`) takes them at q, the binned integrator
/// at each wavelength's cell width q/s: the β of the module's docs.
pub fn overlap_weights(n: usize, q: f64, r: usize) -> Vec<(usize, Vec<f32>)> {
    let c = (n / 2) as f64;
    (0..n)
        .map(|i| {
            let (a, b) = (
                (i as f64 - c - 0.5) * q + r as f64,
                (i as f64 - c + 0.5) * q + r as f64,
            );
            // Target pixel j covers [j − ½, j + ½].
            let j0 = (a + 0.5).floor().max(0.0) as usize;
            let j1 = ((b + 0.5).ceil() as usize).min(2 * r + 1);
            let w: Vec<f32> = (j0..j1.max(j0))
                .map(|j| (((j as f64 + 0.5).min(b) - (j as f64 - 0.5).max(a)).max(0.0) / q) as f32)
                .collect();
            (j0, w)
        })
        .collect()
}

impl CellAxis {
    fn new(n: usize, q: f64, r: usize, sample: &SpectralSample, reference_nm: f64) -> Self {
        let scale = reference_nm / sample.nm;
        let footprint = AxisMap::new(n, scale, sample.xyz).footprint;
        let k = 2 * r + 1;
        // Cell i's shares of the pixels it overlaps (cells q/s pixels wide), inverted: per pixel the
        // footprint's cells in increasing order, which are consecutive.
        let mut cells: Vec<Vec<(usize, f32)>> = vec![Vec::new(); k];
        let weights = overlap_weights(n, q / scale, r);
        for (i, (first, shares)) in weights.iter().enumerate() {
            if !(footprint.0..footprint.1).contains(&i) {
                continue;
            }
            for (a, &share) in (*first..).zip(shares) {
                if share > 0.0 {
                    cells[a].push((i, share));
                }
            }
        }
        let (mut spans, mut shares) = (Vec::with_capacity(k), Vec::new());
        for pixel in &cells {
            let first = pixel.first().map_or(0, |&(i, _)| i);
            spans.push((first as u32, shares.len() as u32, pixel.len() as u32));
            shares.extend(pixel.iter().map(|&(_, share)| share));
        }
        Self {
            xyz: sample.xyz.to_array(),
            footprint,
            spans,
            shares,
        }
    }
}

/// The binned colour integrator for one kernel grid: per wavelength its cells' shares along an axis,
/// the XYZ → RGB matrix, and per kernel row its accumulators and a scratch row (so that rows run in
/// parallel without allocating).
#[derive(Clone, Debug)]
pub struct BinnedChromatic {
    /// PSF side N.
    pub n: usize,
    /// Image pixels per reference PSF sample.
    pub q: f64,
    /// The kernel's half-width (side 2r + 1).
    pub r: usize,
    axes: Vec<CellAxis>,
    xyz_to_rgb: DMat3,
    /// X, Y, Z per kernel pixel (k²), summed over this frame's bands.
    xyz: Vec<[f64; 3]>,
    /// Per kernel row, the luminance the last band added to it.
    row_luminance: Vec<f64>,
    /// Per kernel row, one scratch row of N (the row t of the module's docs).
    rows: Vec<f32>,
}

impl BinnedChromatic {
    /// The integrator for PSFs of side `n` whose reference samples (`reference_nm`) span `q` image
    /// pixels, into kernels of half-width `r`, for the spectral `samples`.
    pub fn new(
        n: usize,
        q: f64,
        r: usize,
        reference_nm: f64,
        samples: &[SpectralSample],
        xyz_to_rgb: DMat3,
    ) -> Self {
        let k = 2 * r + 1;
        Self {
            n,
            q,
            r,
            axes: samples
                .iter()
                .map(|s| CellAxis::new(n, q, r, s, reference_nm))
                .collect(),
            xyz_to_rgb,
            xyz: vec![[0.0; 3]; k * k],
            row_luminance: vec![0.0; k],
            rows: vec![0.0; k * n],
        }
    }

    /// Kernel side 2r + 1.
    pub fn side(&self) -> usize {
        2 * self.r + 1
    }

    /// Starts a frame: no band added yet.
    pub fn clear(&mut self) {
        self.xyz.fill([0.0; 3]);
    }

    /// Adds the samples `band` of the band PSF `mono` (N × N, any sum) times `scale` (1/ΣF_b for a unit
    /// band) to this frame's XYZ kernel, and returns the luminance they add (Σ w_Y·K). Kernel rows run
    /// in parallel, each value one fixed sequence of additions, so the bits do not depend on the thread
    /// count.
    pub fn add_band(&mut self, band: Range<usize>, mono: &[f32], scale: f64) -> f64 {
        let (n, k) = (self.n, self.side());
        assert_eq!(mono.len(), n * n, "band PSF of {} samples", mono.len());
        let axes = &self.axes[band];
        self.xyz
            .par_chunks_mut(k)
            .zip(self.rows.par_chunks_mut(n))
            .zip(self.row_luminance.par_iter_mut())
            .enumerate()
            .for_each(|(a, ((xyz, t), luminance))| {
                *luminance = 0.0;
                for axis in axes {
                    let (first, rows) = axis.span(a);
                    if rows.is_empty() {
                        continue;
                    }
                    let columns = axis.footprint.0..axis.footprint.1;
                    weighted_rows(&mut t[columns.clone()], mono, n, first, rows, columns);
                    let w = axis.xyz.map(|v| v * scale);
                    for (b, out) in xyz.iter_mut().enumerate() {
                        let (first, shares) = axis.span(b);
                        let v = f64::from(
                            t[first..first + shares.len()]
                                .iter()
                                .zip(shares)
                                .fold(0.0f32, |acc, (&t, &s)| acc + t * s),
                        );
                        for (o, w) in out.iter_mut().zip(w) {
                            *o += w * v;
                        }
                        *luminance += w[1] * v;
                    }
                }
            });
        self.row_luminance.iter().sum()
    }

    /// This frame's kernel into `rgb` (three k² planes, overwritten): the XYZ sums turned into linear
    /// RGB, divided by `luminance` (the bands' total; all zero if it is not positive), transposed where
    /// the bands' PSFs were (`transposed`).
    pub fn finish(&self, luminance: f64, transposed: bool, rgb: &mut [Vec<f32>; 3]) {
        let k = self.side();
        let inv = if luminance > 0.0 {
            1.0 / luminance
        } else {
            0.0
        };
        for a in 0..k {
            for b in 0..k {
                let p = if transposed { b * k + a } else { a * k + b };
                let v = self.xyz_to_rgb * glam::DVec3::from_array(self.xyz[p]) * inv;
                for (plane, v) in rgb.iter_mut().zip(v.to_array()) {
                    plane[a * k + b] = v as f32;
                }
            }
        }
    }
}

/// t = Σₘ shares[m]·mono[first + m, columns] (the first row assigned, the others added in order).
#[multiversion(targets("x86_64+avx2+fma"))]
fn weighted_rows(
    t: &mut [f32],
    mono: &[f32],
    n: usize,
    first: usize,
    shares: &[f32],
    columns: Range<usize>,
) {
    for (m, &share) in shares.iter().enumerate() {
        let row = &mono[(first + m) * n + columns.start..(first + m) * n + columns.end];
        if m == 0 {
            t.iter_mut().zip(row).for_each(|(t, &f)| *t = share * f);
        } else {
            t.iter_mut().zip(row).for_each(|(t, &f)| *t += share * f);
        }
    }
}

/// Whether binning each wavelength onto a kernel of side `k` costs less than rescaling the `samples`
/// wavelengths onto the N × N grid and resampling its three planes once (a choice from the operation
/// counts): binning takes about 2(kN + k²) multiply-adds per wavelength (a cell covers one or two
/// pixels where the kernel's pixels are finer than the PSF's, and a pixel many cells where they are
/// coarser, whose sum over the pixels is the same), the N × N path N² gathered samples per wavelength
/// plus 2(kN + k²) per channel. So binning pays for kernels up to about k = 200 at N = 512 and 32
/// wavelengths, which holds at the demo's 40° (k = 35 at 540 lines, 73 at 1080) and 9° at 600 lines
/// (k = 181), not at 3° on 720 lines (k = 649), where `apply` took 15–19 ms more per frame binned.
/// Measured (criterion `kernel_paths_512_2t`, binned against the N × N stage plus resampling, at 2
/// threads): k = 35 6.3 against 9.0 ms, 151 7.1 against 9.4, 201 8.3 against 9.2, 301 11.6 against
/// 9.6; the crossover near k = 230, so the counts' 202 errs to the N × N side.
pub fn binning_pays(n: usize, k: usize, samples: usize) -> bool {
    let (n, k, s) = (n as f64, k as f64, samples as f64);
    2.0 * s * (k * n + k * k) < s * n * n + 6.0 * (k * n + k * k)
}

/// The oracle of one wavelength's kernel: K[a, b] = Σᵢⱼ β(i, a)·β(j, b)·F[i, j] over the footprint,
/// every cell against every kernel pixel, in f64, with the overlaps measured in reference samples
/// (cell i spans [(i − c − ½)/s, (i − c + ½)/s], pixel a spans [(a − r − ½)/q, (a − r + ½)/q]).
/// Row-major k².
pub fn binned_naive(
    mono: &[f32],
    n: usize,
    q: f64,
    r: usize,
    sample: &SpectralSample,
    reference_nm: f64,
) -> Vec<f64> {
    let s = reference_nm / sample.nm;
    let (f0, f1) = AxisMap::new(n, s, sample.xyz).footprint;
    let (k, c, r) = (2 * r + 1, (n / 2) as f64, r as f64);
    let share = |i: usize, a: usize| {
        let (cell_lo, cell_hi) = ((i as f64 - c - 0.5) / s, (i as f64 - c + 0.5) / s);
        let (px_lo, px_hi) = ((a as f64 - r - 0.5) / q, (a as f64 - r + 0.5) / q);
        (cell_hi.min(px_hi) - cell_lo.max(px_lo)).max(0.0) * s
    };
    let mut kernel = vec![0.0; k * k];
    for i in f0..f1 {
        for j in f0..f1 {
            let f = f64::from(mono[i * n + j]);
            for a in 0..k {
                let beta_a = share(i, a);
                if beta_a == 0.0 {
                    continue;
                }
                for b in 0..k {
                    kernel[a * k + b] += beta_a * share(j, b) * f;
                }
            }
        }
    }
    kernel
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;

    /// A lopsided N × N plane (so that a wrong row, column or share shows).
    fn plane(n: usize) -> Vec<f32> {
        (0..n * n)
            .map(|i| ((i * 7919 % 1013) as f32 / 1013.0).powi(3) + 0.01)
            .collect()
    }

    fn sample(nm: f64) -> SpectralSample {
        SpectralSample {
            nm,
            xyz: DVec3::new(0.3, 0.5, 0.2),
        }
    }

    /// The half-width that holds every cell of an N-grid at `q` for scales down to `s_min`.
    fn reach(n: usize, q: f64, s_min: f64) -> usize {
        ((n as f64 / 2.0 + 0.5) * q / s_min + 0.5).ceil() as usize
    }

    #[test]
    fn each_wavelength_is_its_naive_double_sum() {
        let n = 48;
        let mono = plane(n);
        // Cells of a quarter to two and a half kernel pixels, shorter and longer than the reference.
        for (q, nm) in [
            (0.3, 430.0),
            (0.3, 700.0),
            (0.9, 560.0),
            (2.2, 450.0),
            (0.07, 650.0),
        ] {
            let r = reach(n, q, 430.0 / 560.0);
            let mut binned = BinnedChromatic::new(n, q, r, 560.0, &[sample(nm)], DMat3::IDENTITY);
            binned.clear();
            binned.add_band(0..1, &mono, 1.0);
            let oracle = binned_naive(&mono, n, q, r, &sample(nm), 560.0);
            let peak = oracle.iter().cloned().fold(0.0, f64::max);
            for (p, (got, want)) in binned.xyz.iter().zip(&oracle).enumerate() {
                for (c, w) in [0.3, 0.5, 0.2].into_iter().enumerate() {
                    assert!(
                        (got[c] - w * want).abs() < 2e-6 * peak,
                        "q {q}, {nm} nm, pixel {p}, channel {c}: {} against {}",
                        got[c],
                        w * want
                    );
                }
            }
        }
    }

    #[test]
    fn each_wavelength_carries_its_footprint_energy() {
        let n = 64;
        let mono = plane(n);
        for nm in [400.0, 500.0, 560.0, 620.0, 760.0] {
            let s = sample(nm);
            let q = 0.17;
            let r = reach(n, q, 400.0 / 560.0);
            let mut binned = BinnedChromatic::new(n, q, r, 560.0, &[s], DMat3::IDENTITY);
            binned.clear();
            let luminance = binned.add_band(0..1, &mono, 1.0);
            let map = AxisMap::new(n, 560.0 / nm, s.xyz);
            let footprint = crate::spectral::maps::footprint_energy(&map, &mono, n);
            assert!(
                (luminance / (0.5 * footprint) - 1.0).abs() < 1e-5,
                "{nm} nm: {luminance} against {}",
                0.5 * footprint
            );
        }
    }

    #[test]
    fn a_transposed_band_gives_the_transposed_kernel_and_rows_change_no_bit() {
        let n = 40;
        let mono = plane(n);
        let transposed: Vec<f32> = (0..n * n).map(|p| mono[(p % n) * n + p / n]).collect();
        let samples = [sample(450.0), sample(600.0)];
        let kernel = |plane: &[f32], flip: bool, threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut binned = BinnedChromatic::new(n, 0.4, 12, 560.0, &samples, DMat3::IDENTITY);
            binned.clear();
            let luminance = pool.install(|| binned.add_band(0..2, plane, 0.5));
            let mut rgb = [
                vec![0f32; 25 * 25],
                vec![0f32; 25 * 25],
                vec![0f32; 25 * 25],
            ];
            binned.finish(luminance, flip, &mut rgb);
            rgb.concat()
        };
        let straight = kernel(&mono, false, 1);
        let back = kernel(&transposed, true, 1);
        let err = straight
            .iter()
            .zip(&back)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f32::max);
        assert!(err < 1e-6, "transposed kernel off by {err}");
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&straight), bits(&kernel(&mono, false, 2)));
        let y: f32 = straight[25 * 25..2 * 25 * 25].iter().sum();
        assert!((y - 1.0).abs() < 1e-5, "luminance {y}");
    }
}
