//! glTF 2.0 meshes (`.gltf` with `.bin` files or embedded `data:` buffers, and binary `.glb`), read
//! through the `gltf` crate (Khronos glTF 2.0 specification; KHR_lights_punctual;
//! KHR_materials_emissive_strength).
//!
//! - The meshes of every node of the default scene (else the first scene, else every root node), each
//!   under its node's world transform and then the scene file's `scale`, `rotate_y_deg`, `translate`.
//!   A node met again on its own path (a cycle) is skipped with a warning; instancing is bounded.
//! - Triangles, triangle strips and fans; points and lines are ignored with a warning. NORMAL gives
//!   smooth shading, TEXCOORD_n the texture coordinates (glTF's are image coordinates already).
//! - Materials: see [`materials`]. Units are metres, as glTF's.
//! - KHR_lights_punctual point and spot lights in candela, as the extension defines them. A spot's
//!   `outerConeAngle` is eyeglare's cone, with its smooth fall-off from 80 % of it (the inner angle is
//!   not used); `range` is ignored (the inverse square law holds everywhere); directional lights are
//!   ignored with a warning.
//! - The first perspective camera met in the node walk, when the scene file sets
//!   `[camera] from_gltf = true`: its eye, view direction (−z), up (+y) and `yfov`.
//!
//! A file that is not valid glTF 2.0, names a buffer that is missing or short, has an index or accessor
//! out of range, accessors of the wrong type, non-finite values, or requires an extension eyeglare does
//! not read (such as KHR_draco_mesh_compression) is refused with one line naming the file and the fault.

pub mod data;
pub mod materials;
pub mod primitives;

use std::path::Path;

use glam::{Mat4, Vec3};

use crate::camera::scene::gltf::data::buffers;
use crate::camera::scene::gltf::materials::Materials;
use crate::camera::scene::obj::bad;
use crate::camera::scene::types::{
    FileReader, Light, LightKind, MAX_INTENSITY_CD, MeshEntry, Scene,
};
use crate::error::Error;

/// The most node instances a file may expand to (nodes shared by several parents count each time).
const MAX_INSTANCES: usize = 1 << 20;

/// The most triangles a file may expand to.
const MAX_TRIANGLES: usize = 1 << 26;

/// A camera read from a glTF file: eye, view point and up (m), and the vertical field of view (degrees).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GltfCamera {
    /// Eye point, m.
    pub eye: Vec3,
    /// A point one metre along the view direction.
    pub look_at: Vec3,
    /// Up direction (unit).
    pub up: Vec3,
    /// Vertical field of view, degrees.
    pub vfov_deg: f32,
}

/// Loads one mesh entry's glTF file into `scene`; returns its first perspective camera, if any.
pub fn load_gltf(
    scene: &mut Scene,
    path: &Path,
    entry: &MeshEntry,
    read: &FileReader,
) -> Result<Option<GltfCamera>, Error> {
    let bytes = read(path).map_err(|e| Error::Read {
        path: path.to_path_buf(),
        source: e,
    })?;
    let fail = |m: String| bad(path, 0, m);
    let file = parse(&bytes).map_err(|e| fail(format!("not valid glTF 2.0: {e}")))?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let buffers = buffers(&file.document, file.blob.as_deref(), dir, read).map_err(fail)?;
    let mut warnings = Vec::new();
    let mut walk = Walk {
        scene,
        entry,
        buffers: &buffers,
        materials: Materials::new(dir, &buffers, read),
        camera: None,
        warnings: &mut warnings,
        instances: 0,
    };
    let document = &file.document;
    let roots: Vec<::gltf::Node> = match document
        .default_scene()
        .or_else(|| document.scenes().next())
    {
        Some(s) => s.nodes().collect(),
        None => {
            let mut child = vec![false; document.nodes().len()];
            for n in document.nodes() {
                n.children().for_each(|c| child[c.index()] = true);
            }
            document.nodes().filter(|n| !child[n.index()]).collect()
        }
    };
    let mut on_path = vec![false; document.nodes().len()];
    let result = roots
        .iter()
        .try_for_each(|n| walk.node(n, Mat4::IDENTITY, &mut on_path));
    let camera = walk.camera;
    for w in &warnings {
        eprintln!("eyeglare: warning: {}: {w}", path.display());
    }
    result.map_err(fail)?;
    Ok(camera)
}

/// Parses and validates a glTF or GLB file. The POSITION accessor indices, images' sources and cameras'
/// projections are checked first: gltf 1.4.1's validation indexes the first unchecked and its readers
/// unwrap the others (the first two found by the fuzz target, the third by reading the crate).
fn parse(bytes: &[u8]) -> Result<::gltf::Gltf, String> {
    let file = ::gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| e.to_string())?;
    let json = file.document.into_json();
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = ::gltf::json::validation::Checked::Valid(::gltf::Semantic::Positions);
            if let Some(a) = primitive.attributes.get(&position)
                && a.value() >= json.accessors.len()
            {
                return Err(format!(
                    "meshes[{m}].primitives[{p}].attributes.POSITION = {}: allowed 0..{} (accessors)",
                    a.value(),
                    json.accessors.len()
                ));
            }
        }
    }
    // What the crate's accessors unwrap and its validation lets through.
    for (i, image) in json.images.iter().enumerate() {
        if image.uri.is_none() && (image.buffer_view.is_none() || image.mime_type.is_none()) {
            return Err(format!(
                "images[{i}]: allowed a uri, or a bufferView with a mimeType"
            ));
        }
    }
    for (i, camera) in json.cameras.iter().enumerate() {
        use ::gltf::json::camera::Type;
        use ::gltf::json::validation::Checked;
        let given = match camera.type_ {
            Checked::Valid(Type::Perspective) => camera.perspective.is_some(),
            Checked::Valid(Type::Orthographic) => camera.orthographic.is_some(),
            Checked::Invalid => true, // reported by the validation below
        };
        if !given {
            return Err(format!("cameras[{i}]: its type's projection is missing"));
        }
    }
    let document = ::gltf::Document::from_json(json).map_err(|e| e.to_string())?;
    Ok(::gltf::Gltf {
        document,
        blob: file.blob,
    })
}

