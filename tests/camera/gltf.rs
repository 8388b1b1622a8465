//! Real scene files made for these tests (tests/data/scenes, written by its make.py; the glTF files pass
//! the Khronos glTF-Validator with no issue): a Latin-1 OBJ/MTL with a texture, a glTF box with a
//! hierarchy, texture, emissive strength, spot light and camera, and the same cube as a .glb; then
//! malformed glTF refused with one line.

use super::*;
use eyeglare::util::colour::srgb_decode;

fn data(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/scenes")
        .join(name)
}

fn load(name: &str) -> Scene {
    Scene::load(data(name).to_str().unwrap()).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The texture's four quadrant colours (sRGB codes) as linear RGB: top left, top right, bottom left,
/// bottom right.
fn quadrants() -> [Vec3; 4] {
    [[200, 40, 40], [40, 200, 40], [40, 40, 200], [128, 128, 128]]
        .map(|c: [u8; 3]| Vec3::from(c.map(|x| srgb_decode(f32::from(x) / 255.0))))
}

fn assert_close(got: [f32; 3], want: Vec3, what: &str) {
    let got = Vec3::from(got);
    assert!(
        ((got - want).abs() / want.max(Vec3::splat(1e-3))).max_element() < 1e-4,
        "{what}: {got} against {want}"
    );
}

#[test]
fn a_latin1_obj_with_a_texture_renders_its_texels_in_place() {
    let scene = load("latin1/scene.toml");
    assert_eq!(scene.materials.len(), 2, "Terraindæk and the default grey");
    assert_eq!(scene.textures.len(), 2, "map_Kd and map_Ke");
    assert_eq!(scene.uvs.iter().flatten().count(), 2);
    let (image, _) = render(scene);
    // Each quadrant's inner pixel: the texel × (Kd 1 × sky 100 cd/m² + Ke 2 cd/m²); the image's top left
    // is the texture's top left (OBJ's v runs up).
    let q = quadrants();
    for (k, (x, y)) in [(8, 8), (23, 8), (8, 23), (23, 23)].into_iter().enumerate() {
        assert_close(
            image.rgb[y * 32 + x],
            q[k] * 102.0,
            &format!("quadrant {k}"),
        );
    }
}

#[test]
fn the_gltf_box_loads_its_hierarchy_materials_light_and_camera() {
    let scene = load("gltf_box/scene.toml");
    // The cube (12 triangles) and the floor strip (2); the line primitive is ignored.
    assert_eq!(scene.triangles.len(), 14);
    // The cube is rotated 45° about y under a parent moved to z = −3.
    let (lo, hi) = scene.triangles[..12].iter().flat_map(|t| t.v).fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), v| (lo.min(v), hi.max(v)),
    );
    let r = std::f32::consts::FRAC_1_SQRT_2;
    assert!(
        (lo - Vec3::new(-r, -0.5, -3.0 - r)).abs().max_element() < 1e-5,
        "{lo}"
    );
    assert!(
        (hi - Vec3::new(r, 0.5, -3.0 + r)).abs().max_element() < 1e-5,
        "{hi}"
    );
    let cube = scene.materials[scene.triangles[0].material as usize];
    assert_eq!(
        cube.ke,
        Vec3::new(40.0, 20.0, 10.0),
        "emissiveFactor × strength 40"
    );
    assert_eq!(cube.kd, Vec3::ONE);
    assert!(cube.kd_map.is_some() && cube.ke_map.is_none());
    let floor = scene.materials[scene.triangles[12].material as usize];
    assert_eq!(floor.kd, Vec3::splat(0.5));
    assert_eq!(scene.normals.iter().flatten().count(), 12);
    // The spot: at its node (0, 3, −3), rotated −90° about x so that its −z points down.
    let light = &scene.lights[0];
    assert_eq!(light.kind, LightKind::Spot);
    assert_eq!(light.intensity_cd, 1500.0);
    assert!((Vec3::from(light.position) - Vec3::new(0.0, 3.0, -3.0)).length() < 1e-6);
    assert!((Vec3::from(light.direction) - Vec3::NEG_Y).length() < 1e-6);
    assert!((light.cone_deg - 0.6f32.to_degrees()).abs() < 1e-4);
    // The camera, taken from the file (from_gltf = true): at (0, 0.5, 2) looking down −z.
    let c = &scene.camera;
    assert_eq!(c.eye, [0.0, 0.5, 2.0]);
    assert!((Vec3::from(c.look_at) - Vec3::new(0.0, 0.5, 1.0)).length() < 1e-6);
    assert!((c.vfov_deg - 0.8f32.to_degrees()).abs() < 1e-4);
    assert_eq!((c.width, c.height), (480, 320), "the scene file's size");
    // It renders: the lit box shows in the middle of the frame, brighter than the sky.
    let (image, _) = render(scene);
    let centre = image.rgb[160 * 480 + 240];
    assert!(
        centre[0] > 40.0,
        "the emissive box at the centre: {centre:?}"
    );
}

