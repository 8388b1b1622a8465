//! Scene files: binary and malformed files refused naming file and line, an OBJ with its MTL.

use super::*;

fn scene_error(files: &[(&str, &str)], scene: &str) -> String {
    let dir = std::env::temp_dir().join(format!(
        "eyeglare-scene-{}-{}",
        std::process::id(),
        files.len() + scene.len()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    std::fs::write(dir.join("scene.toml"), scene).unwrap();
    let err = Scene::load(dir.join("scene.toml").to_str().unwrap())
        .expect_err("the scene must be refused")
        .to_string();
    let _ = std::fs::remove_dir_all(&dir);
    err
}

#[test]
fn binary_scene_and_obj_files_are_refused() {
    use std::path::Path;
    let serve = |scene: &'static [u8], obj: &'static [u8]| {
        move |p: &Path| -> std::io::Result<Vec<u8>> {
            Ok(if p.extension().is_some_and(|e| e == "obj") {
                obj
            } else {
                scene
            }
            .to_vec())
        }
    };
    let mesh = b"[[mesh]]\npath = \"m.obj\"\n";
    for (scene, obj, fragment) in [
        (
            &b"\xff\xfe\x00binary"[..],
            &b""[..],
            "scene.toml: not a text scene file",
        ),
        (
            // Not UTF-8: read as Latin-1 (with a warning), then refused for what it lacks.
            &mesh[..],
            &b"v 0 0 0\n\xc3\x28\xa0\xa1"[..],
            "m.obj: no faces",
        ),
    ] {
        let err = Scene::load_from(Path::new("scene.toml"), &serve(scene, obj))
            .expect_err("refused")
            .to_string();
        assert!(err.contains(fragment), "{fragment:?} not in {err}");
        assert_eq!(err.lines().count(), 1);
    }
}

/// A refused scene: the files beside it (name, text), the scene file, and what its error must name.
type RefusedCase<'a> = (&'a [(&'a str, &'a str)], &'a str, &'a [&'a str]);

#[test]
fn bad_scene_files_are_refused_naming_file_and_line() {
    let mesh = "[[mesh]]\npath = \"m.obj\"\n";
    let cases: &[RefusedCase] = &[
        (
            &[],
            "[[mesh]]\npath = \"missing.obj\"\n",
            &["missing.obj", "cannot read"],
        ),
        (
            &[("m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n")],
            mesh,
            &["m.obj:4:", "face index \"7\"", "1..=3"],
        ),
        (
            &[("m.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n")],
            mesh,
            &["m.obj:2:", "\"nan\"", "finite"],
        ),
        (
            &[("m.obj", "v 0 0 0\nv 1 0\n")],
            mesh,
            &["m.obj:2:", "2 coordinates"],
        ),
        (
            &[("m.obj", "\u{0}\u{1}\u{ff}garbage")],
            mesh,
            &["m.obj", "no faces"],
        ),
        (
            &[("m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2")],
            mesh,
            &["m.obj:4:", "face with 2 corners"],
        ),
        (
            &[
                (
                    "m.obj",
                    "mtllib m.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
                ),
                ("m.mtl", "newmtl a\nKe 1 -5 1\n"),
            ],
            mesh,
            &["m.obj", "material \"a\"", "Ke allowed finite values >= 0"],
        ),
        (&[], "[camera]\nvfov_deg = ", &["scene.toml:2:"]),
        (
            // Found by the scene fuzz target: tobj panicked on a colour with two numbers.
            &[
                (
                    "m.obj",
                    "mtllib m.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
                ),
                ("m.mtl", "newmtl a\nKd 0.8 080\n"),
            ],
            mesh,
            &["m.mtl:2:", "Kd 0.8 080", "one number or three"],
        ),
        (
            &[],
            "[camera]\nvfov_deg = 400.0\n",
            &["scene.toml", "camera.vfov_deg = 400", "1..=170"],
        ),
        (
            &[],
            "[camera]\nfocus = 3\n",
            &["scene.toml:2:", "unknown field `focus`"],
        ),
        (
            &[],
            "[[light]]\nkind = \"laser\"\nposition = [0, 0, 0]\nintensity_cd = 1\n",
            &["scene.toml:2:", "unknown variant `laser`"],
        ),
        (
            &[],
            "[[light]]\nkind = \"point\"\nposition = [0, 0, 0]\nintensity_cd = -5\n",
            &["light[0]", "-5"],
        ),
        (
            &[],
            "[camera]\neye = [0, 0, 0]\nlook_at = [0, 0, 0]\n",
            &["camera.look_at equals camera.eye"],
        ),
    ];
    for (files, scene, fragments) in cases {
        let err = scene_error(files, scene);
        for f in *fragments {
            assert!(err.contains(f), "{f:?} not in {err:?}");
        }
        assert_eq!(err.lines().count(), 1, "{err}");
    }
}

#[test]
fn an_obj_scene_with_mtl_loads_and_renders_its_emission() {
    let dir = std::env::temp_dir().join(format!("eyeglare-obj-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("quad.mtl"), "newmtl glow\nKd 0 0 0\nKe 10 20 30\n").unwrap();
    std::fs::write(
        dir.join("quad.obj"),
        "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nusemtl glow\nf 1 2 3 4\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("scene.toml"),
        "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nwidth = 32\nheight = 32\n[[mesh]]\npath = \"quad.obj\"\nemission_scale = 2.0\n[sky]\nradiance_cd_m2 = 0.0\n",
    )
    .unwrap();
    let scene = Scene::load(dir.join("scene.toml").to_str().unwrap()).unwrap();
    assert_eq!(scene.triangles.len(), 2);
    let (image, _) = render(scene);
    assert_eq!(
        image.rgb[16 * 32 + 16],
        [20.0, 40.0, 60.0],
        "Ke × emission_scale at the centre"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn imperfect_obj_and_mtl_files_load_as_assimp_loads_them() {
    // Latin-1 names, one-number colours, "3.1+e2", a usemtl the MTL lacks; then a missing MTL file.
    let dir = std::env::temp_dir().join(format!("eyeglare-lenient-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut obj =
        b"mtllib m.mtl\nusemtl Terraind\xe6k\nv 0 0 -5\nv 3.1+e2 0 -5\nv 0 1 -5\nf 1 2 3\n"
            .to_vec();
    obj.extend_from_slice(b"usemtl nowhere\nf 1 3 2\n");
    std::fs::write(dir.join("m.obj"), &obj).unwrap();
    std::fs::write(
        dir.join("m.mtl"),
        b"newmtl Terraind\xe6k\nKd 0.25\nKs 0\nKe 2\n",
    )
    .unwrap();
    let scene_text = "[camera]\nwidth = 16\nheight = 16\n[[mesh]]\npath = \"m.obj\"\n";
    std::fs::write(dir.join("scene.toml"), scene_text).unwrap();
    let scene = Scene::load(dir.join("scene.toml").to_str().unwrap()).unwrap();
    assert_eq!(scene.triangles.len(), 2);
    assert_eq!(
        scene.triangles[0].v[1].x, 3.1,
        "3.1+e2 is read as assimp reads it"
    );
    let m = &scene.materials[scene.triangles[0].material as usize];
    assert_eq!(
        (m.kd, m.ke),
        (Vec3::splat(0.25), Vec3::splat(2.0)),
        "one-number colours are grey"
    );
    let grey = &scene.materials[scene.triangles[1].material as usize];
    assert_eq!(
        (grey.kd, grey.ke),
        (Vec3::splat(0.5), Vec3::ZERO),
        "an unknown usemtl is grey"
    );
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_eyeglare"))
        .args([
            "render",
            "--scene",
            dir.join("scene.toml").to_str().unwrap(),
            "--frames",
            "1",
            "--no-glare",
        ])
        .args(["--quiet", "--out", dir.join("out").to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    for fragment in [
        "m.obj:2: not UTF-8; read as Latin-1",
        "m.obj:4: number \"3.1+e2\" read as 3.1",
        "m.mtl:1: not UTF-8",
        "m.obj:7: usemtl nowhere: no such material",
    ] {
        assert!(err.contains(fragment), "{fragment:?} not in {err}");
    }
    // A missing MTL file: a warning with the mtllib line, and the faces grey.
    std::fs::remove_file(dir.join("m.mtl")).unwrap();
    let scene = Scene::load(dir.join("scene.toml").to_str().unwrap()).unwrap();
    assert!(
        scene
            .triangles
            .iter()
            .all(|t| scene.materials[t.material as usize].kd == Vec3::splat(0.5))
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn vertex_normals_shade_smoothly() {
    // A quad at z = −2 tilted 30° about x, lit by a point light at the eye. Flat, its centre's cosine is
    // cos 30°; with vertex normals all facing the eye (as a curved surface's would there), it is 1: the
    // centre pixel is brighter by 1/cos 30° = 1.1547.
    let dir = std::env::temp_dir().join(format!("eyeglare-normals-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (c, s) = (30f32.to_radians().cos(), 30f32.to_radians().sin());
    let corner = |x: f32, y: f32| format!("v {x} {} {}\n", y * c, -2.0 + y * s);
    let vertices: String = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .iter()
        .map(|&(x, y)| corner(x, y))
        .collect();
    let flat = format!("mtllib m.mtl\nusemtl grey\n{vertices}f 1 2 3 4\n");
    let smooth = format!("mtllib m.mtl\nusemtl grey\n{vertices}vn 0 0 1\nf 1//1 2//1 3//1 4//1\n");
    std::fs::write(dir.join("m.mtl"), "newmtl grey\nKd 0.5 0.5 0.5\n").unwrap();
    let mut centre = Vec::new();
    for (name, obj) in [("flat.obj", flat), ("smooth.obj", smooth)] {
        std::fs::write(dir.join(name), obj).unwrap();
        let toml = format!(
            "[camera]\neye = [0, 0, 0]\nlook_at = [0, 0, -1]\nwidth = 9\nheight = 9\nvfov_deg = 10\n\
             [[mesh]]\npath = \"{name}\"\n[[light]]\nkind = \"point\"\nposition = [0, 0, 0.01]\nintensity_cd = 100\n"
        );
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, toml).unwrap();
        let scene = Scene::load(path.to_str().unwrap()).unwrap();
        let expected = if name == "flat.obj" { 0 } else { 2 };
        assert_eq!(scene.normals.iter().flatten().count(), expected);
        let (image, _) = render(scene);
        centre.push(image.rgb[4 * 9 + 4][1]);
    }
    let ratio = centre[1] / centre[0];
    assert!(
        (ratio / (1.0 / c) - 1.0).abs() < 0.01,
        "smooth / flat = {ratio}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
