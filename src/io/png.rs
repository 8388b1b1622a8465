//! PNG output: tone-mapped frames and plots (8-bit RGB), log-scaled PSF previews and aperture
//! transmissions (16-bit grey).

use std::path::Path;

use crate::error::Error;
use crate::util::colour::{log10_table, srgb8};

/// Encodes `img` as PNG with fast deflate: for previews and plots it writes files about as small as the
/// default level (a 256² PSF preview: 78 kB in 0.42 ms against 81 kB in 6.7 ms).
fn encode_png<P, C>(img: &image::ImageBuffer<P, C>, path: &Path) -> Result<Vec<u8>, Error>
where
    P: image::PixelWithColorType,
    [P::Subpixel]: image::EncodableLayout,
    C: std::ops::Deref<Target = [P::Subpixel]>,
{
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    let mut bytes = Vec::new();
    let encoder =
        PngEncoder::new_with_quality(&mut bytes, CompressionType::Fast, FilterType::Adaptive);
    img.write_with_encoder(encoder).map_err(|e| Error::Encode {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    Ok(bytes)
}

/// Encodes 8-bit RGB pixels (w × h) as PNG.
pub fn png_rgb8(w: u32, h: u32, rgb: Vec<u8>, path: &Path) -> Result<Vec<u8>, Error> {
    let encode = |m: String| Error::Encode {
        path: path.to_path_buf(),
        message: m,
    };
    let img =
        image::RgbImage::from_raw(w, h, rgb).ok_or_else(|| encode("pixel buffer size".into()))?;
    encode_png(&img, path)
}

/// Encodes a grey plane (values 0..=1) as a 16-bit grey PNG.
pub fn png_grey16(n: usize, values: &[f32], path: &Path) -> Result<Vec<u8>, Error> {
    let encode = |m: String| Error::Encode {
        path: path.to_path_buf(),
        message: m,
    };
    let data: Vec<u16> = values
        .iter()
        .map(|v| (v.clamp(0.0, 1.0) * 65535.0).round() as u16)
        .collect();
    let img = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(n as u32, n as u32, data)
        .ok_or_else(|| encode("pixel buffer size".into()))?;
    encode_png(&img, path)
}

/// A log-scaled preview of RGB planes: each pixel maps log₁₀(v / peak) over `decades` decades to 0..=1
/// (hue kept by scaling all three channels by the luminance mapping), sRGB-encoded; the logarithm by
/// [`log10_table`] and the code by [`srgb8`]'s thresholds, with no libm call per pixel.
pub fn log_preview(n: usize, planes: [&[f32]; 3], decades: f32) -> Vec<u8> {
    let peak = planes
        .iter()
        .flat_map(|p| p.iter())
        .cloned()
        .fold(0.0f32, f32::max)
        .max(f32::MIN_POSITIVE);
    let mut out = Vec::with_capacity(n * n * 3);
    for ((&r, &g), &b) in planes[0].iter().zip(planes[1]).zip(planes[2]).take(n * n) {
        let (r, g, b) = (r.max(0.0), g.max(0.0), b.max(0.0));
        let m = r.max(g).max(b);
        let level = if m > 0.0 {
            (log10_table(m / peak) / decades + 1.0).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let k = if m > 0.0 { level / m } else { 0.0 };
        for v in [r, g, b] {
            out.push(srgb8(v * k));
        }
    }
    out
}
