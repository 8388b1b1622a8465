//! Inputs the fuzz targets (tests/fuzz) found crashing, replayed through the same checks: each must now
//! load or fail with a one-line error, without panicking.

use std::io::Cursor;
use std::path::{Path, PathBuf};

fn inputs(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz/regressions")
        .join(target);
    let mut v: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .flatten()
        .map(|e| (e.path(), std::fs::read(e.path()).unwrap()))
        .collect();
    v.sort();
    assert!(!v.is_empty(), "no inputs in {}", dir.display());
    v
}

fn one_line<T>(result: Result<T, eyeglare::Error>, input: &Path) {
    if let Err(e) = result {
        let text = e.to_string();
        assert!(
            !text.contains('\n'),
            "{}: multi-line error {text:?}",
            input.display()
        );
    }
}

#[test]
fn scene_crashes_are_errors() {
    for (input, data) in inputs("scene") {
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
        let result = eyeglare::camera::scene::Scene::load_from(Path::new("scene.toml"), &read);
        assert!(
            result.is_err(),
            "{}: the malformed MTL must be refused",
            input.display()
        );
        one_line(result, &input);
    }
}

#[test]
fn image_crashes_are_errors() {
    for (input, data) in inputs("input_image") {
        let (first, file) = data.split_first().unwrap();
        let result = eyeglare::io::read::input_frame_from_source(
            &mut Cursor::new(file),
            first & 1 == 1,
            1000.0,
            Path::new("fuzz.img"),
        );
        one_line(result, &input);
    }
    for (input, data) in inputs("aperture") {
        let (first, file) = data.split_first().unwrap();
        let result = eyeglare::io::read::aperture_from_source(
            &mut Cursor::new(file),
            first & 1 == 1,
            64,
            Path::new("fuzz.png"),
        );
        one_line(result, &input);
    }
}

#[path = "fuzz/fuzz_targets/gltf_input.rs"]
mod gltf_input;

#[test]
fn gltf_crashes_are_errors() {
    for (input, data) in inputs("gltf") {
        let result = gltf_input::load(&data).expect("a crash input is not empty");
        assert!(
            result.is_err(),
            "{}: the malformed glTF must be refused",
            input.display()
        );
        one_line(result, &input);
    }
}
