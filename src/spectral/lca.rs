//! Longitudinal chromatic aberration of the human eye, and the wavelength bands that the scaled chromatic
//! PSF transforms once each.
//!
//! Thibos, Ye, Zhang & Bradley 1992, "The chromatic eye: a new reduced-eye model of ocular chromatic
//! aberration in humans", Applied Optics 31(19):3594–3600, fit the chromatic difference of refraction of
//! human eyes (measured 400–700 nm) with the reduced eye's dispersion:
//!   R(λ) = p − q/(λ − c) diopters,   p = 1.68524 D,  q = 633.46 D·nm,  c = 214.102 nm  (λ in nm),
//! which is zero near 589 nm, about −1.0 D at 450 nm and +0.4 D at 700 nm: the eye is myopic for short
//! wavelengths (blue focuses in front of the retina). The eye focuses at the reference wavelength λ₀, so
//! wavelength λ carries the extra refractive error
//!   ΔD(λ) = R(λ) − R(λ₀),
//! added to the frame's defocus in the sign convention of `eye.refractive_error_d` (the defocus phase is
//! φ(r) = π·D·r²/λ). Outside 400–700 nm the formula is extrapolated, as the reduced eye is.
//!
//! **Bands.** With ΔD(λ) every wavelength has its own pupil phase, so one rescaled FFT (Ritschel et al.
//! 2009) no longer serves the spectrum. The scaled mode groups consecutive wavelengths into bands, each
//! transformed once with one phase coefficient a_b and rescaled to each of its wavelengths. Wavelength i
//! may be off its band's phase at the pupil rim R by at most its tolerance
//!   |aᵢ − a_b|·R² ≤ τᵢ = (π/4)·max(1, S/sᵢ),   S = [`BAND_FULL_SHARE`] (2 %),
//! where sᵢ is the largest share of any of X, Y, Z that wavelength i carries (its CIE weight times the
//! light's power, over the channel's total). A wavelength that carries at least S of some channel is held
//! to π/4 (a peak wavefront error of λ/8; rms π/(4√12) = 0.23 rad, Strehl ≈ 0.95 for that error alone);
//! one that carries less adds about sᵢ·|aᵢ − a_b|R² to its channel's error, so it may be off by as much as
//! a wavelength carrying S is at π/4 (at the default 32 samples of equal-energy light: 380–405 nm and
//! 669–770 nm). The bands are grown greedily: the next wavelength joins while the intervals
//! [aᵢ − τᵢ/R², aᵢ + τᵢ/R²] of the band's wavelengths still meet, and a_b is the middle of where they
//! meet. With every τᵢ = π/4 this is a span of at most [`BAND_RIM_SPAN_RAD`] with a_b its middle.
//! The count follows the frame: it grows with the pupil radius squared and the spread of ΔD over the
//! samples (the default eye's 32 samples of equal-energy light from 380 to 770 nm give 8 bands at a 2 mm
//! pupil, 17 at 4 mm and 22 at 6 mm; 10, 20 and 26 with every τᵢ = π/4). Measured against the exact mode
//! (per-wavelength chirp-z, relative L2 of R, G, B over the window, default eye at 512²): 0.050 / 0.021
//! / 0.023 at its 3.9 mm pupil (0.053 / 0.021 / 0.023 with every τᵢ = π/4) and 0.052 / 0.026 / 0.033 at
//! 6 mm (0.051 / 0.026 / 0.033). Earlier, with every τᵢ = π/4 against a span of π/4 (45 % more FFTs),
//! π and 2π: 0.04, 0.03, 0.07 and 0.28. [`plan_bands`] is the rule.

use std::ops::Range;

use glam::DVec3;

use crate::spectral::spectrum::SpectralSample;

/// Thibos et al. 1992's p, D.
pub const THIBOS_P_D: f64 = 1.68524;
/// Thibos et al. 1992's q, D·nm.
pub const THIBOS_Q_D_NM: f64 = 633.46;
/// Thibos et al. 1992's c, nm.
pub const THIBOS_C_NM: f64 = 214.102;

/// The largest span of rim phases (rad) inside one band of wavelengths that each carry at least
/// [`BAND_FULL_SHARE`] of a channel (a choice: each is then within π/4 of its band's phase at the rim).
pub const BAND_RIM_SPAN_RAD: f64 = std::f64::consts::FRAC_PI_2;

/// The share of an X, Y or Z channel's light from which a wavelength is held to half of
/// [`BAND_RIM_SPAN_RAD`] off its band's phase (a choice; below it the tolerance grows as 1/share).
pub const BAND_FULL_SHARE: f64 = 0.02;

/// The chromatic difference of refraction R(λ) of the chromatic eye, diopters (λ in nm).
pub fn chromatic_refraction_d(nm: f64) -> f64 {
    THIBOS_P_D - THIBOS_Q_D_NM / (nm - THIBOS_C_NM)
}

/// The extra refractive error ΔD(λ) = R(λ) − R(λ₀) of wavelength `nm` in an eye focused at `reference_nm`.
pub fn chromatic_defocus_d(nm: f64, reference_nm: f64) -> f64 {
    chromatic_refraction_d(nm) - chromatic_refraction_d(reference_nm)
}

