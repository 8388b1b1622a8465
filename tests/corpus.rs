//! Malformed input files through the command line: images for `apply` and `--aperture`, spectrum CSVs.
//! Each exits with code 2, prints one line naming the file and what is wrong, and creates no output.

use std::path::{Path, PathBuf};
use std::process::Command;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("eyeglare-corpus-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn check(args: &[&str], out: &Path, fragments: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_eyeglare"))
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: one line, got {err}"
    );
    for f in fragments {
        assert!(err.contains(f), "{args:?}: {f:?} not in {err}");
    }
    assert!(!out.exists(), "{args:?}: output created");
}

/// CRC-32 (IEEE) of PNG chunk type + data.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// A valid 8 × 8 grey PNG whose IHDR is rewritten to `width` × `height` and `depth` bits (with a valid
/// CRC, so only the values are wrong).
fn png_with_header(width: u32, height: u32, depth: u8) -> Vec<u8> {
    let mut png = Vec::new();
    image::GrayImage::new(8, 8)
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    // Signature (8), length (4), "IHDR" (4), width, height, depth, ...; CRC after the 13 data bytes.
    png[16..20].copy_from_slice(&width.to_be_bytes());
    png[20..24].copy_from_slice(&height.to_be_bytes());
    png[24] = depth;
    let crc = crc32(&png[12..29]);
    png[29..33].copy_from_slice(&crc.to_be_bytes());
    png
}

/// A valid EXR whose data and display windows are rewritten to span `x_max` × `y_max` (inclusive
/// maxima; a maximum below the minimum is a zero-size image).
fn exr_with_window(x_max: i32, y_max: i32) -> Vec<u8> {
    let mut exr = valid_exr();
    for name in [&b"dataWindow\0box2i\0"[..], &b"displayWindow\0box2i\0"[..]] {
        let at = exr
            .windows(name.len())
            .position(|w| w == name)
            .expect("window attribute")
            + name.len()
            + 4;
        exr[at + 8..at + 12].copy_from_slice(&x_max.to_le_bytes());
        exr[at + 12..at + 16].copy_from_slice(&y_max.to_le_bytes());
    }
    exr
}

/// An 8 × 4 RGB EXR of 0.5 with `value` at pixel (x, y) in channel `channel` (0 R, 1 G, 2 B), written by
/// the exr crate itself (eyeglare's writer refuses non-finite samples).
fn exr_with_sample(x: usize, y: usize, channel: usize, value: f32) -> Vec<u8> {
    use exr::prelude::*;
    let plane = |c: usize| {
        let mut p = vec![0.5f32; 32];
        if c == channel {
            p[y * 8 + x] = value;
        }
        FlatSamples::F32(p)
    };
    let layer = Layer::new(
        (8, 4),
        LayerAttributes::named("rgb"),
        Encoding::UNCOMPRESSED,
        AnyChannels::sort(smallvec::smallvec![
            AnyChannel::new("R", plane(0)),
            AnyChannel::new("G", plane(1)),
            AnyChannel::new("B", plane(2)),
        ]),
    );
    exr_of(layer)
}

/// A layer written by the exr crate itself (eyeglare's writer refuses what some cases need).
fn exr_of(
    layer: exr::prelude::Layer<exr::prelude::AnyChannels<exr::prelude::FlatSamples>>,
) -> Vec<u8> {
    use exr::prelude::*;
    let mut bytes = std::io::Cursor::new(Vec::new());
    Image::from_layer(layer)
        .write()
        .to_buffered(&mut bytes)
        .unwrap();
    bytes.into_inner()
}

