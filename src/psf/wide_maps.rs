//! The wide part made visible: the composite PSF's azimuthal profile (for the calibration against CIE
//! 180) and the wide PSF image that `eyeglare psf` writes (psf_wide_NNNN.exr).

use crate::psf::radial::{LogAxis, azimuthal_density, tapered};
use crate::psf::wide::{WideFrame, WideModel};

/// The composite PSF's azimuthal mean in channel `c` on the model's axis, sr⁻¹: the tapered near field
/// `plane` weighted by the frame's near weight, plus the frame's wide part.
pub fn composite_profile(
    model: &WideModel,
    frame: &WideFrame,
    c: usize,
    plane: &[f32],
    n: usize,
    deg_per_px: f64,
) -> Vec<f64> {
    let near = tapered(plane, n, deg_per_px, model.taper_deg);
    let w = frame.near_weight(c);
    azimuthal_density(&near, n, deg_per_px, &model.axis)
        .iter()
        .zip(&frame.density[c])
        .map(|(v, d)| w * v + d)
        .collect()
}

/// The frame's wide part on an equidistant angular grid of `side` × `side` pixels of `deg_per_px`
/// (the optical axis at the centre pixel side/2; pixel (i, j) at ((j − c)Δ, (i − c)Δ) degrees): per
/// channel (R, G, B) the light in each pixel, W_c(θ)·Ω. Ω of an azimuthal equidistant map is
/// Δ² sin θ/θ; each pixel is sampled on 2 × 2 points, more towards the axis (4, 8, 16 within 40, 12, 3
/// pixels; 96 × 96 next to it, where the fill starts with a step at 0.1°): the profile falls as θ⁻²
/// there, and coarse point samples of it overestimate.
pub fn wide_image(
    frame: &WideFrame,
    axis: &LogAxis,
    side: usize,
    deg_per_px: f64,
) -> [Vec<f32>; 3] {
    let c = (side / 2) as f64;
    let mut out: [Vec<f32>; 3] = Default::default();
    for (ch, plane) in out.iter_mut().enumerate() {
        let density = &frame.density[ch];
        *plane = (0..side * side)
            .map(|p| {
                let (dy, dx) = ((p / side) as f64 - c, (p % side) as f64 - c);
                let s = if dx.abs() <= 3.0 && dy.abs() <= 3.0 {
                    16
                } else {
                    2
                };
                let mut v = 0.0;
                for a in 0..s {
                    for b in 0..s {
                        let x = dx + (b as f64 + 0.5) / s as f64 - 0.5;
                        let y = dy + (a as f64 + 0.5) / s as f64 - 0.5;
                        let theta = (x * x + y * y).sqrt() * deg_per_px;
                        let t = theta.to_radians();
                        let sinc = if t > 1e-12 { t.sin() / t } else { 1.0 };
                        let omega = (deg_per_px.to_radians() / s as f64).powi(2) * sinc;
                        v += axis.interpolate(density, theta) * omega;
                    }
                }
                v as f32
            })
            .collect();
    }
    out
}

/// Adds the centred N × N plane `near` (sample spacing `near_deg` degrees, values as light per sample),
/// times `weight`, into the equidistant `side` × `side` plane `out` of `deg_per_px`: each sample's light
/// goes to the pixel its centre falls in.
pub fn bin_near(
    near: &[f32],
    n: usize,
    near_deg: f64,
    weight: f64,
    out: &mut [f32],
    side: usize,
    deg_per_px: f64,
) {
    let (cn, cs) = ((n / 2) as f64, (side / 2) as f64);
    for (i, &v) in near.iter().enumerate() {
        if v == 0.0 {
            continue;
        }
        let (y, x) = ((i / n) as f64 - cn, (i % n) as f64 - cn);
        let (px, py) = (
            (cs + x * near_deg / deg_per_px).round(),
            (cs + y * near_deg / deg_per_px).round(),
        );
        if px >= 0.0 && py >= 0.0 && (px as usize) < side && (py as usize) < side {
            out[py as usize * side + px as usize] += (f64::from(v) * weight) as f32;
        }
    }
}