/// One band of consecutive spectral samples, transformed once with the defocus coefficient `a`
/// (rad/mm², φ = a r²).
#[derive(Clone, Debug, PartialEq)]
pub struct Band {
    /// The samples of the band (indices into the spectral samples).
    pub samples: Range<usize>,
    /// The band's phase coefficient: the middle of its samples' span.
    pub a: f64,
}

/// Each sample's tolerance τᵢ (rad at the rim) for [`plan_bands`]: (span/2)·max(1, S/sᵢ), span =
/// [`BAND_RIM_SPAN_RAD`], sᵢ its largest share of the X, Y or Z total over `samples` (their XYZ
/// weights), S = [`BAND_FULL_SHARE`]; unbounded for a sample that carries nothing. Made once per plan.
pub fn band_tolerances(samples: &[SpectralSample]) -> Vec<f64> {
    let totals: DVec3 = samples.iter().map(|s| s.xyz.max(DVec3::ZERO)).sum();
    samples
        .iter()
        .map(|s| {
            let share = (0..3)
                .filter(|&c| totals[c] > 0.0)
                .map(|c| s.xyz[c].max(0.0) / totals[c])
                .fold(0.0, f64::max);
            if share > 0.0 {
                0.5 * BAND_RIM_SPAN_RAD * (BAND_FULL_SHARE / share).max(1.0)
            } else {
                f64::INFINITY
            }
        })
        .collect()
}

