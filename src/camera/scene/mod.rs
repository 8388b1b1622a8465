//! Scenes: a TOML file naming OBJ meshes (with MTL materials), point and spot lights, a sky and the camera;
//! or the built-in `demo` night street.
//!
//! Units: metres, radiance and luminance in cd/m², luminous intensity in candela. Colours are linear
//! Rec. 709 RGB. MTL `Kd` is the diffuse albedo, `Ke` the emitted radiance (cd/m² per channel, scaled by the
//! mesh's `emission_scale`). Paths in a scene file are relative to the file. Errors name the file and,
//! for text formats, the line.

pub mod demo;

use std::path::{Path, PathBuf};

use glam::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

use crate::camera::bvh::Triangle;
use crate::error::Error;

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
            keyframes: Vec::new(),
        }
    }
}

/// One mesh entry of a scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshEntry {
    /// OBJ path, relative to the scene file.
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
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Diffuse albedo (linear RGB, 0..=1).
    pub kd: Vec3,
    /// Emitted radiance, cd/m² per channel.
    pub ke: Vec3,
}

/// A loaded scene: triangles, materials, lights, sky and camera.
#[derive(Clone, Debug)]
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
}

/// Reads a whole file: how a scene reaches its scene file, OBJs and MTLs.
pub type FileReader = dyn Fn(&Path) -> std::io::Result<Vec<u8>>;

fn bad(file: &Path, line: usize, message: String) -> Error {
    let message = crate::error::one_line(&message);
    if line > 0 {
        Error::Usage(format!("{}:{line}: {message}", file.display()))
    } else {
        Error::Usage(format!("{}: {message}", file.display()))
    }
}

impl Scene {
    /// Loads `demo` (built in) or a scene file.
    pub fn load(name: &str) -> Result<Self, Error> {
        if name == "demo" {
            return Ok(crate::camera::scene::demo::demo());
        }
        Self::load_from(Path::new(name), &|p: &Path| std::fs::read(p))
    }

    /// Loads the scene file `path` and the OBJ/MTL files it names, all read through `read` (the file
    /// system in [`Scene::load`]; memory in the fuzz targets).
    pub fn load_from(path: &Path, read: &FileReader) -> Result<Self, Error> {
        let bytes = read(path).map_err(|e| Error::Read {
            path: path.to_path_buf(),
            source: e,
        })?;
        let text = String::from_utf8(bytes)
            .map_err(|_| bad(path, 0, "not a text scene file (invalid UTF-8)".into()))?;
        let file: SceneFile = toml::from_str(&text).map_err(|e| {
            let line = e.span().map_or(0, |s| {
                text[..s.start.min(text.len())].matches('\n').count() + 1
            });
            bad(path, line, e.message().replace('\n', " "))
        })?;
        validate_file(&file, path)?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let mut scene = Scene {
            triangles: Vec::new(),
            materials: Vec::new(),
            lights: file.light,
            sky: file.sky,
            camera: file.camera,
        };
        for entry in &file.mesh {
            load_obj(&mut scene, &dir.join(&entry.path), entry, read)?;
        }
        Ok(scene)
    }
}

