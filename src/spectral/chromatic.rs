//! The chromatic PSF from one monochromatic PSF (Ritschel et al. 2009, *Temporal Glare*, §5).
//! With the eye's chromatic aberration each band of wavelengths has its own monochromatic PSF, summed
//! by [`ScaledChromatic::accumulate_bands`] (see [`crate::spectral::lca`]); the rule below holds per band.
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
//! light that leaves the window. The index tables are made once. [`crate::spectral::naive::rescale_naive`]
//! is the slow oracle (one bilinear sample per pixel and wavelength, gains from a direct sum);
//! [`crate::spectral::maps::sampled_energy`] and [`crate::spectral::maps::footprint_energy`] are the
//! one-at-a-time oracles of the per-frame sums.
//!
//! Normalisation: with the gains, wavelength i adds exactly wᵢ,Y·(footprint energy) of luminance, so the
//! weights are divided by the total before any pixel is written: the colour PSF's luminance sums to 1
//! without a pass over the planes.

use glam::DMat3;
use rayon::prelude::*;

use crate::spectral::backend::{RowBackend, sampled_energies};
use crate::spectral::maps::{AxisMap, Footprints, energy_gain};
use crate::spectral::rows::{BLEND_PAD, xyz_to_rgb_in_place};
use crate::spectral::spectrum::SpectralSample;

