//! OBJ meshes and their MTL materials (through tobj), checked line by line first so that errors name the
//! line, and read as the established loaders (assimp, Blender) read imperfect files, each leniency with a
//! warning that names the file and line:
//! - bytes that are not UTF-8 are read as Latin-1 (ISO 8859-1, what such files are written in), so
//!   names like "Terraindæk" survive;
//! - a number with trailing characters is read up to them, as assimp's `fast_atoreal_move` does
//!   ("3.1+e2" is 3.1);
//! - an MTL colour of one number is grey, `Kd r` = `Kd r r r`, as the MTL format allows;
//! - a missing MTL file, or a `usemtl` name it lacks, gives those faces a default grey (albedo 0.5);
//! - a missing or unreadable texture is left out, with a warning.
//!
//! Textures: `map_Kd` multiplies `Kd` (the MTL definition; `Kd` 1 where the material gives none) and
//! `map_Ke` multiplies `Ke` (1 cd/m² where it gives none, times the mesh's `emission_scale`), through the
//! OBJ's `vt` coordinates (flipped to image coordinates, v down). Their options `-o` and `-s` (offset and
//! scale of the coordinates) and `-clamp on` are honoured; the others are skipped. Paths are relative to
//! the MTL file, with `\` read as `/`. Vertex normals (`vn`) give smooth shading; smoothing groups
//! (`s`) without normals stay flat.

use std::path::{Path, PathBuf};

use glam::{Mat3, Vec2, Vec3};

use crate::camera::geometry::Triangle;
use crate::camera::scene::lenient::{lenient_numbers, text_of};
use crate::camera::scene::mtl_maps::MaterialMaps;
use crate::camera::scene::texture::Texture;
use crate::camera::scene::types::{Corners, FileReader, Material, MeshEntry, Scene};
use crate::error::Error;