#[test]
fn the_glb_cube_shows_its_embedded_texture_and_emission() {
    let scene = load("gltf_box/glb.toml");
    assert_eq!(scene.triangles.len(), 12);
    let (image, _) = render(scene);
    // The +z face fills the view; each quadrant shows its texel × sky 100 cd/m² + (40, 20, 10) cd/m².
    let q = quadrants();
    let emission = Vec3::new(40.0, 20.0, 10.0);
    for (k, (x, y)) in [(8, 8), (23, 8), (8, 23), (23, 23)].into_iter().enumerate() {
        assert_close(
            image.rgb[y * 32 + x],
            q[k] * 100.0 + emission,
            &format!("quadrant {k}"),
        );
    }
}

/// The error loading `box.gltf` with `change` applied to its JSON (and `bin` as its buffer file).
fn gltf_error(
    tag: &str,
    change: impl Fn(&mut serde_json::Value),
    bin: Option<Vec<u8>>,
) -> Result<Scene, String> {
    let dir = std::env::temp_dir().join(format!("eyeglare-gltf-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(data("gltf_box/box.gltf")).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&text).unwrap();
    change(&mut json);
    std::fs::write(dir.join("box.gltf"), json.to_string()).unwrap();
    let bin = bin.unwrap_or_else(|| std::fs::read(data("gltf_box/box.bin")).unwrap());
    std::fs::write(dir.join("box.bin"), bin).unwrap();
    std::fs::copy(data("gltf_box/checker.png"), dir.join("checker.png")).unwrap();
    std::fs::write(dir.join("scene.toml"), "[[mesh]]\npath = \"box.gltf\"\n").unwrap();
    let result = Scene::load(dir.join("scene.toml").to_str().unwrap()).map_err(|e| e.to_string());
    let _ = std::fs::remove_dir_all(&dir);
    result
}

#[test]
fn malformed_gltf_is_refused_with_one_line() {
    let mut bin = std::fs::read(data("gltf_box/box.bin")).unwrap();
    // The first vertex's x becomes +∞.
    bin[..4].copy_from_slice(&f32::INFINITY.to_le_bytes());
    type Change = Box<dyn Fn(&mut serde_json::Value)>;
    let cases: Vec<(&str, Change, Option<Vec<u8>>, &str)> = vec![
        (
            "index",
            Box::new(|j| j["accessors"][0]["count"] = 20.into()),
            None,
            "index 20 out of range: allowed 0..=19",
        ),
        (
            "bin",
            Box::new(|j| j["buffers"][0]["uri"] = "gone.bin".into()),
            None,
            "gone.bin",
        ),
        (
            "short",
            Box::new(|j| j["buffers"][0]["byteLength"] = 99999.into()),
            None,
            "byteLength is 99999",
        ),
        (
            "type",
            Box::new(|j| j["accessors"][0]["type"] = "VEC2".into()),
            None,
            "POSITION",
        ),
        (
            "view",
            Box::new(|j| j["bufferViews"][0]["byteLength"] = 8000.into()),
            None,
            "bufferView 0",
        ),
        (
            "accessor",
            Box::new(|j| j["meshes"][0]["primitives"][0]["indices"] = 77.into()),
            None,
            "not valid glTF 2.0",
        ),
        ("infinite", Box::new(|_| {}), Some(bin), "not finite"),
        (
            "draco",
            Box::new(|j| {
                j["extensionsRequired"] = serde_json::json!(["KHR_draco_mesh_compression"])
            }),
            None,
            "KHR_draco_mesh_compression",
        ),
        (
            "json",
            Box::new(|j| {
                *j = serde_json::json!({"asset": {"version": "2.0"}, "nodes": [{"mesh": 3}]})
            }),
            None,
            "not valid glTF 2.0",
        ),
    ];
    for (tag, change, bin, fragment) in cases {
        let e = gltf_error(tag, change, bin)
            .err()
            .unwrap_or_else(|| panic!("{tag}: must be refused"));
        assert!(e.contains("box.gltf") && e.contains(fragment), "{tag}: {e}");
        assert_eq!(e.lines().count(), 1, "{tag}: {e}");
    }
    // A cycle in the node tree is skipped where it closes, not followed for ever.
    let cyclic = gltf_error(
        "cycle",
        |j| j["nodes"][1]["children"] = serde_json::json!([0]),
        None,
    );
    assert_eq!(cyclic.expect("a cycle loads").triangles.len(), 14);
}