/// The scaled chromatic integrator: per-wavelength maps and the XYZ → RGB matrix, made once.
#[derive(Clone, Debug)]
pub struct ScaledChromatic {
    /// Grid side N.
    pub n: usize,
    /// One map per spectral sample.
    pub maps: Vec<AxisMap>,
    /// XYZ → linear RGB.
    pub xyz_to_rgb: [[f32; 3]; 3],
    /// This frame's per-wavelength XYZ weights including the energy gain and the normalisation.
    gains: Vec<[f32; 3]>,
    /// Per wavelength, this frame's sum of point samples Σ F₀ A A.
    sampled: Vec<f64>,
    /// Per wavelength, this frame's footprint energy.
    footprints: Vec<f64>,
    /// Per row and wavelength, the terms of the sampled energies (N × wavelengths).
    terms: Vec<f64>,
    /// The footprint sums' tables.
    boxes: Footprints,
    /// The build of the row loops, picked once in [`ScaledChromatic::new`].
    pub backend: RowBackend,
    /// Per output row a blended source row, padded by [`BLEND_PAD`] ((N + 32) × N), so rows run in
    /// parallel without allocating.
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
        let boxes = Footprints::new(n, &maps);
        Self {
            n,
            backend: RowBackend::detect(),
            sampled: vec![0.0; maps.len()],
            footprints: vec![0.0; maps.len()],
            terms: vec![0.0; n * maps.len()],
            boxes,
            maps,
            xyz_to_rgb,
            gains,
            blend: vec![0.0; (n + BLEND_PAD) * n],
        }
    }

    /// Sums the rescaled `mono` PSF into `rgb` (three N × N planes, overwritten), normalised so that its
    /// luminance sums to 1 (all zero if `mono` is). Rows run in parallel.
    ///
    /// The normalisation is folded into the weights: with the gains, wavelength i adds exactly
    /// Yᵢ = wᵢ,Y gᵢ sᵢ² Σ F₀ A A of luminance (the Y row of RGB → XYZ undoes M), so the weights are divided
    /// by Σᵢ Yᵢ before any pixel is touched.
    pub fn integrate(&mut self, mono: &[f32], rgb: &mut [Vec<f32>; 3]) {
        let all = 0..self.maps.len();
        let luminance = self.gains(all.clone(), mono, 1.0, None);
        if luminance > 0.0 {
            for g in &mut self.gains {
                *g = g.map(|w| (f64::from(w) / luminance) as f32);
            }
        }
        let m = self.xyz_to_rgb;
        self.rows(&[(all, mono)], rgb, Some(&m));
    }

    /// Sets this frame's gains of the wavelengths `band` for their band's PSF `mono`, whose sum is
    /// `total`, and returns the luminance they carry: Σᵢ wᵢ,Y·(footprint energy)ᵢ of the unit-sum PSF
    /// mono/total, so bands weigh what their wavelengths carry (see [`crate::spectral::lca`]). The
    /// normalisation is folded into the gains (the footprint and sampled energies are linear in the
    /// PSF, their ratio is not changed by it), so the plane is not divided. The gains stay set, per
    /// sample, until [`ScaledChromatic::accumulate_bands`] adds the band.
    pub fn band_gains(&mut self, band: std::ops::Range<usize>, mono: &[f32], total: f64) -> f64 {
        let scale = if total > 0.0 { 1.0 / total } else { 0.0 };
        self.gains(band, mono, scale, Some(total))
    }

    /// Copies the gains of the wavelengths `band` that `other` (an integrator of the same samples) set
    /// with [`ScaledChromatic::band_gains`], so that a band transformed in another lane is added here.
    pub fn take_gains(&mut self, other: &Self, band: std::ops::Range<usize>) {
        self.gains[band.clone()].copy_from_slice(&other.gains[band]);
    }

    /// Adds each band of `parts` (its samples and its PSF, whose gains are set) rescaled to its
    /// wavelengths to the XYZ planes `xyz`, unnormalised, in one pass over the rows: each output row
    /// takes every band's wavelengths in turn while it is in cache, so the planes are read and written
    /// once per batch of bands rather than once per band. Empty ranges are skipped. After the last band,
    /// [`ScaledChromatic::finish_bands`] converts and normalises.
    pub fn accumulate_bands(
        &mut self,
        parts: &[(std::ops::Range<usize>, &[f32])],
        xyz: &mut [Vec<f32>; 3],
    ) {
        self.rows(parts, xyz, None);
    }

    /// Turns the XYZ planes summed by [`ScaledChromatic::accumulate_bands`] into RGB in place, divided by
    /// the bands' total luminance (all zero stays zero).
    pub fn finish_bands(&self, planes: &mut [Vec<f32>; 3], luminance: f64) {
        let inv = if luminance > 0.0 {
            (1.0 / luminance) as f32
        } else {
            0.0
        };
        let (n, m) = (self.n, &self.xyz_to_rgb);
        let [xs, ys, zs] = planes;
        xs.par_chunks_mut(n)
            .zip(ys.par_chunks_mut(n))
            .zip(zs.par_chunks_mut(n))
            .for_each(|((xs, ys), zs)| xyz_to_rgb_in_place(m, inv, [xs, ys, zs]));
    }

    /// This frame's energy gains of the wavelengths `band` for `mono` (the quadratic forms in parallel
    /// over wavelengths; deterministic: each is one fixed sum) into their weights times `scale`
    /// (the PSF's normalisation); returns the luminance they carry, Σ wY·footprint·scale. With `total`
    /// (the plane's sum, which the transform's power pass gives) a band whose footprints are all the
    /// whole plane (every s ≥ 1: λ ≤ λ₀) takes it as their energy instead of a pass over the plane.
    fn gains(
        &mut self,
        band: std::ops::Range<usize>,
        mono: &[f32],
        scale: f64,
        total: Option<f64>,
    ) -> f64 {
        let n = self.n;
        let maps = &self.maps[band.clone()];
        match total {
            Some(total) if maps.iter().all(|m| m.footprint == (0, n)) => {
                self.footprints[band.clone()].fill(total)
            }
            _ => self.boxes.energies(
                mono,
                n,
                &self.maps,
                band.clone(),
                &mut self.footprints[band.clone()],
            ),
        }
        sampled_energies(
            self.backend,
            mono,
            n,
            maps,
            &mut self.terms[..n * band.len()],
            &mut self.sampled[band.clone()],
        );
        let mut luminance = 0.0f64;
        for (((g, map), &sampled), &footprint) in self.gains[band.clone()]
            .iter_mut()
            .zip(maps)
            .zip(&self.sampled[band.clone()])
            .zip(&self.footprints[band])
        {
            let gain = energy_gain(map, sampled, footprint) * scale;
            *g = map.weight.map(|w| (f64::from(w) * gain) as f32);
            // With its gain each wavelength carries wY times its footprint energy (times the scale).
            luminance += f64::from(g[1]) * sampled;
        }
        luminance
    }

    /// The rows of each part's wavelengths (their band's samples and PSF) into `planes`: RGB overwritten
    /// with `m` (one part), or XYZ added without, part after part in each row.
    fn rows(
        &mut self,
        parts: &[(std::ops::Range<usize>, &[f32])],
        planes: &mut [Vec<f32>; 3],
        m: Option<&[[f32; 3]; 3]>,
    ) {
        assert!(m.is_none() || parts.len() == 1, "RGB rows take one part");
        let n = self.n;
        let (maps, weights, backend) = (&self.maps, &self.gains, self.backend);
        let [r_out, g_out, b_out] = planes;
        // R, G and B rows accumulate X, Y and Z (converted in place at the end of each row with `m`).
        r_out
            .par_chunks_mut(n)
            .zip(g_out.par_chunks_mut(n))
            .zip(b_out.par_chunks_mut(n))
            .zip(self.blend.par_chunks_mut(n + BLEND_PAD))
            .enumerate()
            .for_each(|(row, (((x, y), z), scratch))| {
                for (band, mono) in parts {
                    backend.integrate_row(
                        row,
                        n,
                        mono,
                        &maps[band.clone()],
                        &weights[band.clone()],
                        m,
                        [&mut *x, &mut *y, &mut *z],
                        scratch,
                    );
                }
            });
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::spectral::maps::{energy_gain, footprint_energy, sampled_energy};
    use crate::spectral::rows::{Portable, RowGather, integrate_row_body, sampled_row_terms};
    #[cfg(target_arch = "x86_64")]
    use crate::spectral::simd;

    /// An N × N plane of scattered values in [0, 1), raised to `power` (lopsided, so that a wrong row,
    /// column or weight shows).
    fn test_plane(n: usize, power: i32) -> Vec<f32> {
        (0..n * n)
            .map(|i| ((i * 7919 % 1013) as f32 / 1013.0).powi(power))
            .collect()
    }

    /// One row through `integrate_row_body` with the given gather.
    fn row_with<G: RowGather>(
        g: G,
        row: usize,
        n: usize,
        mono: &[f32],
        maps: &[AxisMap],
    ) -> Vec<u32> {
        let weights: Vec<[f32; 3]> = (0..maps.len())
            .map(|i| [0.1 * i as f32, 0.2, 0.05])
            .collect();
        let m = [[3.2, -1.5, -0.5], [-0.97, 1.88, 0.04], [0.06, -0.2, 1.06]];
        let mut out = vec![vec![0f32; n]; 3];
        let mut scratch = vec![0f32; n + BLEND_PAD];
        let [a, b, c] = &mut out[..] else {
            unreachable!()
        };
        integrate_row_body(
            g,
            row,
            n,
            mono,
            maps,
            &weights,
            Some(&m),
            [a, b, c],
            &mut scratch,
        );
        out.concat().iter().map(|v| v.to_bits()).collect()
    }

    #[test]
    fn every_simd_row_has_the_bits_of_the_portable_row() {
        let n = 96;
        let mono = test_plane(n, 3);
        // Visible scales 0.7 … 1.3, and 2.2 … 2.5, whose sources spread past a 32-sample window (the
        // AVX-512 build's portable fallback).
        let maps: Vec<AxisMap> = (0..16)
            .map(|i| 0.7 + 0.04 * i as f64)
            .chain([2.2, 2.5])
            .map(|s| AxisMap::new(n, s, DVec3::new(0.3, 0.5, 0.2)))
            .collect();
        let mut tried = vec!["portable"];
        for row in [0, 13, 48, 95] {
            let portable = row_with(Portable, row, n, &mono, &maps);
            #[cfg(target_arch = "x86_64")]
            {
                if let Some(g) = simd::Avx2::detect() {
                    assert_eq!(
                        portable,
                        row_with(g, row, n, &mono, &maps),
                        "AVX2, row {row}"
                    );
                    tried.push("avx2");
                }
                if let Some(g) = simd::Avx512::detect() {
                    assert_eq!(
                        portable,
                        row_with(g, row, n, &mono, &maps),
                        "AVX-512, row {row}"
                    );
                    tried.push("avx512");
                }
            }
            assert!(portable.iter().any(|&b| b != 0), "row {row} is empty");
        }
        tried.sort();
        tried.dedup();
        eprintln!("builds compared with the portable row: {tried:?}");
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
            let gain = energy_gain(
                &map,
                sampled_energy(&map, &mono, n),
                footprint_energy(&map, &mono, n),
            );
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

    #[test]
    fn a_band_whose_footprints_are_the_plane_takes_the_planes_sum() {
        use crate::spectral::spectrum::{Spectrum, spectral_samples};
        let n = 64;
        let mono = test_plane(n, 2);
        let total: f64 = mono.iter().map(|&v| f64::from(v)).sum();
        // 450–575 nm against 575 nm: s ≥ 1, every footprint the whole plane; 600–700 nm: s < 1.
        let nm = [450.0, 500.0, 575.0, 600.0, 650.0, 700.0];
        let samples = spectral_samples(&Spectrum::EqualEnergy, &nm);
        let mut scaled = ScaledChromatic::new(n, 575.0, &samples, DMat3::IDENTITY);
        for band in [0..3, 3..6] {
            let whole = band.start == 0;
            for m in &scaled.maps[band.clone()] {
                assert_eq!(m.footprint == (0, n), whole, "s {}", m.scale);
            }
            scaled.gains(band.clone(), &mono, 1.0, None);
            let boxes = scaled.footprints[band.clone()].to_vec();
            let luminance = scaled.band_gains(band.clone(), &mono, total);
            for (fast, direct) in scaled.footprints[band.clone()].iter().zip(&boxes) {
                assert!(
                    (fast - direct).abs() <= 1e-12 * direct,
                    "{fast} against {direct}"
                );
            }
            assert!(luminance > 0.0);
        }
    }

    #[test]
    fn footprint_sums_match_the_direct_sums() {
        // Lopsided content, so that a wrong row or edge shows; scales on both sides of 1 and repeated ones.
        let n = 80;
        let mono: Vec<f32> = (0..n * n)
            .map(|i| ((i * 2654435761usize) % 9973) as f32 / 9973.0 * (1.0 + (i % n) as f32))
            .collect();
        let maps: Vec<AxisMap> = [0.62, 0.75, 0.75, 0.98, 1.0, 1.07, 1.33, 1.9]
            .iter()
            .map(|&s| AxisMap::new(n, s, DVec3::ONE))
            .collect();
        let mut boxes = Footprints::new(n, &maps);
        // All maps (the prefix sums at every edge) and bands of a few (each footprint's rows whole).
        for range in [0..maps.len(), 0..1, 2..5, 4..8] {
            let mut fast = vec![0.0; range.len()];
            boxes.energies(&mono, n, &maps, range.clone(), &mut fast);
            for (map, &fast) in maps[range.clone()].iter().zip(&fast) {
                let direct = footprint_energy(map, &mono, n);
                assert!(
                    (fast - direct).abs() <= 1e-12 * direct,
                    "maps {range:?}, s {}: {fast} against {direct}",
                    map.scale
                );
            }
        }
        assert!(maps[0].footprint.1 - maps[0].footprint.0 < n && maps[7].footprint == (0, n));
    }

    #[test]
    fn sampled_energies_have_the_bits_of_the_one_at_a_time_oracle() {
        let n = 72;
        let mono = test_plane(n, 2);
        let maps: Vec<AxisMap> = [0.66, 0.8, 0.93, 1.0, 1.12, 1.41]
            .iter()
            .map(|&s| AxisMap::new(n, s, DVec3::ONE))
            .collect();
        let mut terms = vec![0.0; n * maps.len()];
        let mut fast = vec![0.0; maps.len()];
        sampled_energies(RowBackend::detect(), &mono, n, &maps, &mut terms, &mut fast);
        for (map, &fast) in maps.iter().zip(&fast) {
            assert_eq!(
                fast.to_bits(),
                sampled_energy(map, &mono, n).to_bits(),
                "s {}",
                map.scale
            );
        }
        // Each build's row terms against the portable build's.
        for i in [0, 5, 36, 71] {
            let row = &mono[i * n..(i + 1) * n];
            let mut portable = vec![0.0; maps.len()];
            sampled_row_terms(i, row, &maps, &mut portable);
            let mut dispatched = vec![0.0; maps.len()];
            RowBackend::detect().sampled_row_terms(i, row, &maps, &mut dispatched);
            assert_eq!(portable, dispatched, "row {i}");
        }
    }
}