/// A scene error naming the file and, when known (`line` > 0), the line.
pub(super) fn bad(file: &Path, line: usize, message: String) -> Error {
    let message = crate::error::one_line(&message);
    if line > 0 {
        Error::Usage(format!("{}:{line}: {message}", file.display()))
    } else {
        Error::Usage(format!("{}: {message}", file.display()))
    }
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

/// Checks an MTL's colour lines (Ka, Kd, Ks, Ke: three numbers, after [`lenient_numbers`]) before tobj
/// parses it, naming the line.
fn prevalidate_mtl(path: &Path, text: &str) -> Result<(), Error> {
    for (i, line) in text.lines().enumerate() {
        let mut parts = line.split_whitespace();
        if let Some(key @ ("Ka" | "Kd" | "Ks" | "Ke")) = parts.next() {
            let values: Vec<&str> = parts.take(3).collect();
            let numbers = values.iter().all(|v| v.parse::<f32>().is_ok());
            if values.len() < 3 || !numbers {
                return Err(bad(
                    path,
                    i + 1,
                    format!("{key} {}: allowed one number or three", values.join(" ")),
                ));
            }
        }
    }
    Ok(())
}

/// Loads one mesh entry's OBJ (and its MTL) into the scene, transformed and with its materials appended.
pub(super) fn load_obj(
    scene: &mut Scene,
    path: &Path,
    entry: &MeshEntry,
    read: &FileReader,
) -> Result<(), Error> {
    let mut warnings = Vec::new();
    let (models, materials, mtls) = parse_obj(path, read, &mut warnings)?;
    let base = scene.materials.len() as u32;
    let count = materials.len();
    let maps = MaterialMaps::read(&mtls, read, &mut warnings);
    let fallback = append_materials(scene, &materials, &maps, entry, path)?;
    for w in &warnings {
        eprintln!("eyeglare: warning: {w}");
    }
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
        let material = mesh
            .material_id
            .filter(|&id| id < count)
            .map_or(fallback, |id| base + id as u32);
        let vertex = |k: u32| {
            let k = k as usize * 3;
            transform(Vec3::new(
                mesh.positions[k],
                mesh.positions[k + 1],
                mesh.positions[k + 2],
            ))
        };
        // Vertex normals (vn), rotated with the mesh (its scale is uniform); a corner without a finite,
        // non-zero one makes the triangle flat.
        let normal = |k: u32| {
            let k = k as usize * 3;
            let n = mesh.normals.get(k..k + 3)?;
            let n = (rotation * Vec3::new(n[0], n[1], n[2])).normalize_or_zero();
            (n != Vec3::ZERO && n.is_finite()).then_some(n)
        };
        // Texture coordinates (vt), flipped to image coordinates (v down); a corner without finite ones
        // leaves the triangle untextured.
        let coordinate = |k: u32| {
            let k = k as usize * 2;
            let t = mesh.texcoords.get(k..k + 2)?;
            let t = Vec2::new(t[0], 1.0 - t[1]);
            t.is_finite().then_some(t)
        };
        let smooth = !mesh.normal_indices.is_empty();
        let textured = !mesh.texcoord_indices.is_empty();
        for (f, face) in mesh.indices.chunks_exact(3).enumerate() {
            let normals = smooth
                .then(|| mesh.normal_indices.get(3 * f..3 * f + 3))
                .flatten()
                .and_then(|c| Some([normal(c[0])?, normal(c[1])?, normal(c[2])?]));
            let uvs = textured
                .then(|| mesh.texcoord_indices.get(3 * f..3 * f + 3))
                .flatten()
                .and_then(|c| Some([coordinate(c[0])?, coordinate(c[1])?, coordinate(c[2])?]));
            let v = [vertex(face[0]), vertex(face[1]), vertex(face[2])];
            if !v.iter().all(|p| p.is_finite()) {
                return Err(bad(
                    path,
                    0,
                    format!(
                        "face {}: a vertex is not finite after scale {} and translate: allowed sizes \
                         that stay finite",
                        f + 1,
                        entry.scale
                    ),
                ));
            }
            scene.push_triangle(Triangle { v, material }, Corners { normals, uvs });
        }
    }
    Ok(())
}

/// An OBJ's models, its materials and the MTL files they came from (path and text).
type ParsedObj = (
    Vec<tobj::Model>,
    Vec<tobj::Material>,
    Vec<(PathBuf, String)>,
);

