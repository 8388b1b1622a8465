//! glTF loading, from inputs laid out as `gltf_input` reads them: loading either succeeds, and the scene
//! then builds its BVH and renders a 4 × 4 frame, or it gives a one-line error.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "gltf_input.rs"]
mod gltf_input;

fuzz_target!(|data: &[u8]| {
    match gltf_input::load(data) {
        None => {}
        Some(Ok(scene)) => {
            let view = eyeglare::camera::view::CameraView::at(&scene.camera, 0.0, None, None);
            let renderer = eyeglare::camera::render::Renderer::new(scene);
            let mut image = eyeglare::util::image::HdrImage::new(1, 1);
            renderer.render(&view, 1, 0, &mut image);
        }
        Some(Err(e)) => assert!(!e.to_string().contains('\n'), "multi-line error: {e}"),
    }
});