#[test]
fn non_finite_inputs_are_refused_and_negative_ones_clamped() {
    let dir = temp("negative");
    let apply = |input: &Path, out: &Path, extra: &[&str]| {
        let mut args = vec![
            "apply",
            input.to_str().unwrap(),
            "--vfov-deg",
            "10",
            "--frames",
            "1",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        args.iter().map(|s| s.to_string()).collect::<Vec<String>>()
    };
    for (name, value, fragments) in [
        (
            "nan.exr",
            f32::NAN,
            vec!["nan.exr", "pixel (3, 2) channel G is NaN", "finite"],
        ),
        (
            "inf.exr",
            f32::INFINITY,
            vec!["inf.exr", "pixel (3, 2) channel G is inf"],
        ),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, exr_with_sample(3, 2, 1, value)).unwrap();
        let out = dir.join(format!("out-{name}"));
        let args = apply(&path, &out, &[]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        check(&args, &out, &fragments);
    }
    let path = dir.join("negative.exr");
    std::fs::write(&path, exr_with_sample(5, 1, 2, -0.032)).unwrap();
    // Strict: refused, naming the count and the first sample.
    let out = dir.join("out-refused");
    let args = apply(&path, &out, &["--negative", "refuse"]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    check(
        &args,
        &out,
        &[
            "negative.exr",
            "1 negative samples",
            "pixel (5, 1) channel B",
            "--negative clamp",
        ],
    );
    // Default: clamped to 0 with one warning line, and the run succeeds.
    let out = dir.join("out-clamped");
    let o = Command::new(env!("CARGO_BIN_EXE_eyeglare"))
        .args(apply(&path, &out, &["--quiet"]))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("warning")
            && err.contains("1 negative samples")
            && err.contains("clamped to 0"),
        "{err}"
    );
    assert!(out.join("frame_0000.exr").is_file());
    let _ = std::fs::remove_dir_all(dir);
}

fn valid_exr() -> Vec<u8> {
    let mut img = eyeglare::util::image::HdrImage::new(16, 16);
    img.rgb[40] = [1.0, 2.0, 3.0];
    eyeglare::io::exr::hdr_exr_bytes(&img, 0, 0.0, None, Path::new("x.exr")).unwrap()
}

#[test]
fn malformed_images_are_refused() {
    let dir = temp("images");
    let exr = valid_exr();
    let mut png = Vec::new();
    image::RgbImage::new(8, 8)
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    // A grey-only EXR (no R, G, B), for apply.
    let y_only = {
        use exr::prelude::*;
        let layer = Layer::new(
            (8, 8),
            LayerAttributes::named("y"),
            Encoding::UNCOMPRESSED,
            AnyChannels::sort(smallvec::smallvec![AnyChannel::new(
                "Y",
                FlatSamples::F32(vec![0.5; 64])
            )]),
        );
        exr_of(layer)
    };
    let cases: Vec<(&str, Vec<u8>, Vec<&str>)> = vec![
        (
            "truncated.exr",
            exr[..exr.len() / 2].to_vec(),
            vec!["truncated.exr", "EXR"],
        ),
        (
            "header_only.exr",
            exr[..40].to_vec(),
            vec!["header_only.exr", "EXR"],
        ),
        (
            "garbage.exr",
            b"\x76\x2f\x31\x01garbage garbage".to_vec(),
            vec!["garbage.exr", "EXR"],
        ),
        ("empty.exr", Vec::new(), vec!["empty.exr"]),
        (
            "huge.exr",
            exr_with_window(99_999, 99_999),
            vec!["huge.exr", "size 100000x100000", "allowed sides 1..=16384"],
        ),
        (
            "zero_size.exr",
            exr_with_window(-1, 15),
            vec!["zero_size.exr", "EXR"],
        ),
        (
            "huge.png",
            png_with_header(1 << 20, 8, 8),
            vec!["huge.png", "size 1048576x8", "allowed sides 1..=16384"],
        ),
        (
            "zero_size.png",
            png_with_header(0, 8, 8),
            vec!["zero_size.png", "not a readable image"],
        ),
        ("y_only.exr", y_only, vec!["y_only.exr", "RGB EXR"]),
        (
            "truncated.png",
            png[..png.len() / 2].to_vec(),
            vec!["truncated.png", "not a readable image"],
        ),
        (
            "garbage.png",
            b"\x89PNG\r\n\x1a\nnot really".to_vec(),
            vec!["garbage.png", "not a readable image"],
        ),
        (
            "garbage.jpg",
            b"\xff\xd8\xff\xe0 broken jpeg".to_vec(),
            vec!["garbage.jpg", "not a readable image"],
        ),
        (
            "text.hdr",
            b"#?RADIANCE\nFORMAT=nonsense\n\n-Y 2 +X 2\n".to_vec(),
            vec!["text.hdr"],
        ),
    ];
    for (name, bytes, fragments) in cases {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        let out = dir.join(format!("out-{name}"));
        let args = [
            "apply",
            path.to_str().unwrap(),
            "--vfov-deg",
            "10",
            "--frames",
            "2",
            "--out",
            out.to_str().unwrap(),
        ];
        check(&args, &out, &fragments);
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn malformed_aperture_images_and_spectra_are_refused() {
    let dir = temp("aperture");
    let wide = dir.join("wide.png");
    image::GrayImage::new(32, 16).save(&wide).unwrap();
    let nan = dir.join("nan.exr");
    {
        // Written with the exr crate directly: eyeglare's own writers refuse non-finite samples.
        use exr::prelude::*;
        let mut values = vec![0.5f32; 64];
        values[3] = f32::NAN;
        let layer = Layer::new(
            (8, 8),
            LayerAttributes::named("y"),
            Encoding::UNCOMPRESSED,
            AnyChannels::sort(smallvec::smallvec![AnyChannel::new(
                "Y",
                FlatSamples::F32(values)
            )]),
        );
        Image::from_layer(layer).write().to_file(&nan).unwrap();
    }
    let broken = dir.join("broken.png");
    std::fs::write(&broken, b"\x89PNG\r\n\x1a\n").unwrap();
    let missing = dir.join("missing.png");
    let depth = dir.join("depth5.png");
    std::fs::write(&depth, png_with_header(8, 8, 5)).unwrap();
    let huge = dir.join("huge.exr");
    std::fs::write(&huge, exr_with_window(20_000, 20_000)).unwrap();
    let huge_png = dir.join("huge.png");
    std::fs::write(&huge_png, png_with_header(40_000, 40_000, 8)).unwrap();
    // Found by the aperture fuzz target: 862 bytes of JPEG declaring 8968 × 11784 pixels took 2.2 s and
    // 730 MB to decode before being refused as not square; now refused from its header.
    let bomb = dir.join("bomb.jpg");
    let fuzzed = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fuzz/regressions/aperture/slow-unit-03c2e751290623515b93f5d22ae39930b1088eee"
    ))
    .unwrap();
    std::fs::write(&bomb, &fuzzed[1..]).unwrap();
    let text = dir.join("text.png");
    std::fs::write(&text, b"this is not an image at all\n").unwrap();
    for (image, fragments) in [
        (&depth, vec!["depth5.png", "not a readable image"]),
        (&bomb, vec!["bomb.jpg", "size 8968x11784", "square"]),
        (&huge, vec!["huge.exr", "size 20001x20001", "1..=16384"]),
        (&huge_png, vec!["huge.png", "size 40000x40000", "1..=16384"]),
        (&text, vec!["text.png", "not a readable image"]),
        (&wide, vec!["wide.png", "32x16", "square"]),
        (&nan, vec!["nan.exr", "NaN"]),
        (&broken, vec!["broken.png", "not a readable image"]),
        (&missing, vec!["missing.png", "cannot read"]),
    ] {
        let out = dir.join("out");
        let args = [
            "psf",
            "--frames",
            "1",
            "--grid",
            "64",
            "--aperture",
            image.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        check(&args, &out, &fragments);
    }
    // Spectrum CSVs.
    for (name, text, fragments) in [
        (
            "one_row.csv",
            "wavelength_nm,value\n500,1\n",
            vec!["one_row.csv", "at least two rows"],
        ),
        (
            "text.csv",
            "wavelength_nm,value\n500,1\nabc,2\n",
            vec!["text.csv:3", "wavelength_nm = \"abc\""],
        ),
        (
            "negative.csv",
            "wavelength_nm,value\n500,1\n510,-2\n",
            vec!["negative.csv:3", "value = \"-2\"", ">= 0"],
        ),
        (
            "order.csv",
            "wavelength_nm,value\n500,1\n490,2\n",
            vec!["order.csv:3", "increasing"],
        ),
        (
            "columns.csv",
            "wavelength_nm,value\n500,1,7\n510,2\n",
            vec!["columns.csv:2", "2 comma-separated"],
        ),
        (
            "nan.csv",
            "wavelength_nm,value\n500,nan\n510,2\n",
            vec!["nan.csv:2", "finite"],
        ),
    ] {
        let csv = dir.join(name);
        std::fs::write(&csv, text).unwrap();
        let config = dir.join(format!("{name}.toml"));
        std::fs::write(
            &config,
            format!(
                "[optics]\nspectrum = \"csv\"\nspectrum_file = \"{}\"\n",
                csv.display()
            ),
        )
        .unwrap();
        let out = dir.join("out");
        let args = [
            "psf",
            "--frames",
            "1",
            "--grid",
            "64",
            "--config",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        check(&args, &out, &fragments);
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn runs_that_cannot_fit_or_write_are_refused() {
    let dir = temp("limits");
    // 4096² exact mode with 400 wavelengths needs ~100 GiB: refused before allocating, with the estimate.
    let config = dir.join("huge.toml");
    std::fs::write(
        &config,
        "[aperture]\ngrid = 4096\n[optics]\nchromatic = \"exact\"\nwavelengths = 400\n",
    )
    .unwrap();
    let out = dir.join("out");
    let args = [
        "psf",
        "--frames",
        "1",
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    check(&args, &out, &["needs about", "GiB", "available"]);
    // An output path that is a file.
    let file = dir.join("a_file");
    std::fs::write(&file, "x").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_eyeglare"))
        .args([
            "psf",
            "--frames",
            "1",
            "--grid",
            "64",
            "--out",
            file.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("a_file") && err.contains("not a folder"),
        "{err}"
    );
    assert_eq!(std::fs::read(&file).unwrap(), b"x");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_files_format_comes_from_its_bytes_not_its_name() {
    let dir = temp("format");
    let mut png = Vec::new();
    image::RgbImage::from_pixel(16, 16, image::Rgb([90, 90, 90]))
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    for (name, bytes) in [("exr_named.png", valid_exr()), ("png_named.exr", png)] {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        let out = dir.join(format!("out-{name}"));
        let o = Command::new(env!("CARGO_BIN_EXE_eyeglare"))
            .args([
                "apply",
                path.to_str().unwrap(),
                "--vfov-deg",
                "10",
                "--frames",
                "1",
                "--quiet",
            ])
            .args(["--out", out.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(out.join("frame_0000.exr").is_file(), "{name}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// An 8 × 8 EXR of one layer per (part name, channels, value): several parts when given several.
fn exr_parts(parts: &[(&str, &[&str], f32)], size: (usize, usize)) -> Vec<u8> {
    use exr::prelude::*;
    let layers: Vec<Layer<AnyChannels<FlatSamples>>> = parts
        .iter()
        .map(|(name, channels, value)| {
            let list = channels
                .iter()
                .map(|c| AnyChannel::new(*c, FlatSamples::F32(vec![*value; size.0 * size.1])))
                .collect();
            Layer::new(
                size,
                LayerAttributes::named(*name),
                Encoding::UNCOMPRESSED,
                AnyChannels::sort(list),
            )
        })
        .collect();
    let mut bytes = std::io::Cursor::new(Vec::new());
    Image::from_layers(
        ImageAttributes::new(IntegerBounds::from_dimensions(size)),
        layers,
    )
    .write()
    .to_buffered(&mut bytes)
    .unwrap();
    bytes.into_inner()
}

#[test]
fn exr_parts_layers_and_every_folder_frame_are_checked_before_any_output() {
    let dir = temp("parts");
    let rgb: &[&str] = &["R", "G", "B"];
    let multi = dir.join("multi.exr");
    std::fs::write(
        &multi,
        exr_parts(&[("beauty", rgb, 2.0), ("glow", rgb, 6.0)], (8, 8)),
    )
    .unwrap();
    let layered = dir.join("layered.exr");
    let channels: &[&str] = &[
        "diffuse.R",
        "diffuse.G",
        "diffuse.B",
        "spec.R",
        "spec.G",
        "spec.B",
        "Z",
    ];
    std::fs::write(&layered, exr_parts(&[("rgb", channels, 3.0)], (8, 8))).unwrap();
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    let apply = |input: &Path, extra: &[&str]| -> Vec<String> {
        let mut a: Vec<String> = [
            "apply",
            input.to_str().unwrap(),
            "--vfov-deg",
            "10",
            "--frames",
            "1",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        a.extend(extra.iter().map(|s| s.to_string()));
        a.extend(["--quiet", "--out", o].iter().map(|s| s.to_string()));
        a
    };
    let run = |args: Vec<String>, fragments: &[&str]| {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        check(&args, &out, fragments);
    };
    run(
        apply(&multi, &[]),
        &["multi.exr", "multi-part", "beauty, glow", "--part"],
    );
    run(
        apply(&multi, &["--part", "nope"]),
        &["--part nope", "beauty, glow"],
    );
    run(
        apply(&layered, &[]),
        &["layered.exr", "--layer", "diffuse, spec"],
    );
    run(
        apply(&layered, &["--layer", "nope"]),
        &["--layer nope", "diffuse, spec"],
    );
    // The chosen part and layer are what is read.
    for (input, extra, value) in [
        (&multi, ["--part", "glow"], 6.0f32),
        (&layered, ["--layer", "spec"], 3.0),
    ] {
        let args = apply(input, &extra);
        let status = Command::new(env!("CARGO_BIN_EXE_eyeglare"))
            .args(&args)
            .status()
            .unwrap();
        assert!(status.success(), "{args:?}");
        let frame = exr::prelude::read_first_rgba_layer_from_file(
            out.join("frame_0000.exr"),
            |_, _| 0.0f64,
            |sum: &mut f64, _, (r, _, _, _): (f32, f32, f32, f32)| *sum += f64::from(r),
        )
        .unwrap();
        let mean = frame.layer_data.channel_data.pixels / 64.0;
        // Glare at the retinal brightness moves little light: the mean stays near the input's.
        assert!(
            (mean / f64::from(value) - 1.0).abs() < 0.2,
            "{args:?}: mean {mean}"
        );
        std::fs::remove_dir_all(&out).unwrap();
    }
    // A folder is read whole before the first output: a frame of another size, or one whose radiance
    // would overflow the frame's sums, is refused with nothing written.
    for (bad, fragments) in [
        (
            exr_parts(&[("rgb", rgb, 1.0)], (9, 8)),
            &["frame_2.exr", "size 9x8", "8x8"][..],
        ),
        (
            exr_parts(&[("rgb", rgb, 3e38)], (8, 8)),
            &["frame_2.exr", "is 3e38", "1e20"][..],
        ),
    ] {
        let folder = dir.join("frames");
        let _ = std::fs::remove_dir_all(&folder);
        std::fs::create_dir_all(&folder).unwrap();
        for k in 0..4 {
            let bytes = if k == 2 {
                bad.clone()
            } else {
                exr_parts(&[("rgb", rgb, 1.0)], (8, 8))
            };
            std::fs::write(folder.join(format!("frame_{k}.exr")), bytes).unwrap();
        }
        let mut args = apply(&folder, &[]);
        args.retain(|a| a != "--frames" && a != "1");
        run(args, fragments);
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn scene_values_that_would_overflow_a_frame_are_refused_before_any_output() {
    let dir = temp("scene-range");
    std::fs::write(
        dir.join("quad.obj"),
        "mtllib quad.mtl\nv 0 0 -5\nv 1 0 -5\nv 1 1 -5\nusemtl hot\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("quad.mtl"),
        "newmtl hot\nKd 0.5 0.5 0.5\nKe 1e38 1e38 1e38\n",
    )
    .unwrap();
    // A glTF that requires Draco, and one whose emission is out of range (exit 2 through `render`).
    std::fs::write(
        dir.join("draco.gltf"),
        r#"{"asset": {"version": "2.0"}, "extensionsRequired": ["KHR_draco_mesh_compression"]}"#,
    )
    .unwrap();
    let hot = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/scenes/gltf_box/box.gltf"),
    )
    .unwrap()
    .replace("\"emissiveStrength\": 40.0", "\"emissiveStrength\": 1e30");
    std::fs::write(dir.join("hot.gltf"), hot).unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/scenes/gltf_box/box.bin"),
        dir.join("box.bin"),
    )
    .unwrap();
    let camera = "[camera]\neye = [0, 0, 0]\nlook_at = [0, 0, -1]\nwidth = 32\nheight = 16\n";
    let mesh = "[[mesh]]\npath = \"quad.obj\"\n";
    let light = |i: &str| {
        format!("[[light]]\nkind = \"point\"\nposition = [0, 1, 0]\nintensity_cd = {i}\n")
    };
    for (name, text, fragments) in [
        (
            "ke.toml",
            format!("{camera}{mesh}"),
            &["quad.obj", "\"hot\"", "1e38", "1e20"][..],
        ),
        (
            "light.toml",
            format!("{camera}{}", light("1e30")),
            &["intensity_cd = 1e30", "1e28"][..],
        ),
        (
            "sky.toml",
            format!("{camera}[sky]\nradiance_cd_m2 = 1e25\n"),
            &["sky.radiance_cd_m2 = 1e25", "1e20"][..],
        ),
        (
            "draco.toml",
            format!("{camera}[[mesh]]\npath = \"draco.gltf\"\n"),
            &["draco.gltf", "KHR_draco_mesh_compression"][..],
        ),
        (
            "hot.toml",
            format!("{camera}[[mesh]]\npath = \"hot.gltf\"\n"),
            &["hot.gltf", "material 0", "1e20"][..],
        ),
    ] {
        let scene = dir.join(name);
        std::fs::write(&scene, text).unwrap();
        let out = dir.join(format!("out-{name}"));
        check(
            &[
                "render",
                "--scene",
                scene.to_str().unwrap(),
                "--frames",
                "1",
                "--out",
                out.to_str().unwrap(),
            ],
            &out,
            fragments,
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}