/// Reads and parses an OBJ and its MTL through tobj, checking both line by line first; leniencies go
/// to `warnings`.
fn parse_obj(
    path: &Path,
    read: &FileReader,
    warnings: &mut Vec<String>,
) -> Result<ParsedObj, Error> {
    let bytes = read(path).map_err(|e| Error::Read {
        path: path.to_path_buf(),
        source: e,
    })?;
    let text = text_of(path, bytes, warnings);
    let text = lenient_numbers(path, &text, &["v", "vt", "vn"], false, warnings);
    let mtllib = prevalidate_obj(path, &text)?;
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ..Default::default()
    };
    let dir = path.parent().unwrap_or(Path::new(""));
    // An MTL error found before tobj parses it (tobj 4.0.5 panics on a colour with under 3 numbers).
    let mtl_error = std::cell::RefCell::new(None);
    let mtl_warnings = std::cell::RefCell::new(Vec::new());
    let mtl_texts = std::cell::RefCell::new(Vec::new());
    let loaded = tobj::load_obj_buf(&mut text.as_bytes(), &options, |mtl| {
        let mtl_path = dir.join(mtl);
        let bytes = read(&mtl_path).map_err(|_| tobj::LoadError::OpenFileFailed)?;
        let mut w = mtl_warnings.borrow_mut();
        let mtl_text = text_of(&mtl_path, bytes, &mut w);
        let mtl_text = lenient_numbers(
            &mtl_path,
            &mtl_text,
            &["Ka", "Kd", "Ks", "Ke", "Tf"],
            true,
            &mut w,
        );
        if let Err(e) = prevalidate_mtl(&mtl_path, &mtl_text) {
            *mtl_error.borrow_mut() = Some(e);
            return Err(tobj::LoadError::MaterialParseError);
        }
        let loaded = tobj::load_mtl_buf(&mut mtl_text.as_bytes());
        mtl_texts.borrow_mut().push((mtl_path, mtl_text));
        loaded
    });
    warnings.extend(mtl_warnings.into_inner());
    if let Some(e) = mtl_error.into_inner() {
        return Err(e);
    }
    let (models, materials) = loaded.map_err(|e| bad(path, 0, format!("cannot load OBJ: {e}")))?;
    let materials = match (materials, &mtllib) {
        (Ok(m), _) => m,
        (Err(e), Some((line, name))) => {
            // As assimp and Blender: the faces get the default grey.
            let mtl: PathBuf = dir.join(name);
            warnings.push(format!(
                "{}:{line}: mtllib {}: cannot load ({e}); its faces get a default grey",
                path.display(),
                mtl.display()
            ));
            Vec::new()
        }
        (Err(_), None) => Vec::new(),
    };
    // A usemtl name the MTL lacks: a default grey, with the line.
    for (i, line) in text.lines().enumerate() {
        let mut parts = line.split_whitespace();
        if parts.next() == Some("usemtl")
            && let Some(name) = parts.next()
            && !materials.is_empty()
            && !materials.iter().any(|m| m.name == name)
        {
            warnings.push(format!(
                "{}:{}: usemtl {name}: no such material; its faces get a default grey",
                path.display(),
                i + 1
            ));
        }
    }
    Ok((models, materials, mtl_texts.into_inner()))
}

/// Appends an MTL's materials (Kd albedo clamped to 0..=1, Ke emission × the mesh's scale) and one default
/// grey for faces without a material, which comes last; returns the grey's index.
fn append_materials(
    scene: &mut Scene,
    materials: &[tobj::Material],
    maps: &MaterialMaps,
    entry: &MeshEntry,
    path: &Path,
) -> Result<u32, Error> {
    for m in materials {
        let (kd_map, ke_map) = maps.of(&m.name);
        let mut add = |t: Option<&Texture>| {
            t.map(|t| {
                scene.textures.push(t.clone());
                scene.textures.len() as u32 - 1
            })
        };
        let (kd_map, ke_map) = (add(kd_map), add(ke_map));
        // A texture multiplies its colour, which is 1 where the material gives none.
        let untextured = |map: Option<u32>, none: f32| if map.is_some() { 1.0 } else { none };
        let kd = m
            .diffuse
            .map_or(Vec3::splat(untextured(kd_map, 0.5)), Vec3::from);
        let ke = m
            .emissive
            .map_or(Vec3::splat(untextured(ke_map, 0.0)), Vec3::from);
        let emitted = ke * entry.emission_scale;
        if !(ke.is_finite()
            && ke.min_element() >= 0.0
            && kd.is_finite()
            && emitted.max_element() <= crate::camera::scene::types::MAX_RADIANCE_CD_M2)
        {
            return Err(bad(
                path,
                0,
                format!(
                    "material {:?}: Ke {} × emission_scale {}: Kd and Ke allowed finite values >= 0, Ke × \
                     emission_scale up to 1e20 cd/m²",
                    m.name,
                    crate::error::compact_number(&ke.max_element().to_string()),
                    crate::error::compact_number(&entry.emission_scale.to_string())
                ),
            ));
        }
        scene.materials.push(Material {
            kd: kd.clamp(Vec3::ZERO, Vec3::ONE),
            ke: ke * entry.emission_scale,
            kd_map,
            ke_map,
        });
    }
    // A default grey for faces without a material.
    let fallback = scene.materials.len() as u32;
    scene.materials.push(Material {
        kd: Vec3::splat(0.5),
        ..Material::default()
    });
    Ok(fallback)
}
