//! What a scene is: its camera (with keyframes and lens model), meshes, materials, lights and sky, as the
//! scene file spells them and as the renderer reads them.

use std::path::Path;

use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

use crate::camera::geometry::Triangle;
use crate::camera::scene::texture::Texture;

/// Which depth-of-field model the camera uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LensModel {
    /// Cook et al. 1984: lens samples on a disc of diameter ℓ, all aimed at the ray's point on the plane of
    /// focus.
    ThinLens,
    /// The lectures' variant: eye points displaced in a disc of diameter δ∞ = fℓ/(z_d − f), each camera
    /// sheared so the plane of focus stays put, images averaged.
    Lecture,
}

/// A camera keyframe: position and view point at a time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Keyframe {
    /// Time in s.
    pub time_s: f64,
    /// Eye point, m.
    pub eye: [f32; 3],
    /// View point, m.
    pub look_at: [f32; 3],
}

/// The camera (the lectures' model plus a thin lens).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraConfig {
    /// Eye point e, m.
    pub eye: [f32; 3],
    /// View point p, m.
    pub look_at: [f32; 3],
    /// Up direction u.
    pub up: [f32; 3],
    /// Vertical field of view φ, degrees, 1..=170.
    pub vfov_deg: f32,
    /// Image width W in pixels, 1..=16384.
    pub width: u32,
    /// Image height H in pixels, 1..=16384.
    pub height: u32,
    /// Camera constant d (lens to image plane), mm, 1..=1000. Sets the focal length 1/f = 1/z_d + 1/d.
    pub camera_constant_mm: f32,
    /// Lens aperture diameter ℓ in mm, 0 (pinhole)..=1000.
    pub aperture_mm: f32,
    /// Distance z_d of the plane of focus, m, 0.01..=1e6.
    pub focus_distance_m: f32,
    /// Samples per pixel (stratified lens and pixel jitter), 1..=4096.
    pub lens_samples: u32,
    /// "thin-lens" or "lecture".
    pub lens_model: LensModel,
    /// The camera is the simulated eye: aperture = pupil diameter, d = pupil-retina distance, and the
    /// frame's log-average luminance drives the pupil.
    pub eye_mode: bool,
    /// Take eye, view point, up and vfov from the first perspective camera of the scene's glTF meshes.
    pub from_gltf: bool,
    /// Optional keyframes (linear interpolation of eye and view point; clamped outside).
    pub keyframes: Vec<Keyframe>,
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            eye: [0.0, 1.6, 0.0],
            look_at: [0.0, 1.6, -10.0],
            up: [0.0, 1.0, 0.0],
            vfov_deg: 40.0,
            width: 960,
            height: 540,
            camera_constant_mm: 35.0,
            aperture_mm: 0.0,
            focus_distance_m: 10.0,
            lens_samples: 1,
            lens_model: LensModel::ThinLens,
            eye_mode: false,
            from_gltf: false,
            keyframes: Vec::new(),
        }
    }
}

/// One mesh entry of a scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshEntry {
    /// OBJ, glTF (`.gltf`) or binary glTF (`.glb`) path, relative to the scene file.
    pub path: String,
    /// Uniform scale.
    #[serde(default = "one")]
    pub scale: f32,
    /// Rotation about +y in degrees (applied after scaling).
    #[serde(default)]
    pub rotate_y_deg: f32,
    /// Translation in m (applied last).
    #[serde(default)]
    pub translate: [f32; 3],
    /// Multiplier of the MTL `Ke` emission.
    #[serde(default = "one")]
    pub emission_scale: f32,
}

fn one() -> f32 {
    1.0
}

/// Kind of light.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LightKind {
    /// Emits equally in all directions.
    Point,
    /// A cone around `direction`.
    Spot,
}

/// A point or spot light.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Light {
    /// "point" or "spot".
    pub kind: LightKind,
    /// Position, m.
    pub position: [f32; 3],
    /// Luminous intensity in candela (on the spot's axis), >= 0.
    pub intensity_cd: f32,
    /// Colour (linear RGB; rescaled to luminance 1).
    #[serde(default = "white")]
    pub colour: [f32; 3],
    /// Spot axis.
    #[serde(default = "down")]
    pub direction: [f32; 3],
    /// Spot half-angle in degrees where the intensity falls to 0.
    #[serde(default = "cone")]
    pub cone_deg: f32,
}

fn white() -> [f32; 3] {
    [1.0, 1.0, 1.0]
}
fn down() -> [f32; 3] {
    [0.0, -1.0, 0.0]
}
fn cone() -> f32 {
    30.0
}

/// The dim background.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Sky {
    /// Sky radiance in cd/m² (luminance), >= 0.
    pub radiance_cd_m2: f32,
    /// Sky colour (linear RGB; rescaled to luminance 1).
    pub colour: [f32; 3],
}

