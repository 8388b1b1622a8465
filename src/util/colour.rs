//! Colour plumbing for linear Rec. 709 RGB: luminance (ITU-R BT.709 weights) and the sRGB transfer
//! function (IEC 61966-2-1).

use glam::Vec3;

/// Luminance of linear Rec. 709 RGB.
pub fn luminance(rgb: Vec3) -> f32 {
    0.2126 * rgb.x + 0.7152 * rgb.y + 0.0722 * rgb.z
}

/// A colour rescaled to luminance 1 (black stays black).
pub fn unit_luminance(c: [f32; 3]) -> Vec3 {
    let v = Vec3::from(c);
    let y = luminance(v);
    if y > 0.0 { v / y } else { Vec3::ZERO }
}

/// sRGB encoding of a linear value in 0..=1.
pub fn srgb_encode(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// sRGB decoding of an encoded value in 0..=1 to linear.
pub fn srgb_decode(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}