/// Groups the samples with phase coefficients `a` (rad/mm², in sample order) and rim tolerances
/// `tolerance` (rad, from [`band_tolerances`]) into bands, greedily from the first sample: a sample
/// joins the band while the intervals [aᵢ − τᵢ/R², aᵢ + τᵢ/R²] (R = `radius_mm`) of the band's samples
/// still meet; the band's phase is the middle of where they meet (of the band's coefficients, if every
/// tolerance is unbounded). Writes them to `out`. Deterministic: it depends only on the coefficients,
/// the tolerances and the radius.
pub fn plan_bands(a: &[f64], tolerance: &[f64], radius_mm: f64, out: &mut Vec<Band>) {
    assert_eq!(a.len(), tolerance.len(), "one tolerance per sample");
    out.clear();
    let r2 = (radius_mm * radius_mm).max(f64::MIN_POSITIVE);
    let interval = |i: usize| (a[i] - tolerance[i] / r2, a[i] + tolerance[i] / r2);
    let mut start = 0;
    while start < a.len() {
        let (mut lo, mut hi) = interval(start);
        let (mut a_lo, mut a_hi) = (a[start], a[start]);
        let mut end = start + 1;
        while end < a.len() {
            let (l, h) = interval(end);
            let (l, h) = (lo.max(l), hi.min(h));
            if l > h {
                break;
            }
            (lo, hi) = (l, h);
            (a_lo, a_hi) = (a_lo.min(a[end]), a_hi.max(a[end]));
            end += 1;
        }
        // The intervals are symmetric, so both ends are finite once one sample's tolerance is. Where
        // they meet lies between the band's coefficients (its binding ends come from two of them), so
        // the clamp changes nothing but the rounding of ends far out (a pupil of radius near 0).
        let middle = if lo.is_finite() {
            (0.5 * (lo + hi)).clamp(a_lo, a_hi)
        } else {
            0.5 * (a_lo + a_hi)
        };
        out.push(Band {
            samples: start..end,
            a: middle,
        });
        start = end;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chromatic_eye_has_thibos_values() {
        // Thibos et al. 1992, Fig. 6: ≈ 0 at 589 nm, ≈ −1 D at 450 nm, ≈ +0.4 D at 700 nm.
        assert!(chromatic_refraction_d(589.0).abs() < 0.01);
        assert!((chromatic_refraction_d(450.0) + 1.0).abs() < 0.01);
        assert!((chromatic_refraction_d(700.0) - 0.38).abs() < 0.01);
        assert_eq!(chromatic_defocus_d(575.0, 575.0), 0.0);
    }

    /// The default spectrum's phase coefficients (32 samples, 380–770 nm, focused at 575 nm).
    fn default_coefficients() -> Vec<f64> {
        (0..32)
            .map(|i| {
                let nm = 380.0 + 390.0 * i as f64 / 31.0;
                std::f64::consts::PI * chromatic_defocus_d(nm, 575.0) * 1e3 / nm
            })
            .collect()
    }

    /// Weights that rise and fall over the samples, with a first and a last sample that carry little.
    fn lopsided_weights() -> Vec<[f64; 3]> {
        (0..32)
            .map(|i| {
                let x = (i as f64 - 15.5) / 6.0;
                let w = (-x * x).exp();
                [w * 0.5, w, if i < 3 { 1e-4 } else { w * 0.8 }]
            })
            .collect()
    }

    /// Samples with these XYZ weights (the wavelengths do not matter to the tolerances).
    fn weighted(xyz: &[[f64; 3]]) -> Vec<SpectralSample> {
        xyz.iter()
            .map(|&w| SpectralSample {
                nm: 550.0,
                xyz: DVec3::from_array(w),
            })
            .collect()
    }

    #[test]
    fn tolerances_grow_as_the_share_falls() {
        let quarter = std::f64::consts::FRAC_PI_4;
        // Shares 50 % and 50 %: both π/4. Shares 0.5 % (a quarter of S) of the only channel: π.
        let t = band_tolerances(&weighted(&[[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]));
        assert_eq!(t, vec![quarter, quarter]);
        let mut w = vec![[1.0, 0.0, 0.0]; 199];
        w.push([199.0 * 0.005 / 0.995, 0.0, 0.0]);
        let t = band_tolerances(&weighted(&w));
        assert!((t[199] - 4.0 * quarter).abs() < 1e-9, "{}", t[199]);
        // The largest share of the three channels counts; a sample that carries nothing is free.
        let t = band_tolerances(&weighted(&[[1.0, 0.0, 0.0], [1e-9, 0.0, 1.0], [0.0; 3]]));
        assert_eq!(&t[..2], &[quarter, quarter]);
        assert_eq!(t[2], f64::INFINITY);
    }

    #[test]
    fn with_equal_tolerances_the_bands_are_the_greedy_spans() {
        // The oracle: consecutive samples grouped while their rim phases span at most π/2, each band's
        // phase the middle of its span.
        let a = default_coefficients();
        let tolerance = vec![0.5 * BAND_RIM_SPAN_RAD; a.len()];
        for radius in [0.5, 1.0, 2.0, 3.0] {
            let r2 = radius * radius;
            let mut oracle = Vec::new();
            let mut start = 0;
            while start < a.len() {
                let mut end = start + 1;
                while end <= a.len() {
                    let span = &a[start..end];
                    let (lo, hi) = span
                        .iter()
                        .fold((f64::MAX, f64::MIN), |(l, h), &v| (l.min(v), h.max(v)));
                    if (hi - lo) * r2 > BAND_RIM_SPAN_RAD {
                        break;
                    }
                    end += 1;
                }
                let end = end - 1;
                let (lo, hi) = a[start..end]
                    .iter()
                    .fold((f64::MAX, f64::MIN), |(l, h), &v| (l.min(v), h.max(v)));
                oracle.push((start..end, 0.5 * (lo + hi)));
                start = end;
            }
            let mut bands = Vec::new();
            plan_bands(&a, &tolerance, radius, &mut bands);
            assert_eq!(bands.len(), oracle.len(), "radius {radius}");
            for (b, (samples, mid)) in bands.iter().zip(&oracle) {
                assert_eq!(&b.samples, samples, "radius {radius}");
                assert!(
                    (b.a - mid).abs() * r2 < 1e-9,
                    "radius {radius}: {} against {mid}",
                    b.a
                );
            }
        }
    }

    #[test]
    fn bands_cover_every_sample_once_within_their_tolerances() {
        let a = default_coefficients();
        let tolerance = band_tolerances(&weighted(&lopsided_weights()));
        assert!(tolerance[0] > 10.0 * tolerance[16], "{tolerance:?}");
        let count = |r: f64, t: &[f64]| {
            let mut b = Vec::new();
            plan_bands(&a, t, r, &mut b);
            b.len()
        };
        let equal = vec![0.5 * BAND_RIM_SPAN_RAD; a.len()];
        for radius in [0.5, 1.0, 2.0, 3.0] {
            let mut bands = Vec::new();
            plan_bands(&a, &tolerance, radius, &mut bands);
            let mut next = 0;
            for b in &bands {
                assert_eq!(b.samples.start, next);
                next = b.samples.end;
                for i in b.samples.clone() {
                    assert!(
                        (a[i] - b.a).abs() * radius * radius <= tolerance[i] * (1.0 + 1e-12),
                        "radius {radius}, sample {i}"
                    );
                }
            }
            assert_eq!(next, a.len());
            // The samples that carry little join their neighbours' bands: never more bands.
            assert!(
                count(radius, &tolerance) <= count(radius, &equal),
                "radius {radius}"
            );
        }
        // Wider pupils need more bands; samples that carry little save some at a wide pupil.
        assert!(count(0.5, &tolerance) < count(1.0, &tolerance));
        assert!(count(1.0, &tolerance) < count(3.0, &tolerance));
        assert!(count(3.0, &tolerance) < count(3.0, &equal));
        assert!(count(3.0, &equal) > 24, "{}", count(3.0, &equal));
        // A pupil of radius 0 (or nearly): one band, its phase between the samples' coefficients.
        for radius in [0.0, 1e-160] {
            let mut bands = Vec::new();
            plan_bands(&a, &tolerance, radius, &mut bands);
            let (lo, hi) = a
                .iter()
                .fold((f64::MAX, f64::MIN), |(l, h), &v| (l.min(v), h.max(v)));
            assert_eq!(bands.len(), 1, "radius {radius}");
            assert!(
                (lo..=hi).contains(&bands[0].a),
                "radius {radius}: {}",
                bands[0].a
            );
        }
    }
}
