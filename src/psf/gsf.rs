//! The CIE general disability-glare spread function: how much light a real eye scatters at each angle
//! from a point source, from 0.1° to 100°.
//!
//! CIE 180:2010 (*Disability glare*, after Vos & van den Berg, CIE 135/1:1999; also CIE 146:2002) gives
//! the glare spread function in sr⁻¹ of the angle θ in degrees, the age A in years and the iris
//! pigmentation p (0 very dark eyes, 0.5 brown, 1 blue-green, 1.2 very light blue):
//!
//!   GSF(θ) = [1 − 0.08 (A/70)⁴] · [9.2·10⁶ / (1 + (θ/0.0046)²)^1.5 + 1.5·10⁵ / (1 + (θ/0.045)²)^1.5]
//!          + [1 + 1.6 (A/70)⁴] · [400 / (1 + (θ/0.1)²) + 3·10⁻⁸ θ²]
//!          + p · [1 + 1.6 (A/70)⁴] · [1300 / (1 + (θ/0.1)²)^1.5 + 0.8 / (1 + (θ/0.1)²)^0.5]
//!          + 2.5·10⁻³ p.
//!
//! The first bracket is the eye's optical core (the diffraction and aberration PSF), the second the
//! age-dependent scatter of the media, the third the light that passes through the iris and the eye wall
//! (pigmentation), the last a uniform floor.
//!
//! Normalisation: the published function integrates over the sphere to a little more than 1 (≈ 1.034 at
//! 25 years, 1.071 at 70, p = 0.5, to 100°). [`Gsf`] divides by its integral over 0°..=100°,
//! ∫ GSF(θ) 2π sin θ dθ (θ in radians, the solid angle of a cone's ring), so that a normalised GSF is a
//! distribution of the light over angle whose energy fractions beyond an angle compare directly with a
//! PSF's. The integral is a composite Simpson rule in u = ln θ, whose nodes follow the function's scales
//! from the 0.0046° core to 100°; [`small_angle_integral`] is its analytic oracle (each term integrates in
//! closed form when sin θ is taken as θ).

/// The largest angle of the function's validity, degrees.
pub const MAX_DEG: f64 = 100.0;

/// The published CIE 180 glare spread function in sr⁻¹ at `theta_deg` for age `age_years` and
/// pigmentation `pigmentation` (not normalised).
pub fn cie180_sr(theta_deg: f64, age_years: f64, pigmentation: f64) -> f64 {
    let a4 = (age_years / 70.0).powi(4);
    let x = |scale: f64| 1.0 + (theta_deg / scale).powi(2);
    let core = 9.2e6 / x(0.0046).powf(1.5) + 1.5e5 / x(0.045).powf(1.5);
    let media = 400.0 / x(0.1) + 3e-8 * theta_deg * theta_deg;
    let wall = 1300.0 / x(0.1).powf(1.5) + 0.8 / x(0.1).sqrt();
    (1.0 - 0.08 * a4) * core
        + (1.0 + 1.6 * a4) * media
        + pigmentation * (1.0 + 1.6 * a4) * wall
        + 2.5e-3 * pigmentation
}