/// The state of one file's node walk.
struct Walk<'a, 'b> {
    scene: &'b mut Scene,
    entry: &'b MeshEntry,
    buffers: &'a [Vec<u8>],
    materials: Materials<'a>,
    camera: Option<GltfCamera>,
    warnings: &'b mut Vec<String>,
    instances: usize,
}

impl Walk<'_, '_> {
    /// Adds `node` (under `parent`, its parent's world transform) and its children.
    fn node(
        &mut self,
        node: &::gltf::Node,
        parent: Mat4,
        on_path: &mut [bool],
    ) -> Result<(), String> {
        let i = node.index();
        if on_path[i] {
            self.warnings.push(format!(
                "node {i} is its own ancestor (a cycle); skipped there"
            ));
            return Ok(());
        }
        self.instances += 1;
        if self.instances > MAX_INSTANCES {
            return Err(format!(
                "the nodes expand to over {MAX_INSTANCES} instances: allowed fewer"
            ));
        }
        let local = Mat4::from_cols_array_2d(&node.transform().matrix());
        if !local.is_finite() {
            return Err(format!("node {i}: its transform is not finite"));
        }
        // The node's world transform, then the scene file's placement of the whole file.
        let world = parent * local;
        let placed = self.placement() * world;
        if let Some(mesh) = node.mesh() {
            for p in mesh.primitives() {
                self.primitive(&mesh, &p, placed)
                    .map_err(|e| format!("mesh {} primitive {}: {e}", mesh.index(), p.index()))?;
            }
        }
        if let Some(light) = node.light() {
            self.light(&light, placed)?;
        }
        if let Some(camera) = node.camera()
            && self.camera.is_none()
        {
            self.take_camera(&camera, placed);
        }
        on_path[i] = true;
        let children = node
            .children()
            .try_for_each(|c| self.node(&c, world, on_path));
        on_path[i] = false;
        children
    }

    /// The scene file's transform of the file: scale, then rotation about +y, then translation.
    fn placement(&self) -> Mat4 {
        let e = self.entry;
        Mat4::from_translation(Vec3::from(e.translate))
            * Mat4::from_rotation_y(e.rotate_y_deg.to_radians())
            * Mat4::from_scale(Vec3::splat(e.scale))
    }

    /// Adds a KHR_lights_punctual light at its node's world transform.
    fn light(
        &mut self,
        light: &::gltf::khr_lights_punctual::Light,
        transform: Mat4,
    ) -> Result<(), String> {
        use ::gltf::khr_lights_punctual::Kind;
        let i = light.index();
        let (kind, cone_deg) = match light.kind() {
            Kind::Point => (LightKind::Point, 30.0),
            Kind::Spot {
                outer_cone_angle, ..
            } => (
                LightKind::Spot,
                outer_cone_angle.to_degrees().clamp(0.1, 90.0),
            ),
            Kind::Directional => {
                self.warnings.push(format!(
                    "light {i}: directional lights are not modelled; ignored"
                ));
                return Ok(());
            }
        };
        let intensity = light.intensity();
        let colour = light.color();
        if !(intensity.is_finite()
            && (0.0..=MAX_INTENSITY_CD).contains(&intensity)
            && colour
                .iter()
                .all(|c| c.is_finite() && (0.0..=1e3).contains(c)))
        {
            return Err(format!(
                "light {i}: intensity {intensity} cd and colour: allowed 0..=1e28 cd, colour 0..=1000"
            ));
        }
        let direction = transform.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
        if direction == Vec3::ZERO && kind == LightKind::Spot {
            return Err(format!(
                "light {i}: its node's transform leaves the spot no direction"
            ));
        }
        self.scene.lights.push(Light {
            kind,
            position: transform.transform_point3(Vec3::ZERO).to_array(),
            intensity_cd: intensity,
            colour,
            direction: direction.to_array(),
            cone_deg,
        });
        Ok(())
    }

    /// Takes `camera` (if perspective) as the file's camera.
    fn take_camera(&mut self, camera: &::gltf::Camera, transform: Mat4) {
        match camera.projection() {
            ::gltf::camera::Projection::Perspective(p) => {
                let eye = transform.transform_point3(Vec3::ZERO);
                self.camera = Some(GltfCamera {
                    eye,
                    look_at: eye + transform.transform_vector3(Vec3::NEG_Z).normalize_or_zero(),
                    up: transform.transform_vector3(Vec3::Y).normalize_or_zero(),
                    vfov_deg: p.yfov().to_degrees(),
                });
            }
            ::gltf::camera::Projection::Orthographic(_) => self.warnings.push(format!(
                "camera {}: orthographic cameras are not modelled; skipped",
                camera.index()
            )),
        }
    }
}
