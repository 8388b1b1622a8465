//! Scene loading: the input is a scene TOML, an OBJ and an MTL separated by NUL bytes, served from memory
//! as `scene.toml`, any `*.obj` and any `*.mtl`. Loading either succeeds or gives a one-line error.
#![no_main]
use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut parts = data.splitn(3, |b| *b == 0);
    let scene = parts.next().unwrap_or_default().to_vec();
    let obj = parts.next().unwrap_or_default().to_vec();
    let mtl = parts.next().unwrap_or_default().to_vec();
    let read = move |p: &Path| -> std::io::Result<Vec<u8>> {
        match p.extension().and_then(|e| e.to_str()) {
            Some("toml") => Ok(scene.clone()),
            Some("obj") => Ok(obj.clone()),
            Some("mtl") => Ok(mtl.clone()),
            _ => Err(std::io::ErrorKind::NotFound.into()),
        }
    };
    match eyeglare::camera::scene::Scene::load_from(Path::new("scene.toml"), &read) {
        Ok(scene) => {
            // A loaded scene builds its BVH without panicking.
            let _ = eyeglare::camera::bvh::Bvh::build(scene.triangles);
        }
        Err(e) => assert!(!e.to_string().contains('\n'), "multi-line error: {e}"),
    }
});