impl Default for Sky {
    fn default() -> Self {
        Self {
            radiance_cd_m2: 0.01,
            colour: [0.6, 0.7, 1.0],
        }
    }
}

/// A scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct SceneFile {
    /// The camera.
    pub camera: CameraConfig,
    /// Meshes.
    pub mesh: Vec<MeshEntry>,
    /// Lights.
    pub light: Vec<Light>,
    /// Sky.
    pub sky: Sky,
}

/// A surface material.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Material {
    /// Diffuse albedo (linear RGB, 0..=1), multiplied by `kd_map` where there is one.
    pub kd: Vec3,
    /// Emitted radiance, cd/m² per channel, multiplied by `ke_map` where there is one.
    pub ke: Vec3,
    /// The albedo texture (an index into [`Scene::textures`]): MTL `map_Kd`, glTF baseColorTexture.
    pub kd_map: Option<u32>,
    /// The emission texture: MTL `map_Ke`, glTF emissiveTexture.
    pub ke_map: Option<u32>,
}

/// What a triangle's corners carry besides their positions.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Corners {
    /// Vertex normals for smooth shading (OBJ `vn`, glTF NORMAL), or None for flat.
    pub normals: Option<[Vec3; 3]>,
    /// Texture coordinates, in image coordinates (v down, see [`crate::camera::scene::texture`]).
    pub uvs: Option<[Vec2; 3]>,
}

/// A loaded scene: triangles, materials, lights, sky and camera.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// All triangles.
    pub triangles: Vec<Triangle>,
    /// Materials by index.
    pub materials: Vec<Material>,
    /// Lights.
    pub lights: Vec<Light>,
    /// Sky.
    pub sky: Sky,
    /// Camera.
    pub camera: CameraConfig,
    /// Per triangle, the vertex normals its mesh gives (OBJ `vn`) for smooth shading, or None for flat;
    /// empty when no triangle has them, else as long as `triangles`.
    pub normals: Vec<Option<[Vec3; 3]>>,
    /// Per triangle, its texture coordinates, or None; empty when no triangle has them.
    pub uvs: Vec<Option<[Vec2; 3]>>,
    /// The textures the materials name.
    pub textures: Vec<Texture>,
}

impl Scene {
    /// Adds `tri` with what its corners carry, keeping `normals` and `uvs` each empty or as long as
    /// `triangles`.
    pub fn push_triangle(&mut self, tri: Triangle, corners: Corners) {
        let earlier = self.triangles.len();
        self.triangles.push(tri);
        // The first triangle with normals (or coordinates) gives every earlier one a None.
        if corners.normals.is_some() || !self.normals.is_empty() {
            self.normals.resize(earlier, None);
            self.normals.push(corners.normals);
        }
        if corners.uvs.is_some() || !self.uvs.is_empty() {
            self.uvs.resize(earlier, None);
            self.uvs.push(corners.uvs);
        }
    }

    /// The bytes the scene's decoded textures hold (each image once, however many materials use it).
    pub fn texture_bytes(&self) -> u64 {
        let mut seen: Vec<*const Vec<[f32; 3]>> = Vec::new();
        let mut bytes = 0;
        for t in &self.textures {
            let p = std::sync::Arc::as_ptr(&t.texels);
            if !seen.contains(&p) {
                seen.push(p);
                bytes += (t.texels.len() * std::mem::size_of::<[f32; 3]>()) as u64;
            }
        }
        bytes
    }

    /// The albedo and emission of triangle `original` (its index in `triangles`) at barycentrics `(u, v)`:
    /// the material's colours times its textures at the interpolated coordinates.
    pub fn surface_colours(
        &self,
        original: usize,
        material: u32,
        (u, v): (f32, f32),
    ) -> (Vec3, Vec3) {
        let m = &self.materials[material as usize];
        if m.kd_map.is_none() && m.ke_map.is_none() {
            return (m.kd, m.ke);
        }
        let Some([t0, t1, t2]) = self.uvs.get(original).copied().flatten() else {
            return (m.kd, m.ke);
        };
        let uv = t0 * (1.0 - u - v) + t1 * u + t2 * v;
        let map = |t: Option<u32>| t.map_or(Vec3::ONE, |t| self.textures[t as usize].sample(uv));
        (m.kd * map(m.kd_map), m.ke * map(m.ke_map))
    }
}

/// Reads a whole file: how a scene reaches its scene file, OBJs and MTLs.
pub type FileReader = dyn Fn(&Path) -> std::io::Result<Vec<u8>>;

/// The largest emitted or sky radiance a scene may give, cd/m² (the sun's disc is about 1.6·10⁹): a
/// frame of 16384² such pixels still sums to a finite f32.
pub const MAX_RADIANCE_CD_M2: f32 = 1e20;

/// The largest luminous intensity of a light, cd (the sun's is about 3·10²⁷).
pub const MAX_INTENSITY_CD: f32 = 1e28;
