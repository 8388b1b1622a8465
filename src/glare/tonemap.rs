//! Tone mapping for display (PNG). EXR outputs stay scene-linear in cd/m².
//!
//! Exposure: automatic maps the eye's adaptation luminance L_a to 0.18 (scale 0.18/L_a), or a fixed EV
//! gives scale 2^EV per cd/m². Curves: "gamma" clamps to 0..=1 and encodes v^(1/2.2) (Ritschel et al.
//! 2009); "filmic" applies Narkowicz's fit of the ACES curve, x(2.51x + 0.03)/(x(2.43x + 0.59) + 0.14),
//! then sRGB encoding.

use crate::config::{ToneCurve, TonemapConfig};
use crate::util::colour::srgb_encode;

/// The exposure scale for a config and an adaptation luminance in cd/m².
pub fn exposure_scale(config: &TonemapConfig, adaptation_cd_m2: f64) -> f32 {
    match config.exposure_ev {
        Some(ev) => 2f64.powf(ev) as f32,
        None => (0.18 / adaptation_cd_m2.max(1e-9)) as f32,
    }
}

/// One channel value (already exposed) to an 8-bit code.
#[inline]
pub fn encode(v: f32, curve: ToneCurve) -> u8 {
    let v = v.max(0.0);
    let out = match curve {
        ToneCurve::Gamma => v.min(1.0).powf(1.0 / 2.2),
        ToneCurve::Filmic => srgb_encode((v * (2.51 * v + 0.03)) / (v * (2.43 * v + 0.59) + 0.14)),
    };
    (out.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Tone maps interleaved RGB pixels into 8-bit RGB.
pub fn tone_map(rgb: &[[f32; 3]], config: &TonemapConfig, adaptation_cd_m2: f64) -> Vec<u8> {
    let scale = exposure_scale(config, adaptation_cd_m2);
    rgb.iter()
        .flat_map(|p| p.map(|v| encode(v * scale, config.curve)))
        .collect()
}
