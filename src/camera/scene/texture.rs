//! Image textures on meshes: MTL `map_Kd` / `map_Ke` and glTF base-colour / emissive textures.
//!
//! A texture is decoded once (PNG or JPEG through the image crate) into linear Rec. 709 RGB: 8-bit codes
//! through the sRGB transfer function (IEC 61966-2-1, `util::colour::srgb_decode`), as both formats
//! store colour, by a 256-entry table of it; 16-bit codes through the function itself. It is sampled bilinearly at texel
//! centres (texel (i, j) covers [i, i+1) × [j, j+1) of the image in pixels), with the coordinate wrapped
//! (repeat, the default of MTL and glTF), mirrored or clamped per axis. Texture coordinates follow OBJ and
//! glTF differently: OBJ's v runs up the image (row 0 at v = 1), glTF's down (row 0 at v = 0); the
//! loaders flip OBJ's so that a [`Texture`] always takes image coordinates, v down.

use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::util::colour::srgb_decode;

/// How a coordinate outside 0..1 is brought back in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    /// The image tiles the plane.
    Repeat,
    /// The image tiles the plane, every other copy mirrored (glTF MIRRORED_REPEAT).
    Mirror,
    /// The edge texels extend outwards (MTL `-clamp on`, glTF CLAMP_TO_EDGE).
    Clamp,
}

/// A decoded image texture and how coordinates reach it.
#[derive(Clone, Debug)]
pub struct Texture {
    /// Width in texels.
    pub width: usize,
    /// Height in texels.
    pub height: usize,
    /// Linear RGB texels, row 0 at the image's top; shared by the materials that use the same file.
    pub texels: Arc<Vec<[f32; 3]>>,
    /// Wrapping along u and v.
    pub wrap: [Wrap; 2],
    /// Coordinates are `offset + scale · uv` before wrapping (MTL `-o`, `-s`).
    pub offset: Vec2,
    /// See `offset`.
    pub scale: Vec2,
}

/// A decoded image: width, height and its linear RGB texels, shared by the textures that use it.
pub type Decoded = (usize, usize, Arc<Vec<[f32; 3]>>);

/// Decodes a PNG or JPEG into linear RGB texels (alpha dropped), or says why not.
pub fn decode(bytes: &[u8]) -> Result<Decoded, String> {
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| e.to_string())?;
    // A texture may be large, but not so large that its decoded texels exhaust memory.
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(1 << 30);
    reader.limits(limits);
    let image = reader.decode().map_err(|e| e.to_string())?;
    let (w, h) = (image.width() as usize, image.height() as usize);
    if w == 0 || h == 0 {
        return Err("the image is empty".into());
    }
    let texels: Vec<[f32; 3]> = match image {
        image::DynamicImage::ImageRgb16(_)
        | image::DynamicImage::ImageRgba16(_)
        | image::DynamicImage::ImageLuma16(_)
        | image::DynamicImage::ImageLumaA16(_) => image
            .to_rgb16()
            .pixels()
            .map(|p| p.0.map(|c| srgb_decode(f32::from(c) / 65535.0)))
            .collect(),
        _ => {
            let table: Vec<f32> = (0..=255u8)
                .map(|c| srgb_decode(f32::from(c) / 255.0))
                .collect();
            image
                .to_rgb8()
                .pixels()
                .map(|p| p.0.map(|c| table[usize::from(c)]))
                .collect()
        }
    };
    Ok((w, h, Arc::new(texels)))
}

impl Texture {
    /// A texture of decoded `texels`, repeating, with no offset or scale.
    pub fn new(width: usize, height: usize, texels: Arc<Vec<[f32; 3]>>) -> Self {
        Self {
            width,
            height,
            texels,
            wrap: [Wrap::Repeat; 2],
            offset: Vec2::ZERO,
            scale: Vec2::ONE,
        }
    }

    /// The bilinearly interpolated linear RGB at image coordinates `uv` (v down; 1 is the image's size).
    pub fn sample(&self, uv: Vec2) -> Vec3 {
        let uv = self.offset + self.scale * uv;
        if !uv.is_finite() {
            return Vec3::from(self.texels[0]);
        }
        // Texel centres sit at half-integers: x = u·W − ½ between texels ⌊x⌋ and ⌊x⌋ + 1.
        let (x0, x1, fx) = taps(uv.x * self.width as f32 - 0.5, self.width, self.wrap[0]);
        let (y0, y1, fy) = taps(uv.y * self.height as f32 - 0.5, self.height, self.wrap[1]);
        let at = |x: usize, y: usize| Vec3::from(self.texels[y * self.width + x]);
        let top = at(x0, y0).lerp(at(x1, y0), fx);
        let bottom = at(x0, y1).lerp(at(x1, y1), fx);
        top.lerp(bottom, fy)
    }
}

/// The two texels either side of position `x` (in texels, centres at integers) along an axis of `n`
/// texels, and the weight of the second.
fn taps(x: f32, n: usize, wrap: Wrap) -> (usize, usize, f32) {
    let floor = x.floor();
    let f = x - floor;
    // Far outside the image the position is reduced first, so that the integer below stays exact.
    let i = floor as i64;
    let index = |k: i64| -> usize {
        let n = n as i64;
        let k = match wrap {
            Wrap::Repeat => k.rem_euclid(n),
            Wrap::Mirror => {
                let k = k.rem_euclid(2 * n);
                if k < n { k } else { 2 * n - 1 - k }
            }
            Wrap::Clamp => k.clamp(0, n - 1),
        };
        k as usize
    };
    (index(i), index(i.saturating_add(1)), f)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker() -> Texture {
        // 2 × 2: black, white / white, black.
        let t = vec![[0.0; 3], [1.0; 3], [1.0; 3], [0.0; 3]];
        Texture::new(2, 2, Arc::new(t))
    }

    #[test]
    fn texel_centres_give_their_texels_and_between_them_the_mean() {
        let t = checker();
        assert_eq!(t.sample(Vec2::new(0.25, 0.25)).x, 0.0);
        assert_eq!(t.sample(Vec2::new(0.75, 0.25)).x, 1.0);
        assert_eq!(t.sample(Vec2::new(0.5, 0.25)).x, 0.5);
        // Repeat: u = 1.25 is u = 0.25; the edge blends texel 1 with texel 0 of the next copy.
        assert_eq!(t.sample(Vec2::new(1.25, 0.25)).x, 0.0);
        assert_eq!(t.sample(Vec2::new(0.0, 0.25)).x, 0.5);
        let mut c = checker();
        c.wrap = [Wrap::Clamp; 2];
        assert_eq!(c.sample(Vec2::new(0.0, 0.25)).x, 0.0);
        assert_eq!(c.sample(Vec2::new(-7.0, 0.25)).x, 0.0);
        c.wrap = [Wrap::Mirror; 2];
        assert_eq!(c.sample(Vec2::new(1.25, 0.25)).x, 1.0);
    }

    #[test]
    fn srgb_codes_decode_to_the_formula() {
        assert_eq!(srgb_decode(0.0), 0.0);
        assert!((srgb_decode(1.0) - 1.0).abs() < 1e-6);
        // Code 128: 0.21586 (IEC 61966-2-1).
        assert!((srgb_decode(128.0 / 255.0) - 0.215861).abs() < 1e-5);
    }
}