/// ∫ f(θ) 2π w(θ) dθ over θ in `lo_deg..=hi_deg` (θ in radians inside the integral), with w = sin θ, or
/// w = θ when `small_angle`; composite Simpson in u = ln θ on `nodes` intervals (even), below 1e-6° the
/// function taken as its value there.
pub fn ring_integral(
    f: impl Fn(f64) -> f64,
    lo_deg: f64,
    hi_deg: f64,
    small_angle: bool,
    nodes: usize,
) -> f64 {
    const FLOOR_DEG: f64 = 1e-6;
    let weight = |theta_deg: f64| {
        let r = theta_deg.to_radians();
        if small_angle { r } else { r.sin() }
    };
    let mut total = 0.0;
    let lo = lo_deg.max(FLOOR_DEG);
    if lo_deg < FLOOR_DEG {
        // The disc 0..1e-6°: f is flat there, 2π ∫ r dr = π r².
        let r = FLOOR_DEG.to_radians();
        total += f(0.0) * std::f64::consts::PI * (r * r - lo_deg.to_radians().powi(2));
    }
    if hi_deg <= lo {
        return total;
    }
    let n = nodes + nodes % 2;
    let (u0, u1) = (lo.ln(), hi_deg.ln());
    let h = (u1 - u0) / n as f64;
    let mut sum = 0.0;
    for k in 0..=n {
        let theta = (u0 + h * k as f64).exp();
        // dθ (radians) = θ_rad du.
        let g = f(theta) * std::f64::consts::TAU * weight(theta) * theta.to_radians();
        let c = if k == 0 || k == n {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        sum += c * g;
    }
    total + sum * h / 3.0
}

/// The oracle of [`ring_integral`] for the CIE function with sin θ taken as θ: each term integrated in
/// closed form over 0..=`t_deg` (with a = the term's scale and T = t_deg, both in radians):
/// (1 + (θ/a)²)^-1.5 → 2π a² (1 − (1 + (T/a)²)^-½), (1 + (θ/a)²)^-1 → π a² ln(1 + (T/a)²),
/// (1 + (θ/a)²)^-½ → 2π a² (√(1 + (T/a)²) − 1), θ² → π T⁴/2 (in deg², times (180/π)²), 1 → π T².
pub fn small_angle_integral(t_deg: f64, age_years: f64, pigmentation: f64) -> f64 {
    use std::f64::consts::PI;
    let a4 = (age_years / 70.0).powi(4);
    let t = t_deg.to_radians();
    let x = |scale_deg: f64| 1.0 + (t_deg / scale_deg).powi(2);
    let a2 = |scale_deg: f64| scale_deg.to_radians().powi(2);
    let p15 = |s: f64| 2.0 * PI * a2(s) * (1.0 - 1.0 / x(s).sqrt());
    let p10 = |s: f64| PI * a2(s) * x(s).ln();
    let p05 = |s: f64| 2.0 * PI * a2(s) * (x(s).sqrt() - 1.0);
    let deg2 = (180.0 / PI).powi(2);
    let core = 9.2e6 * p15(0.0046) + 1.5e5 * p15(0.045);
    let media = 400.0 * p10(0.1) + 3e-8 * deg2 * PI * t.powi(4) / 2.0;
    let wall = 1300.0 * p15(0.1) + 0.8 * p05(0.1);
    (1.0 - 0.08 * a4) * core
        + (1.0 + 1.6 * a4) * media
        + pigmentation * (1.0 + 1.6 * a4) * wall
        + 2.5e-3 * pigmentation * PI * t * t
}

/// The CIE 180 glare spread function of one eye, normalised to carry unit energy over 0°..=100°.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gsf {
    /// Age, years.
    pub age_years: f64,
    /// Iris pigmentation p (CIE: 0 very dark … 1.2 very light blue).
    pub pigmentation: f64,
    /// The published function's integral over 0°..=100°, which [`Gsf::density_sr`] divides by.
    pub integral: f64,
}

/// Simpson intervals of the integrals: the relative error against [`small_angle_integral`] is below 1e-9.
const NODES: usize = 20_000;

impl Gsf {
    /// The normalised function for an age and a pigmentation.
    pub fn new(age_years: f64, pigmentation: f64) -> Self {
        let integral = ring_integral(
            |t| cie180_sr(t, age_years, pigmentation),
            0.0,
            MAX_DEG,
            false,
            NODES,
        );
        Self {
            age_years,
            pigmentation,
            integral,
        }
    }

    /// The normalised density at `theta_deg`, sr⁻¹ (its integral over 0°..=100° is 1).
    pub fn density_sr(&self, theta_deg: f64) -> f64 {
        cie180_sr(theta_deg, self.age_years, self.pigmentation) / self.integral
    }

