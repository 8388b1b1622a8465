//! glTF materials as eyeglare reads them: a diffuse surface whose albedo is `baseColorFactor` (its RGB;
//! alpha, metalness and roughness are not modelled) times `baseColorTexture`, and whose emitted radiance
//! is `emissiveFactor` × `KHR_materials_emissive_strength` × `emissiveTexture` × the mesh's
//! `emission_scale`, read in cd/m².
//!
//! glTF gives emission no photometric unit (the strength extension only scales it), so the unit is
//! eyeglare's choice, the same as for MTL `Ke`: one unit of emission is a luminance of 1 cd/m². A lamp's
//! bulb of 5·10⁴ cd/m² is then `emissiveFactor` [1, 1, 1] with a strength of 5·10⁴, or a strength of 1
//! and `emission_scale` 5·10⁴. Texture colours are sRGB-decoded; a texture that cannot be read is left
//! out with a warning, as Blender and assimp do.

use std::collections::HashMap;
use std::path::Path;

use glam::{Vec2, Vec3};

use crate::camera::scene::gltf::data::image_bytes;
use crate::camera::scene::texture::{self, Decoded, Texture, Wrap};
use crate::camera::scene::types::{FileReader, MAX_RADIANCE_CD_M2, Material, MeshEntry, Scene};

/// A number as messages print it (at most 6 significant digits).
fn compact(x: f32) -> String {
    crate::error::compact_number(&x.to_string())
}

/// A glTF file's materials as they are appended to a scene, made on first use.
pub struct Materials<'a> {
    /// The file's directory (for image URIs).
    dir: &'a Path,
    /// The file's buffers.
    buffers: &'a [Vec<u8>],
    /// How its images are read.
    read: &'a FileReader,
    /// glTF material index (None: the default material) → scene material and the coordinate sets that
    /// its albedo and emission textures read.
    made: HashMap<Option<usize>, (u32, [u32; 2])>,
    /// Decoded images by index (None where they could not be read).
    images: HashMap<usize, Option<Decoded>>,
}

impl<'a> Materials<'a> {
    /// No materials made yet.
    pub fn new(dir: &'a Path, buffers: &'a [Vec<u8>], read: &'a FileReader) -> Self {
        Self {
            dir,
            buffers,
            read,
            made: HashMap::new(),
            images: HashMap::new(),
        }
    }

    /// The scene material for glTF `material` and the TEXCOORD sets of its albedo and emission
    /// textures; made and appended on first use.
    pub fn get(
        &mut self,
        material: &::gltf::Material,
        scene: &mut Scene,
        entry: &MeshEntry,
        warnings: &mut Vec<String>,
    ) -> Result<(u32, [u32; 2]), String> {
        if let Some(&made) = self.made.get(&material.index()) {
            return Ok(made);
        }
        let what = material
            .index()
            .map_or("the default material".to_string(), |i| {
                format!("material {i}")
            });
        let pbr = material.pbr_metallic_roughness();
        let [r, g, b, _] = pbr.base_color_factor();
        let kd = Vec3::new(r, g, b);
        let strength = material.emissive_strength().unwrap_or(1.0);
        let ke = Vec3::from(material.emissive_factor()) * strength * entry.emission_scale;
        if !(kd.is_finite()
            && ke.is_finite()
            && ke.min_element() >= 0.0
            && ke.max_element() <= MAX_RADIANCE_CD_M2)
        {
            return Err(format!(
                "{what}: emissiveFactor × emissive strength {} × emission_scale {} = {} cd/m²: allowed \
                 finite factors and an emission in 0..=1e20 cd/m²",
                compact(strength),
                compact(entry.emission_scale),
                compact(ke.max_element())
            ));
        }
        let mut sets = [0, 0];
        let mut map =
            |info: Option<::gltf::texture::Info>, slot: usize, warnings: &mut Vec<String>| {
                let info = info?;
                sets[slot] = info.tex_coord();
                let t = self.texture(&info.texture(), &what, warnings)?;
                scene.textures.push(t);
                Some(scene.textures.len() as u32 - 1)
            };
        let kd_map = map(pbr.base_color_texture(), 0, warnings);
        let ke_map = map(material.emissive_texture(), 1, warnings);
        scene.materials.push(Material {
            kd: kd.clamp(Vec3::ZERO, Vec3::ONE),
            ke,
            kd_map,
            ke_map,
        });
        let made = (scene.materials.len() as u32 - 1, sets);
        self.made.insert(material.index(), made);
        Ok(made)
    }

    /// The texture `t` (its image decoded once, its sampler's wrapping), or None with a warning.
    fn texture(
        &mut self,
        t: &::gltf::Texture,
        what: &str,
        warnings: &mut Vec<String>,
    ) -> Option<Texture> {
        let image = t.source();
        let (dir, buffers, read) = (self.dir, self.buffers, self.read);
        let decoded = self.images.entry(image.index()).or_insert_with(|| {
            match image_bytes(&image, buffers, dir, read).and_then(|b| texture::decode(&b)) {
                Ok(decoded) => Some(decoded),
                Err(e) => {
                    warnings.push(format!(
                        "{what}: image {}: cannot load ({e}); left out",
                        image.index()
                    ));
                    None
                }
            }
        });
        let (w, h, texels) = decoded.as_ref()?;
        let mut texture = Texture::new(*w, *h, texels.clone());
        let wrap = |m: ::gltf::texture::WrappingMode| match m {
            ::gltf::texture::WrappingMode::ClampToEdge => Wrap::Clamp,
            ::gltf::texture::WrappingMode::MirroredRepeat => Wrap::Mirror,
            ::gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
        };
        let sampler = t.sampler();
        texture.wrap = [wrap(sampler.wrap_s()), wrap(sampler.wrap_t())];
        texture.offset = Vec2::ZERO;
        Some(texture)
    }
}