fn validate_file(file: &SceneFile, path: &Path) -> Result<(), Error> {
    let c = &file.camera;
    let finite3 = |v: &[f32; 3]| v.iter().all(|x| x.is_finite());
    let check = |ok: bool, what: String| if ok { Ok(()) } else { Err(bad(path, 0, what)) };
    check(
        finite3(&c.eye) && finite3(&c.look_at) && finite3(&c.up),
        "camera.eye/look_at/up: allowed finite numbers".into(),
    )?;
    check(
        Vec3::from(c.look_at) != Vec3::from(c.eye),
        "camera.look_at equals camera.eye: allowed a distinct view point".into(),
    )?;
    let w = (Vec3::from(c.look_at) - Vec3::from(c.eye)).normalize_or_zero();
    check(
        w.cross(Vec3::from(c.up)).length() > 1e-6,
        "camera.up is parallel to the view direction: allowed another up".into(),
    )?;
    check(
        (1.0..=170.0).contains(&c.vfov_deg),
        format!("camera.vfov_deg = {}: allowed 1..=170", c.vfov_deg),
    )?;
    check(
        (1..=16384).contains(&c.width),
        format!("camera.width = {}: allowed 1..=16384", c.width),
    )?;
    check(
        (1..=16384).contains(&c.height),
        format!("camera.height = {}: allowed 1..=16384", c.height),
    )?;
    check(
        (1.0..=1000.0).contains(&c.camera_constant_mm),
        format!(
            "camera.camera_constant_mm = {}: allowed 1..=1000",
            c.camera_constant_mm
        ),
    )?;
    check(
        (0.0..=1000.0).contains(&c.aperture_mm),
        format!("camera.aperture_mm = {}: allowed 0..=1000", c.aperture_mm),
    )?;
    check(
        (0.01..=1e6).contains(&c.focus_distance_m),
        format!(
            "camera.focus_distance_m = {}: allowed 0.01..=1e6",
            c.focus_distance_m
        ),
    )?;
    check(
        (1..=4096).contains(&c.lens_samples),
        format!("camera.lens_samples = {}: allowed 1..=4096", c.lens_samples),
    )?;
    for (i, k) in c.keyframes.iter().enumerate() {
        check(
            k.time_s.is_finite() && finite3(&k.eye) && finite3(&k.look_at),
            format!("camera.keyframes[{i}]: allowed finite numbers"),
        )?;
    }
    for (i, l) in file.light.iter().enumerate() {
        check(
            finite3(&l.position)
                && finite3(&l.direction)
                && l.intensity_cd.is_finite()
                && l.intensity_cd >= 0.0,
            format!(
                "light[{i}]: position, direction finite and intensity_cd = {} >= 0 allowed",
                l.intensity_cd
            ),
        )?;
        check(
            l.colour.iter().all(|x| x.is_finite() && *x >= 0.0),
            format!("light[{i}].colour: allowed finite values >= 0"),
        )?;
        check(
            (0.1..=90.0).contains(&l.cone_deg),
            format!("light[{i}].cone_deg = {}: allowed 0.1..=90", l.cone_deg),
        )?;
    }
    check(
        file.sky.radiance_cd_m2.is_finite() && file.sky.radiance_cd_m2 >= 0.0,
        format!(
            "sky.radiance_cd_m2 = {}: allowed finite >= 0",
            file.sky.radiance_cd_m2
        ),
    )?;
    for (i, m) in file.mesh.iter().enumerate() {
        check(
            m.scale.is_finite()
                && m.scale > 0.0
                && m.emission_scale.is_finite()
                && m.emission_scale >= 0.0,
            format!(
                "mesh[{i}]: scale = {} > 0 and emission_scale = {} >= 0 allowed",
                m.scale, m.emission_scale
            ),
        )?;
    }
    Ok(())
}

/// Checks an OBJ's vertex and face lines before loading, so errors can name the line.
fn prevalidate_obj(path: &Path, text: &str) -> Result<Option<(usize, String)>, Error> {
    let mut vertices = 0i64;
    let mut mtllib = None;
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw.trim();
        let mut parts = line.split_whitespace();
        match parts.next() {
            Some("v") => {
                let coords: Vec<&str> = parts.collect();
                if coords.len() < 3 {
                    return Err(bad(
                        path,
                        line_no,
                        format!("vertex with {} coordinates: allowed 3", coords.len()),
                    ));
                }
                for c in &coords[..3] {
                    match c.parse::<f32>() {
                        Ok(v) if v.is_finite() => {}
                        _ => {
                            return Err(bad(
                                path,
                                line_no,
                                format!("vertex coordinate {c:?}: allowed a finite number"),
                            ));
                        }
                    }
                }
                vertices += 1;
            }
            Some("f") => {
                let corners: Vec<&str> = parts.collect();
                if corners.len() < 3 {
                    return Err(bad(
                        path,
                        line_no,
                        format!("face with {} corners: allowed 3 or more", corners.len()),
                    ));
                }
                for corner in corners {
                    let index = corner.split('/').next().unwrap_or("");
                    let ok = match index.parse::<i64>() {
                        Ok(k) if k > 0 => k <= vertices,
                        Ok(k) if k < 0 => -k <= vertices,
                        _ => false,
                    };
                    if !ok {
                        return Err(bad(
                            path,
                            line_no,
                            format!(
                                "face index {index:?}: allowed 1..={vertices} or -1..=-{vertices} (vertices so far)"
                            ),
                        ));
                    }
                }
            }
            Some("mtllib") => mtllib = Some((line_no, parts.collect::<Vec<_>>().join(" "))),
            _ => {}
        }
    }
    Ok(mtllib)
}