    /// The share of the light that falls between `lo_deg` and `hi_deg`.
    pub fn energy_between(&self, lo_deg: f64, hi_deg: f64) -> f64 {
        ring_integral(
            |t| self.density_sr(t),
            lo_deg,
            hi_deg.min(MAX_DEG),
            false,
            NODES,
        )
    }

    /// The share of the light beyond `theta_deg` (to 100°).
    pub fn energy_beyond(&self, theta_deg: f64) -> f64 {
        self.energy_between(theta_deg, MAX_DEG)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_integrator_matches_the_closed_form_small_angle_integrals() {
        for (age, p) in [(25.0, 0.5), (70.0, 0.5), (50.0, 0.0), (10.0, 1.2)] {
            for t in [0.01, 0.1, 1.0, 10.0, 100.0] {
                let numeric = ring_integral(|x| cie180_sr(x, age, p), 0.0, t, true, NODES);
                let exact = small_angle_integral(t, age, p);
                let rel = (numeric / exact - 1.0).abs();
                assert!(
                    rel < 1e-8,
                    "age {age}, p {p}, to {t}°: {numeric} vs {exact} ({rel:e})"
                );
            }
        }
    }

    #[test]
    fn the_published_function_integrates_to_a_little_over_one() {
        let young = Gsf::new(25.0, 0.5);
        let old = Gsf::new(70.0, 0.5);
        assert!((young.integral - 1.034).abs() < 0.002, "{}", young.integral);
        assert!((old.integral - 1.071).abs() < 0.002, "{}", old.integral);
        assert!((young.energy_beyond(0.0) - 1.0).abs() < 1e-9);
        // Older eyes scatter more: light beyond 1° (the veil), and the core loses it.
        let (y1, o1) = (young.energy_beyond(1.0), old.energy_beyond(1.0));
        assert!(
            (0.07..0.085).contains(&y1) && (0.125..0.145).contains(&o1),
            "{y1} {o1}"
        );
        // The shares add up.
        let split = young.energy_between(0.0, 3.0) + young.energy_beyond(3.0);
        assert!((split - 1.0).abs() < 1e-9, "{split}");
    }

    #[test]
    fn the_formula_evaluates_term_by_term() {
        // The formula at 25 years, p = 0.5 (sr⁻¹), written out at 1°: the core terms
        // 9.2e6 (1 + (1/0.0046)²)^-1.5 and 1.5e5 (1 + (1/0.045)²)^-1.5, the media and wall terms at x = 101.
        let a4 = (25.0f64 / 70.0).powi(4);
        let x: f64 = 101.0;
        let by_hand = (1.0 - 0.08 * a4)
            * (9.2e6 / (1.0 + (1.0f64 / 0.0046).powi(2)).powf(1.5)
                + 1.5e5 / (1.0 + (1.0f64 / 0.045).powi(2)).powf(1.5))
            + (1.0 + 1.6 * a4) * (400.0 / x + 3e-8)
            + 0.5 * (1.0 + 1.6 * a4) * (1300.0 / x.powf(1.5) + 0.8 / x.sqrt())
            + 2.5e-3 * 0.5;
        assert!((cie180_sr(1.0, 25.0, 0.5) - by_hand).abs() < 1e-12 * by_hand);
        // Against an independent numpy evaluation of the same formula.
        assert!((cie180_sr(1.0, 25.0, 0.5) - 19.2665).abs() < 1e-3);
        assert!((cie180_sr(10.0, 70.0, 0.5) - 0.130735).abs() < 1e-5);
        // It falls monotonically from the core out to 100° (beyond, the 3e-8 θ² term would make it rise).
        let mut last = f64::INFINITY;
        for k in 0..=188 {
            let v = cie180_sr(0.01 * 1.05f64.powi(k), 25.0, 0.5);
            assert!(v < last);
            last = v;
        }
    }
}
