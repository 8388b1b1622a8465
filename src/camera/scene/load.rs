//! Reading a scene: `demo` or a TOML scene file, checked key by key before its meshes (OBJ or glTF) are
//! loaded.

use std::path::Path;

use glam::Vec3;

use crate::camera::scene::gltf::load_gltf;
use crate::camera::scene::obj::{bad, load_obj};
use crate::camera::scene::types::{CameraConfig, FileReader, Scene, SceneFile};
use crate::error::Error;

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
            ..Scene::default()
        };
        let mut camera = None;
        for entry in &file.mesh {
            let mesh = dir.join(&entry.path);
            let extension = mesh
                .extension()
                .and_then(|e| e.to_str())
                .map(str::to_ascii_lowercase);
            if matches!(extension.as_deref(), Some("gltf" | "glb")) {
                let found = load_gltf(&mut scene, &mesh, entry, read)?;
                camera = camera.or(found);
            } else {
                load_obj(&mut scene, &mesh, entry, read)?;
            }
        }
        if scene.camera.from_gltf {
            let c = camera.ok_or_else(|| {
                bad(
                    path,
                    0,
                    "camera.from_gltf = true: no glTF mesh has a perspective camera".into(),
                )
            })?;
            scene.camera.eye = c.eye.to_array();
            scene.camera.look_at = c.look_at.to_array();
            scene.camera.up = c.up.to_array();
            scene.camera.vfov_deg = c.vfov_deg;
            validate_camera(&scene.camera, path)
                .map_err(|e| Error::Usage(format!("{e} (from the glTF camera)")))?;
        }
        Ok(scene)
    }
}

/// Every value of a scene file within what is allowed, before any mesh is read.
fn validate_file(file: &SceneFile, path: &Path) -> Result<(), Error> {
    validate_camera(&file.camera, path)?;
    let c = &file.camera;
    let check = |ok: bool, what: String| if ok { Ok(()) } else { Err(bad(path, 0, what)) };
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
                && (0.0..=crate::camera::scene::types::MAX_INTENSITY_CD).contains(&l.intensity_cd),
            format!(
                "light[{i}]: position, direction finite and intensity_cd = {} in 0..=1e28 allowed",
                crate::error::compact_number(&l.intensity_cd.to_string())
            ),
        )?;
        check(
            l.colour
                .iter()
                .all(|x| x.is_finite() && (0.0..=1e3).contains(x)),
            format!("light[{i}].colour: allowed values in 0..=1000"),
        )?;
        check(
            (0.1..=90.0).contains(&l.cone_deg),
            format!("light[{i}].cone_deg = {}: allowed 0.1..=90", l.cone_deg),
        )?;
    }
    check(
        file.sky.radiance_cd_m2.is_finite()
            && (0.0..=crate::camera::scene::types::MAX_RADIANCE_CD_M2)
                .contains(&file.sky.radiance_cd_m2),
        format!(
            "sky.radiance_cd_m2 = {}: allowed 0..=1e20",
            crate::error::compact_number(&file.sky.radiance_cd_m2.to_string())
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

/// The camera's basis and intrinsics within their allowed values.
fn validate_camera(c: &CameraConfig, path: &Path) -> Result<(), Error> {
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
    Ok(())
}

/// Whether all three coordinates are finite.
fn finite3(v: &[f32; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}
