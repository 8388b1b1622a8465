//! The gltf fuzz target's input layout, shared with `tests/fuzz_regressions.rs`, which replays its crash
//! inputs: the first byte chooses the layout. Even: the rest is the mesh file (`m.glb` when it starts
//! with the GLB magic, else `m.gltf`), and no other file exists. Odd: the rest splits at its first NUL
//! into the mesh file and the bytes every other path serves (buffers, images). Bit 2 makes the fixed
//! scene file ask for the file's camera.

use std::path::Path;

/// Loads the scene an input describes (None for an empty input).
pub fn load(data: &[u8]) -> Option<Result<eyeglare::camera::scene::Scene, eyeglare::Error>> {
    let (&layout, rest) = data.split_first()?;
    let (mesh, other) = if layout & 1 == 1 {
        let mut parts = rest.splitn(2, |b| *b == 0);
        (parts.next().unwrap_or_default(), parts.next())
    } else {
        (rest, None)
    };
    let name = if mesh.starts_with(b"glTF") {
        "m.glb"
    } else {
        "m.gltf"
    };
    let scene = format!(
        "[camera]\nfrom_gltf = {}\nwidth = 4\nheight = 4\n[[mesh]]\npath = \"{name}\"\n",
        layout & 2 == 2
    );
    let (mesh, other) = (mesh.to_vec(), other.map(<[u8]>::to_vec));
    let read = move |p: &Path| -> std::io::Result<Vec<u8>> {
        match p.to_str() {
            Some("scene.toml") => Ok(scene.clone().into_bytes()),
            Some(n) if n == name => Ok(mesh.clone()),
            _ => other
                .clone()
                .ok_or_else(|| std::io::ErrorKind::NotFound.into()),
        }
    };
    Some(eyeglare::camera::scene::Scene::load_from(
        Path::new("scene.toml"),
        &read,
    ))
}
