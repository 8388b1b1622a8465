//! Bessel functions J₀ and J₁, the Airy pattern of a disc and its encircled energy (Born & Wolf,
//! *Principles of Optics*, §8.5.2; polynomial approximations of Abramowitz & Stegun 9.4), the kernels of
//! the wide part's small structures. Their oracle is the integral representation
//! Jₙ(x) = (1/π) ∫₀^π cos(nτ − x sin τ) dτ (`tests/wide.rs`).

/// Bessel function J₀ (Abramowitz & Stegun 9.4.1 and 9.4.3; |error| < 5·10⁻⁸).
pub fn bessel_j0(x: f64) -> f64 {
    let ax = x.abs();
    if ax <= 3.0 {
        let y = (ax / 3.0).powi(2);
        1.0 + y
            * (-2.249_999_7
                + y * (1.265_620_8
                    + y * (-0.316_386_6
                        + y * (0.044_447_9 + y * (-0.003_944_4 + y * 0.000_210_0)))))
    } else {
        let y = 3.0 / ax;
        let f0 = 0.797_884_56
            + y * (-0.000_000_77
                + y * (-0.005_527_40
                    + y * (-0.000_095_12
                        + y * (0.001_372_37 + y * (-0.000_728_05 + y * 0.000_144_76)))));
        let t0 = ax - std::f64::consts::FRAC_PI_4
            + y * (-0.041_663_97
                + y * (-0.000_039_54
                    + y * (0.002_625_73
                        + y * (-0.000_541_25 + y * (-0.000_293_33 + y * 0.000_135_58)))));
        f0 * t0.cos() / ax.sqrt()
    }
}

/// Bessel function J₁ (Abramowitz & Stegun 9.4.4 and 9.4.6; |error| < 4·10⁻⁸).
pub fn bessel_j1(x: f64) -> f64 {
    let ax = x.abs();
    let v = if ax <= 3.0 {
        let y = (ax / 3.0).powi(2);
        ax * (0.5
            + y * (-0.562_499_85
                + y * (0.210_935_73
                    + y * (-0.039_542_89
                        + y * (0.004_433_19 + y * (-0.000_317_61 + y * 0.000_011_09))))))
    } else {
        let y = 3.0 / ax;
        let f1 = 0.797_884_56
            + y * (0.000_001_56
                + y * (0.016_596_67
                    + y * (0.000_171_05
                        + y * (-0.002_495_11 + y * (0.001_136_53 - y * 0.000_200_33)))));
        let t1 = ax - 3.0 * std::f64::consts::FRAC_PI_4
            + y * (0.124_996_12
                + y * (0.000_056_50
                    + y * (-0.006_378_79
                        + y * (0.000_743_48 + y * (0.000_798_24 - y * 0.000_291_66)))));
        f1 * t1.cos() / ax.sqrt()
    };
    if x < 0.0 { -v } else { v }
}

/// The Airy intensity [2 J₁(x)/x]² (1 at x = 0).
pub fn airy(x: f64) -> f64 {
    if x.abs() < 1e-8 {
        1.0
    } else {
        let v = 2.0 * bessel_j1(x) / x;
        v * v
    }
}

/// The fraction of a disc's Airy pattern beyond x = k a sin θ: J₀(x)² + J₁(x)² (Rayleigh; Born & Wolf
/// §8.5.2, the encircled energy 1 − J₀² − J₁²).
pub fn airy_beyond(x: f64) -> f64 {
    let (j0, j1) = (bessel_j0(x), bessel_j1(x));
    j0 * j0 + j1 * j1
}

/// The oracle of one disc at one wavelength: dε/dΩ in sr⁻¹ of a disc of radius `a_mm` carrying the
/// fraction `epsilon` of the light, at `theta_deg` and `nm` (0 from 90° on).
pub fn airy_density(epsilon: f64, a_mm: f64, nm: f64, theta_deg: f64) -> f64 {
    let lambda_mm = nm * 1e-6;
    let t = theta_deg.to_radians();
    let x = std::f64::consts::TAU / lambda_mm * a_mm * t.sin();
    epsilon * std::f64::consts::PI * a_mm * a_mm / (lambda_mm * lambda_mm)
        * airy(x)
        * t.cos().max(0.0)
}
