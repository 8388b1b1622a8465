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

fn valid_exr() -> Vec<u8> {
    let mut img = eyeglare::render::HdrImage::new(16, 16);
    img.rgb[40] = [1.0, 2.0, 3.0];
    eyeglare::image_io::hdr_exr_bytes(&img, 0, 0.0, Path::new("x.exr")).unwrap()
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
        let mut bytes = std::io::Cursor::new(Vec::new());
        Image::from_layer(layer)
            .write()
            .to_buffered(&mut bytes)
            .unwrap();
        bytes.into_inner()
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
    for (image, fragments) in [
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
