//! Image files: PSFs as OpenEXR (float32, scene-linear, with header attributes), log-scaled PNG previews,
//! aperture PNGs, and user aperture images read from PNG or EXR.
//!
//! PSF EXRs are centred kernels (the optical axis at pixel (N/2, N/2)) usable directly as convolution
//! kernels (e.g. Blender's or Unreal's convolution bloom). Header attributes: `degreesPerPixel` (float),
//! `wavelengthNm` (float, the reference wavelength), `frame` (int), `timeSeconds` (double),
//! `pupilDiameterMm` (float), `seed` (string, exact for any 64-bit seed).

use std::io::Cursor;
use std::path::Path;

use exr::prelude::*;
use std::result::Result;

use crate::error::Error;
use crate::util::colour::{srgb_decode, srgb_encode};

/// Header values written into every PSF EXR.
#[derive(Clone, Debug, PartialEq)]
pub struct PsfHeader {
    /// Angular size of a pixel, degrees.
    pub degrees_per_pixel: f64,
    /// Reference wavelength, nm.
    pub wavelength_nm: f64,
    /// Frame index.
    pub frame: u64,
    /// Time of the frame, s.
    pub time_s: f64,
    /// Pupil diameter, mm.
    pub pupil_diameter_mm: f64,
    /// Run seed.
    pub seed: u64,
}

/// How every EXR is written: uncompressed scan lines. Float32 PSFs and HDR frames are noise-like in their
/// low bits, so lossless compression buys little and costs much (measured on a 256² PSF: ZIP 778 kB in
/// 31 ms, PIZ 713 kB in 30 ms, none 791 kB in 0.9 ms; on a 960 × 540 demo frame: ZIP 5.69 MB in 254 ms,
/// PIZ 4.67 MB in 173 ms, none 6.23 MB in 1.6 ms).
const EXR_ENCODING: Encoding = Encoding::UNCOMPRESSED;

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

/// Largest image side accepted from a file.
pub const MAX_IMAGE_SIDE: usize = 16384;

/// Encodes N × N planes (named channels) as a float32 EXR in memory.
pub fn psf_exr_bytes(
    n: usize,
    channels: &[(&str, &[f32])],
    header: &PsfHeader,
    path: &Path,
) -> Result<Vec<u8>, Error> {
    let list = channels
        .iter()
        .map(|(name, data)| AnyChannel::new(*name, FlatSamples::F32(data.to_vec())))
        .collect::<smallvec::SmallVec<[AnyChannel<FlatSamples>; 4]>>();
    let mut attributes = LayerAttributes::named("psf");
    let other = &mut attributes.other;
    other.insert(
        Text::from("degreesPerPixel"),
        AttributeValue::F32(header.degrees_per_pixel as f32),
    );
    other.insert(
        Text::from("wavelengthNm"),
        AttributeValue::F32(header.wavelength_nm as f32),
    );
    other.insert(
        Text::from("frame"),
        AttributeValue::I32(header.frame.min(i32::MAX as u64) as i32),
    );
    other.insert(
        Text::from("timeSeconds"),
        AttributeValue::F64(header.time_s),
    );
    other.insert(
        Text::from("pupilDiameterMm"),
        AttributeValue::F32(header.pupil_diameter_mm as f32),
    );
    other.insert(
        Text::from("seed"),
        AttributeValue::Text(Text::from(header.seed.to_string().as_str())),
    );
    let layer = Layer::new((n, n), attributes, EXR_ENCODING, AnyChannels::sort(list));
    encode_layer(layer, path)
}

/// Encodes one float32 layer as EXR bytes with its header attributes in a canonical order; refuses
/// non-finite samples.
fn encode_layer(layer: Layer<AnyChannels<FlatSamples>>, path: &Path) -> Result<Vec<u8>, Error> {
    let encode = |message: String| Error::Encode {
        path: path.to_path_buf(),
        message,
    };
    // A NaN or infinite sample is a bug upstream: the frame is refused, loudly, instead of written.
    for channel in &layer.channel_data.list {
        if let Some(i) = channel
            .sample_data
            .values_as_f32()
            .position(|v| !v.is_finite())
        {
            return Err(encode(format!(
                "channel {} has a non-finite value at sample {i}: refusing to write it",
                channel.name
            )));
        }
    }
    let mut bytes = Cursor::new(Vec::new());
    Image::from_layer(layer)
        .write()
        .to_buffered(&mut bytes)
        .map_err(|e| encode(e.to_string()))?;
    let mut bytes = bytes.into_inner();
    sort_header_attributes(&mut bytes)
        .ok_or_else(|| encode("unexpected EXR header layout".into()))?;
    Ok(bytes)
}