/// Checks an MTL's colour lines (Ka, Kd, Ks, Ke: three numbers) before tobj parses it, naming the line.
fn prevalidate_mtl(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let text = std::str::from_utf8(bytes)
        .map_err(|_| bad(path, 0, "not a text MTL file (invalid UTF-8)".into()))?;
    for (i, line) in text.lines().enumerate() {
        let mut parts = line.split_whitespace();
        if let Some(key @ ("Ka" | "Kd" | "Ks" | "Ke")) = parts.next() {
            let values: Vec<&str> = parts.take(3).collect();
            let numbers = values.iter().all(|v| v.parse::<f32>().is_ok());
            if values.len() < 3 || !numbers {
                return Err(bad(
                    path,
                    i + 1,
                    format!("{key} {}: allowed three numbers", values.join(" ")),
                ));
            }
        }
    }
    Ok(())
}

fn load_obj(
    scene: &mut Scene,
    path: &Path,
    entry: &MeshEntry,
    read: &FileReader,
) -> Result<(), Error> {
    let bytes = read(path).map_err(|e| Error::Read {
        path: path.to_path_buf(),
        source: e,
    })?;
    let text = String::from_utf8(bytes)
        .map_err(|_| bad(path, 0, "not a text OBJ file (invalid UTF-8)".into()))?;
    let mtllib = prevalidate_obj(path, &text)?;
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ..Default::default()
    };
    let dir = path.parent().unwrap_or(Path::new(""));
    // An MTL error found before tobj parses it (tobj 4.0.5 panics on a colour with under 3 numbers).
    let mtl_error = std::cell::RefCell::new(None);
    let loaded = tobj::load_obj_buf(&mut text.as_bytes(), &options, |mtl| {
        let mtl_path = dir.join(mtl);
        let bytes = read(&mtl_path).map_err(|_| tobj::LoadError::OpenFileFailed)?;
        if let Err(e) = prevalidate_mtl(&mtl_path, &bytes) {
            *mtl_error.borrow_mut() = Some(e);
            return Err(tobj::LoadError::MaterialParseError);
        }
        tobj::load_mtl_buf(&mut bytes.as_slice())
    });
    if let Some(e) = mtl_error.into_inner() {
        return Err(e);
    }
    let (models, materials) = loaded.map_err(|e| bad(path, 0, format!("cannot load OBJ: {e}")))?;
    let materials = match (materials, &mtllib) {
        (Ok(m), _) => m,
        (Err(e), Some((line, name))) => {
            let mtl: PathBuf = path.parent().unwrap_or(Path::new("")).join(name);
            return Err(bad(
                path,
                *line,
                format!("mtllib {}: cannot load ({e})", mtl.display()),
            ));
        }
        (Err(_), None) => Vec::new(),
    };
    let base = scene.materials.len() as u32;
    for m in &materials {
        let kd = m.diffuse.map_or(Vec3::splat(0.5), Vec3::from);
        let ke = m.emissive.map_or(Vec3::ZERO, Vec3::from);
        if !(ke.is_finite() && ke.min_element() >= 0.0 && kd.is_finite()) {
            return Err(bad(
                path,
                0,
                format!(
                    "material {:?}: Kd and Ke allowed finite values >= 0",
                    m.name
                ),
            ));
        }
        scene.materials.push(Material {
            kd: kd.clamp(Vec3::ZERO, Vec3::ONE),
            ke: ke * entry.emission_scale,
        });
    }
    // A default grey for faces without a material.
    let fallback = scene.materials.len() as u32;
    scene.materials.push(Material {
        kd: Vec3::splat(0.5),
        ke: Vec3::ZERO,
    });
    let rotation = Mat3::from_rotation_y(entry.rotate_y_deg.to_radians());
    let transform = |p: Vec3| rotation * (p * entry.scale) + Vec3::from(entry.translate);
    if models.iter().all(|m| m.mesh.indices.is_empty()) {
        return Err(bad(
            path,
            0,
            "no faces: allowed an OBJ with at least one face (f lines)".into(),
        ));
    }
    for model in models {
        let mesh = &model.mesh;
        let material = mesh.material_id.map_or(fallback, |id| base + id as u32);
        let vertex = |k: u32| {
            let k = k as usize * 3;
            transform(Vec3::new(
                mesh.positions[k],
                mesh.positions[k + 1],
                mesh.positions[k + 2],
            ))
        };
        for face in mesh.indices.chunks_exact(3) {
            scene.triangles.push(Triangle {
                v: [vertex(face[0]), vertex(face[1]), vertex(face[2])],
                material,
            });
        }
    }
    Ok(())
}
