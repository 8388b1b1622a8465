//! glTF loading: the input's first byte chooses the layout. Even: the rest is the mesh file (`m.glb` when
//! it starts with the GLB magic, else `m.gltf`), and no other file exists. Odd: the rest splits at its
//! first NUL into the mesh file and the bytes every other path serves (buffers, images). A fixed scene
//! file names the mesh and asks for its camera. Loading either succeeds, and the scene then builds its
//! BVH and renders a 4 × 4 frame, or it gives a one-line error.
#![no_main]
use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&layout, rest)) = data.split_first() else {
        return;
    };
    let (mesh, other) = if layout & 1 == 1 {
        let mut parts = rest.splitn(2, |b| *b == 0);
        (parts.next().unwrap_or_default(), parts.next())
    } else {
        (rest, None)
    };
    let name = if mesh.starts_with(b"glTF") { "m.glb" } else { "m.gltf" };
    let scene = format!(
        "[camera]\nfrom_gltf = {}\nwidth = 4\nheight = 4\n[[mesh]]\npath = \"{name}\"\n",
        layout & 2 == 2
    );
    let (mesh, other) = (mesh.to_vec(), other.map(<[u8]>::to_vec));
    let read = move |p: &Path| -> std::io::Result<Vec<u8>> {
        match p.to_str() {
            Some("scene.toml") => Ok(scene.clone().into_bytes()),
            Some(n) if n == name => Ok(mesh.clone()),
            _ => other.clone().ok_or_else(|| std::io::ErrorKind::NotFound.into()),
        }
    };
    match eyeglare::camera::scene::Scene::load_from(Path::new("scene.toml"), &read) {
        Ok(scene) => {
            let view = eyeglare::camera::view::CameraView::at(&scene.camera, 0.0, None, None);
            let renderer = eyeglare::camera::render::Renderer::new(scene);
            let mut image = eyeglare::util::image::HdrImage::new(1, 1);
            renderer.render(&view, 1, 0, &mut image);
        }
        Err(e) => assert!(!e.to_string().contains('\n'), "multi-line error: {e}"),
    }
});