/// Rewrites a single-part EXR header with its attributes sorted by name, in place. The exr crate keeps
/// custom attributes in a hash map, so their order (not their content) varies between processes; sorting
/// makes equal images equal bytes. The header's length does not change, so the offset table stays valid.
pub fn sort_header_attributes(bytes: &mut [u8]) -> Option<()> {
    // Magic number and version field, then attributes: name\0 type\0 size:i32 value, ended by a \0.
    let mut pos = 8;
    let mut attributes: Vec<(Vec<u8>, Vec<u8>)> = Vec::new();
    loop {
        if *bytes.get(pos)? == 0 {
            break;
        }
        let start = pos;
        let name_end = pos + bytes.get(pos..)?.iter().position(|&b| b == 0)?;
        let type_end = name_end + 1 + bytes.get(name_end + 1..)?.iter().position(|&b| b == 0)?;
        let size = i32::from_le_bytes(bytes.get(type_end + 1..type_end + 5)?.try_into().ok()?);
        let end = type_end + 5 + usize::try_from(size).ok()?;
        bytes.get(start..end)?;
        attributes.push((bytes[start..name_end].to_vec(), bytes[start..end].to_vec()));
        pos = end;
    }
    attributes.sort();
    let mut out = 8;
    for (_, raw) in attributes {
        bytes[out..out + raw.len()].copy_from_slice(&raw);
        out += raw.len();
    }
    Some(())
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
/// (hue kept by scaling all three channels by the luminance mapping), sRGB-encoded.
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
            ((m / peak).log10() / decades + 1.0).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let k = if m > 0.0 { level / m } else { 0.0 };
        for v in [r, g, b] {
            out.push((srgb_encode(v * k) * 255.0).round() as u8);
        }
    }
    out
}

/// Refuses an EXR whose header cannot be read or whose first layer is empty or larger than
/// `MAX_IMAGE_SIDE`, before any pixel is decoded (no allocation from a hostile size field).
/// Something an input image is read from: a buffered file, or bytes in memory (fuzz targets).
pub trait ImageSource: std::io::BufRead + std::io::Seek {}
impl<T: std::io::BufRead + std::io::Seek> ImageSource for T {}

/// Opens `path` for reading as an [`ImageSource`].
fn open_source(path: &Path) -> Result<std::io::BufReader<std::fs::File>, Error> {
    std::fs::File::open(path)
        .map(std::io::BufReader::new)
        .map_err(|source| Error::Read {
            path: path.to_path_buf(),
            source,
        })
}

/// Reads an EXR's header and refuses sides outside 1..=`MAX_IMAGE_SIDE` before any pixel is
/// allocated; leaves `source` at its start.
fn check_exr_size(
    source: &mut dyn ImageSource,
    bad: &dyn Fn(String) -> Error,
    square: bool,
) -> Result<(), Error> {
    let meta = exr::meta::MetaData::read_from_buffered(&mut *source, false)
        .map_err(|e| bad(format!("not a readable EXR ({e})")))?;
    source
        .rewind()
        .map_err(|e| bad(format!("cannot rewind ({e})")))?;
    let size = meta
        .headers
        .first()
        .map(|h| h.layer_size)
        .ok_or_else(|| bad("EXR without layers".into()))?;
    if size.0 == 0 || size.1 == 0 || size.0 > MAX_IMAGE_SIDE || size.1 > MAX_IMAGE_SIDE {
        return Err(bad(format!(
            "size {}x{}: allowed sides 1..={MAX_IMAGE_SIDE}",
            size.0, size.1
        )));
    }
    if square && size.0 != size.1 {
        return Err(not_square(size.0, size.1, bad));
    }
    Ok(())
}

fn not_square(w: usize, h: usize, bad: &dyn Fn(String) -> Error) -> Error {
    bad(format!(
        "size {w}x{h}: allowed a square image (it spans the square aperture grid)"
    ))
}

