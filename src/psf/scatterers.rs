//! The small structures of the wide part: a scattering disc, the radius bins that the particles are
//! summed in, and each output channel's weights of the spectral samples.

use glam::DMat3;

use crate::spectral::spectrum::SpectralSample;

/// Ratio between neighbouring radius bins of the particles.
const BIN_RATIO: f64 = 1.03;

/// The weights of the spectral samples in each output channel (R, G, B, and Y for the luminance), each
/// channel's weights summing to 1.
pub fn channel_weights(samples: &[SpectralSample], xyz_to_rgb: DMat3) -> [Vec<f64>; 4] {
    let mut w: [Vec<f64>; 4] = Default::default();
    for s in samples {
        let rgb = xyz_to_rgb * s.xyz;
        w[0].push(rgb.x);
        w[1].push(rgb.y);
        w[2].push(rgb.z);
        w[3].push(s.xyz.y);
    }
    for channel in &mut w {
        let sum: f64 = channel.iter().sum();
        if sum != 0.0 {
            channel.iter_mut().for_each(|v| *v /= sum);
        }
    }
    w
}

/// A disc that scatters: radius in mm and (1 − t)² π a² in mm² (the light it diffracts).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scatterer {
    /// Radius in mm.
    pub radius_mm: f64,
    /// (1 − t)² π a², mm².
    pub scatter_mm2: f64,
}

impl Scatterer {
    /// A disc of radius `radius_mm` and amplitude transmittance `t`.
    pub fn disc(radius_mm: f64, t: f64) -> Self {
        Self {
            radius_mm,
            scatter_mm2: (1.0 - t).powi(2) * std::f64::consts::PI * radius_mm * radius_mm,
        }
    }
}

/// Calls `f(radius, scatter)` once per run of consecutive scatterers in the same radius bin (bins
/// [`BIN_RATIO`] wide), with the run's scatter-weighted mean radius and summed (1 − t)² π a². Sorted by
/// radius, each bin is one run; unsorted input only makes more calls. Allocates nothing.
pub fn for_each_bin(scatterers: &[Scatterer], mut f: impl FnMut(f64, f64)) {
    let key = |s: &Scatterer| (s.radius_mm.ln() / BIN_RATIO.ln()).floor() as i64;
    let mut run: Option<(i64, f64, f64)> = None;
    for s in scatterers {
        if s.radius_mm <= 0.0 || s.scatter_mm2 <= 0.0 {
            continue;
        }
        let k = key(s);
        match &mut run {
            Some((rk, ra, rs)) if *rk == k => {
                *ra += s.radius_mm * s.scatter_mm2;
                *rs += s.scatter_mm2;
            }
            _ => {
                if let Some((_, ra, rs)) = run {
                    f(ra / rs, rs);
                }
                run = Some((k, s.radius_mm * s.scatter_mm2, s.scatter_mm2));
            }
        }
    }
    if let Some((_, ra, rs)) = run {
        f(ra / rs, rs);
    }
}