/// Decodes a PNG, JPEG or Radiance HDR, refusing sides outside 1..=`MAX_IMAGE_SIDE` (and, with
/// `square`, unequal sides) from its header, before decoding pixels: a small file declaring a huge image
/// costs nothing. Returns the image and its detected format.
fn decode_image(
    source: &mut dyn ImageSource,
    bad: &dyn Fn(String) -> Error,
    square: bool,
) -> Result<(image::DynamicImage, Option<image::ImageFormat>), Error> {
    use image::ImageDecoder;
    let reader = image::ImageReader::new(source)
        .with_guessed_format()
        .map_err(|e| bad(format!("cannot read ({e})")))?;
    let format = reader.format();
    let decoder = reader
        .into_decoder()
        .map_err(|e| bad(format!("not a readable image ({e})")))?;
    let (w, h) = decoder.dimensions();
    if w == 0 || h == 0 || w as usize > MAX_IMAGE_SIDE || h as usize > MAX_IMAGE_SIDE {
        return Err(bad(format!(
            "size {w}x{h}: allowed sides 1..={MAX_IMAGE_SIDE}"
        )));
    }
    if square && w != h {
        return Err(not_square(w as usize, h as usize, bad));
    }
    let img = image::DynamicImage::from_decoder(decoder)
        .map_err(|e| bad(format!("not a readable image ({e})")))?;
    Ok((img, format))
}

/// Reads a grey aperture image (PNG: luminance / max code; EXR: the Y channel, else R, else the first)
/// and resamples it bilinearly to `n` × `n` over the whole grid. Values are clamped to 0..=1.
pub fn load_aperture_image(path: &Path, n: usize) -> Result<Vec<f32>, Error> {
    let is_exr = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    aperture_from_source(&mut open_source(path)?, is_exr, n, path)
}

/// [`load_aperture_image`] on an open source; `path` names it in messages.
pub fn aperture_from_source(
    source: &mut dyn ImageSource,
    is_exr: bool,
    n: usize,
    path: &Path,
) -> Result<Vec<f32>, Error> {
    let bad = |m: String| {
        Error::Usage(format!(
            "{}: aperture image: {}",
            path.display(),
            crate::error::one_line(&m)
        ))
    };
    let (w, h, grey) = if is_exr {
        check_exr_size(source, &bad, true)?;
        let image = read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .from_buffered(source)
            .map_err(|e| bad(format!("not a readable EXR ({e})")))?;
        let layer = image.layer_data;
        let channels = &layer.channel_data.list;
        let pick = ["Y", "R"]
            .iter()
            .find_map(|name| channels.iter().find(|c| c.name.eq(name)))
            .or_else(|| channels.first())
            .ok_or_else(|| bad("no channels".into()))?;
        let values: Vec<f32> = pick.sample_data.values_as_f32().collect();
        (layer.size.0, layer.size.1, values)
    } else {
        let (img, _) = decode_image(source, &bad, true)?;
        let (w, h) = (img.width(), img.height());
        let luma = img.to_luma32f();
        (w as usize, h as usize, luma.into_raw())
    };
    if w != h {
        return Err(bad(format!(
            "size {w}x{h}: allowed a square image (it spans the square aperture grid)"
        )));
    }
    if grey.iter().any(|v| !v.is_finite()) {
        return Err(bad(
            "contains NaN or infinite values: allowed finite transmissions 0..=1".into(),
        ));
    }
    Ok(resample_square(&grey, w, n)
        .into_iter()
        .map(|v| v.clamp(0.0, 1.0))
        .collect())
}

/// Bilinear resampling of a square `w` × `w` plane to `n` × `n` (pixel centres aligned).
pub fn resample_square(src: &[f32], w: usize, n: usize) -> Vec<f32> {
    if w == n {
        return src.to_vec();
    }
    let scale = w as f64 / n as f64;
    let map = |k: usize| {
        let x = ((k as f64 + 0.5) * scale - 0.5).clamp(0.0, (w - 1) as f64);
        let i = (x.floor() as usize).min(w.saturating_sub(2));
        (i, (x - i as f64) as f32)
    };
    let mut out = vec![0.0; n * n];
    for r in 0..n {
        let (i, fy) = map(r);
        let i1 = (i + 1).min(w - 1);
        for c in 0..n {
            let (j, fx) = map(c);
            let j1 = (j + 1).min(w - 1);
            let top = src[i * w + j] * (1.0 - fx) + src[i * w + j1] * fx;
            let bottom = src[i1 * w + j] * (1.0 - fx) + src[i1 * w + j1] * fx;
            out[r * n + c] = top * (1.0 - fy) + bottom * fy;
        }
    }
    out
}

/// Encodes an HDR RGB image (cd/m²) as a float32 EXR with frame attributes, in memory.
pub fn hdr_exr_bytes(
    image: &crate::util::image::HdrImage,
    frame: u64,
    time_s: f64,
    path: &Path,
) -> Result<Vec<u8>, Error> {
    let plane = |c: usize| image.rgb.iter().map(|p| p[c]).collect::<Vec<f32>>();
    let list: smallvec::SmallVec<[AnyChannel<FlatSamples>; 4]> = ["R", "G", "B"]
        .iter()
        .enumerate()
        .map(|(c, name)| AnyChannel::new(*name, FlatSamples::F32(plane(c))))
        .collect();
    let mut attributes = LayerAttributes::named("frame");
    attributes.other.insert(
        Text::from("frame"),
        AttributeValue::I32(frame.min(i32::MAX as u64) as i32),
    );
    attributes
        .other
        .insert(Text::from("timeSeconds"), AttributeValue::F64(time_s));
    attributes.other.insert(
        Text::from("units"),
        AttributeValue::Text(Text::from("cd/m2 (linear Rec.709)")),
    );
    let layer = Layer::new(
        (image.width, image.height),
        attributes,
        EXR_ENCODING,
        AnyChannels::sort(list),
    );
    encode_layer(layer, path)
}

/// Reads an input frame for `apply`: OpenEXR (R, G, B channels, linear, taken as cd/m²), Radiance .hdr
/// (linear, taken as cd/m²), or PNG/JPEG (sRGB-decoded to linear and scaled so 1.0 is `peak_cd_m2`).
pub fn load_input_frame(
    path: &Path,
    peak_cd_m2: f64,
) -> Result<crate::util::image::HdrImage, Error> {
    let is_exr = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    input_frame_from_source(&mut open_source(path)?, is_exr, peak_cd_m2, path)
}

/// [`load_input_frame`] on an open source; `path` names it in messages.
pub fn input_frame_from_source(
    source: &mut dyn ImageSource,
    is_exr: bool,
    peak_cd_m2: f64,
    path: &Path,
) -> Result<crate::util::image::HdrImage, Error> {
    let bad = |m: String| {
        Error::Usage(format!(
            "{}: {}",
            path.display(),
            crate::error::one_line(&m)
        ))
    };
    let (w, h, rgb): (usize, usize, Vec<[f32; 3]>) = if is_exr {
        check_exr_size(source, &bad, false)?;
        let image = read()
            .no_deep_data()
            .largest_resolution_level()
            .rgba_channels(
                |resolution, _| {
                    (
                        resolution.width(),
                        vec![[0f32; 3]; resolution.width() * resolution.height()],
                    )
                },
                |(w, pixels): &mut (usize, Vec<[f32; 3]>),
                 position,
                 (r, g, b, _a): (f32, f32, f32, f32)| {
                    pixels[position.y() * *w + position.x()] = [r, g, b]
                },
            )
            .first_valid_layer()
            .all_attributes()
            .from_buffered(source)
            .map_err(|e| bad(format!("not a readable RGB EXR ({e})")))?;
        let (w, pixels) = image.layer_data.channel_data.pixels;
        (w, pixels.len() / w.max(1), pixels)
    } else {
        let (img, format) = decode_image(source, &bad, false)?;
        let (w, h) = (img.width() as usize, img.height() as usize);
        let linear = format == Some(image::ImageFormat::Hdr);
        let data = img.to_rgb32f();
        let scale = if linear { 1.0 } else { peak_cd_m2 as f32 };
        let decode = |v: f32| if linear { v } else { srgb_decode(v) * scale };
        (
            w,
            h,
            data.pixels()
                .map(|p| [decode(p[0]), decode(p[1]), decode(p[2])])
                .collect(),
        )
    };
    if rgb
        .iter()
        .any(|p| p.iter().any(|v| !v.is_finite() || *v < 0.0))
    {
        return Err(bad(
            "contains NaN, infinite or negative values: allowed finite radiance >= 0".into(),
        ));
    }
    Ok(crate::util::image::HdrImage {
        width: w,
        height: h,
        rgb,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_frames_are_refused_not_written() {
        let mut img = crate::util::image::HdrImage::new(4, 4);
        img.rgb[5] = [0.0, f32::INFINITY, 0.0];
        let err = hdr_exr_bytes(&img, 3, 0.1, Path::new("frame_0003.exr"))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("frame_0003.exr")
                && err.contains("non-finite")
                && err.contains("channel G"),
            "{err}"
        );
        img.rgb[5] = [0.0, 1.0, 0.0];
        assert!(hdr_exr_bytes(&img, 3, 0.1, Path::new("frame_0003.exr")).is_ok());
    }
}
