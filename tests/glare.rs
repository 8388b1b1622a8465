//! Glare composition against oracles (direct convolution), energy, edges, margins, angular size; and the
//! sequence machinery: resume after a real kill, shards, apply on every input kind.

use std::path::{Path, PathBuf};
use std::process::Command;

use bevy_ecs::prelude::*;
use eyeglare::config::GlareConfig;
use eyeglare::glare::composite::{Composite, SourceFrame};
use eyeglare::glare::convolve::{
    Convolver, FftConvolver, TiledConvolver, convolve_direct, kernel_radius, resample_psf,
};
use eyeglare::psf::Psf;
use eyeglare::systems::convolve_glare;
use eyeglare::util::image::HdrImage;

fn lcg(s: &mut u64) -> f32 {
    *s = s
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*s >> 40) as f32) / (1u64 << 24) as f32
}

#[test]
fn fft_convolution_equals_direct_convolution() {
    for (w, h, k) in [
        (17usize, 11usize, 5usize),
        (40, 23, 9),
        (64, 64, 15),
        (9, 30, 7),
        (300, 170, 31),
    ] {
        let mut s = (w * h * k) as u64;
        let planes: Vec<Vec<f32>> = (0..3)
            .map(|_| (0..w * h).map(|_| lcg(&mut s) * 10.0).collect())
            .collect();
        let kernels: Vec<Vec<f32>> = (0..3)
            .map(|_| (0..k * k).map(|_| lcg(&mut s)).collect())
            .collect();
        // The whole-plane convolver, tiles of several sides (a tile just wider than the kernel, one
        // larger than the image), and whichever the cost model picks.
        let convolvers: Vec<(String, Convolver)> = vec![
            (
                "whole".into(),
                Convolver::Whole(FftConvolver::new(w, h, k, 3)),
            ),
            (
                format!("tiles {}", k + 1),
                Convolver::Tiled(TiledConvolver::new(w, h, k, k + 1, 3)),
            ),
            (
                format!("tiles {}", 2 * k + 2),
                Convolver::Tiled(TiledConvolver::new(w, h, k, 2 * k + 2, 3)),
            ),
            (
                "tiles 96".into(),
                Convolver::Tiled(TiledConvolver::new(w, h, k, 96, 3)),
            ),
            ("picked".into(), Convolver::new(w, h, k)),
        ];
        for (name, mut conv) in convolvers {
            let mut out = vec![vec![0f32; w * h]; 3];
            let [o0, o1, o2] = &mut out[..] else {
                unreachable!()
            };
            conv.convolve(
                [&planes[0], &planes[1], &planes[2]],
                [&kernels[0], &kernels[1], &kernels[2]],
                k,
                [o0, o1, o2],
            );
            for c in 0..3 {
                let slow = convolve_direct(&planes[c], w, h, &kernels[c], k);
                let peak = slow.iter().cloned().fold(0.0, f64::max);
                let err = out[c]
                    .iter()
                    .zip(&slow)
                    .map(|(a, b)| (f64::from(*a) - b).abs())
                    .fold(0.0, f64::max);
                assert!(
                    err / peak < 1e-5,
                    "{name}: {w}x{h}, k {k}, channel {c}: max error {:.2e} of peak",
                    err / peak
                );
            }
        }
    }
}

/// A world with a synthetic PSF and a source frame, ready for the composite system.
fn composite_world(
    w: usize,
    h: usize,
    psf_plane: &[f32],
    n: usize,
    margin: bool,
    glare: &GlareConfig,
) -> World {
    let mut world = World::new();
    let psf_dpp = 0.01;
    let vfov = 2.0 * (0.02f64.to_radians() * h as f64 / 2.0).atan().to_degrees(); // 0.02°/px at the centre
    let mut psf = Psf::new(n, 10.0, 575.0);
    psf.degrees_per_pixel = psf_dpp;
    psf.rgb = [psf_plane.to_vec(), psf_plane.to_vec(), psf_plane.to_vec()];
    psf.transmitted_mm2 = 1.0;
    let composite = Composite::new(w, h, vfov, n, psf_dpp, glare, margin);
    let m = composite.margin;
    world.insert_resource(psf);
    world.insert_resource(SourceFrame {
        image: HdrImage::new(w + 2 * m, h + 2 * m),
        margin: m,
    });
    world.insert_resource(composite);
    world
}

fn gaussian_psf(n: usize, sigma: f64) -> Vec<f32> {
    let c = (n / 2) as f64;
    let mut p: Vec<f32> = (0..n * n)
        .map(|i| {
            let (y, x) = ((i / n) as f64 - c, (i % n) as f64 - c);
            (-(x * x + y * y) / (2.0 * sigma * sigma)).exp() as f32
        })
        .collect();
    let s: f32 = p.iter().sum();
    p.iter_mut().for_each(|v| *v /= s);
    p
}

fn run_composite(world: &mut World) {
    let mut schedule = Schedule::default();
    schedule.add_systems(convolve_glare);
    schedule.run(world);
}

#[test]
fn a_single_bright_pixel_becomes_the_resampled_psf() {
    let n = 64;
    let psf = gaussian_psf(n, 4.0);
    let glare = GlareConfig::default();
    let mut world = composite_world(80, 60, &psf, n, false, &glare);
    let (x0, y0) = (30usize, 25usize);
    world.resource_mut::<SourceFrame>().image.rgb[y0 * 80 + x0] = [1000.0, 500.0, 250.0];
    run_composite(&mut world);
    let c = world.resource::<Composite>();
    let (q, r) = (c.q, c.r);
    assert!(
        (q - 0.5).abs() < 1e-6,
        "0.01°/px PSF on a 0.02°/px image: q = {q}"
    );
    let mut kernel = resample_psf(&psf, n, q, r);
    let sum: f32 = kernel.iter().sum();
    kernel.iter_mut().for_each(|v| *v /= sum);
    let k = 2 * r + 1;
    let mut max_err = 0f32;
    for y in 0..60 {
        for x in 0..80 {
            let (dx, dy) = (
                x as isize - x0 as isize + r as isize,
                y as isize - y0 as isize + r as isize,
            );
            let expected = if dx >= 0 && dy >= 0 && (dx as usize) < k && (dy as usize) < k {
                kernel[dy as usize * k + dx as usize]
            } else {
                0.0
            };
            for (ch, v) in [1000.0f32, 500.0, 250.0].iter().enumerate() {
                max_err = max_err.max((c.output.rgb[y * 80 + x][ch] - v * expected).abs());
            }
        }
    }
    assert!(
        max_err < 1e-3,
        "max deviation from the placed PSF: {max_err} (peak {})",
        1000.0 * kernel.iter().cloned().fold(0.0, f32::max)
    );
}

#[test]
fn energy_is_conserved_and_nothing_wraps() {
    let n = 64;
    let psf = gaussian_psf(n, 3.0);
    let mut world = composite_world(120, 90, &psf, n, false, &GlareConfig::default());
    {
        let mut src = world.resource_mut::<SourceFrame>();
        let mut s = 5u64;
        for y in 20..70 {
            for x in 20..100 {
                src.image.rgb[y * 120 + x] = [lcg(&mut s) * 1e4, lcg(&mut s) * 10.0, lcg(&mut s)];
            }
        }
        // A bright pixel at the left edge.
        src.image.rgb[45 * 120] = [1e6, 0.0, 0.0];
    }
    let before: Vec<f64> = (0..3)
        .map(|c| {
            world
                .resource::<SourceFrame>()
                .image
                .rgb
                .iter()
                .map(|p| f64::from(p[c]))
                .sum()
        })
        .collect();
    run_composite(&mut world);
    let out = &world.resource::<Composite>().output;
    let r = world.resource::<Composite>().r;
    // Inside: the interior block's light is conserved (the edge pixel loses what falls off the left edge).
    let after: Vec<f64> = (0..3)
        .map(|c| out.rgb.iter().map(|p| f64::from(p[c])).sum())
        .collect();
    for c in 1..3 {
        assert!(
            (after[c] / before[c] - 1.0).abs() < 1e-3,
            "channel {c}: {} → {}",
            before[c],
            after[c]
        );
    }
    // The left-edge pixel puts nothing at the right edge (linear, not circular, convolution): a wrap would
    // bring a good part of its 1e6 there; what is left is the f32 transforms' rounding noise, about 1e-9
    // of that pixel per output pixel (measured 0.011 summed over the column with paired tiles).
    let right_edge: f32 = (0..90).map(|y| out.rgb[y * 120 + 119][0]).sum();
    assert!(
        right_edge.abs() < 0.1,
        "light wrapped to the right edge: {right_edge}"
    );
    assert!(
        out.rgb[45 * 120 + 1][0] > 1.0,
        "the edge pixel spread to its right"
    );
    assert!(r > 2);
}

#[test]
fn a_light_just_outside_the_frame_brightens_its_edge() {
    let n = 64;
    let psf = gaussian_psf(n, 6.0);
    let mut world = composite_world(60, 40, &psf, n, true, &GlareConfig::default());
    let m = world.resource::<Composite>().margin;
    assert!(m > 2, "margin {m}");
    let fw = 60 + 2 * m;
    // A light one pixel outside the left edge, in the margin.
    world.resource_mut::<SourceFrame>().image.rgb[(20 + m) * fw + (m - 1)] = [1e5; 3];
    run_composite(&mut world);
    let out = &world.resource::<Composite>().output;
    assert!(
        out.rgb[20 * 60][1] > 100.0,
        "edge pixel {:?}",
        out.rgb[20 * 60]
    );
    assert!(out.rgb[20 * 60 + 59][1].abs() < 1e-3);
}

#[test]
fn the_resampled_psf_keeps_its_angular_size() {
    // A PSF at 0.01°/px on a 0.02°/px image halves in pixels: its RMS radius halves, its energy stays.
    let n = 128;
    let psf = gaussian_psf(n, 8.0);
    let rms = |p: &[f32], side: usize| {
        let c = (side / 2) as f64;
        let (mut w, mut m) = (0.0, 0.0);
        for (i, v) in p.iter().enumerate() {
            let (y, x) = ((i / side) as f64 - c, (i % side) as f64 - c);
            w += f64::from(*v);
            m += f64::from(*v) * (x * x + y * y);
        }
        ((m / w).sqrt(), w)
    };
    let r = kernel_radius(n, 0.5);
    let kernel = resample_psf(&psf, n, 0.5, r);
    let (rms_psf, e_psf) = rms(&psf, n);
    let (rms_kernel, e_kernel) = rms(&kernel, 2 * r + 1);
    assert!(
        (e_kernel / e_psf - 1.0).abs() < 1e-5,
        "energy {e_psf} → {e_kernel}"
    );
    // Box-filtering to the coarser grid adds (1² − 0.5²)/6 px² per axis pair: correct for it.
    let expected = (0.25 * rms_psf * rms_psf + 2.0 * (1.0 - 0.25) / 12.0).sqrt();
    assert!(
        (rms_kernel / expected - 1.0).abs() < 0.01,
        "rms {rms_kernel:.4} px, expected {expected:.4} (PSF {rms_psf:.4})"
    );
    assert!((rms_kernel / rms_psf - 0.5).abs() < 0.02);
}

// ---- sequences ----

fn eyeglare() -> Command {
    Command::new(env!("CARGO_BIN_EXE_eyeglare"))
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("eyeglare-glare-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A small scene (160 × 90, an emissive quad, a lamp) and a fast config (128² PSFs).
fn fixture(dir: &Path) -> (PathBuf, PathBuf) {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(
        dir.join("lamp.mtl"),
        "newmtl bulb\nKd 0 0 0\nKe 20000 18000 12000\nnewmtl wall\nKd 0.5 0.5 0.5\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("lamp.obj"),
        "mtllib lamp.mtl\nusemtl wall\nv -5 -1 -6\nv 5 -1 -6\nv 5 4 -6\nv -5 4 -6\nf 1 2 3 4\nusemtl bulb\nv -0.05 0.95 -5\nv 0.05 0.95 -5\nv 0.05 1.05 -5\nv -0.05 1.05 -5\nf 5 6 7 8\n",
    )
    .unwrap();
    let scene = dir.join("scene.toml");
    std::fs::write(
        &scene,
        "[camera]\neye = [0, 1, 0]\nlook_at = [0, 1, -5]\nwidth = 160\nheight = 90\nvfov_deg = 20\neye_mode = true\n\
         [[mesh]]\npath = \"lamp.obj\"\n[[light]]\nkind = \"point\"\nposition = [0, 2, -3]\nintensity_cd = 50\n",
    )
    .unwrap();
    let config = dir.join("fast.toml");
    std::fs::write(&config, "[aperture]\ngrid = 128\n[glare]\nscale = 4.0\n").unwrap();
    (scene, config)
}

fn render_args<'a>(
    scene: &'a Path,
    config: &'a Path,
    out: &'a Path,
    frames: &'a str,
) -> Vec<String> {
    [
        "render",
        "--scene",
        scene.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "--frames",
        frames,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

fn frame_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = Vec::new();
    for sub in [dir.to_path_buf(), dir.join("psf")] {
        let Ok(entries) = std::fs::read_dir(&sub) else {
            continue;
        };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if (name.starts_with("frame_") || name.starts_with("psf_")) && e.path().is_file() {
                files.push((name, std::fs::read(e.path()).unwrap()));
            }
        }
    }
    files.sort();
    files
}

#[test]
fn resume_after_kill_and_shards_are_byte_identical() {
    let base = temp("resume");
    let (scene, config) = fixture(&base);
    let frames = "60";
    // The uninterrupted reference.
    let reference = base.join("reference");
    let o = eyeglare()
        .args(render_args(&scene, &config, &reference, frames))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let expected = frame_files(&reference);
    assert_eq!(
        expected.len(),
        180,
        "60 frames: frame EXR + PNG and the PSF"
    );
    // Killed with SIGKILL at several moments, resumed each time.
    let killed = base.join("killed");
    let mut kills = 0;
    for (attempt, wait_ms) in [120u64, 500, 300].iter().enumerate() {
        let mut args = render_args(&scene, &config, &killed, frames);
        if attempt > 0 {
            args.push("--resume".into());
        }
        let mut child = eyeglare().args(&args).spawn().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(*wait_ms));
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap(); // SIGKILL on Unix
            kills += 1;
        }
        let _ = child.wait();
    }
    let mut args = render_args(&scene, &config, &killed, frames);
    args.push("--resume".into());
    let o = eyeglare().args(&args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        kills >= 1,
        "the runs finished before any kill; the test did not exercise a kill"
    );
    let got = frame_files(&killed);
    assert_eq!(got.len(), expected.len());
    for ((na, a), (nb, b)) in expected.iter().zip(&got) {
        assert_eq!(na, nb);
        assert!(a == b, "{na} differs after kill and resume");
    }
    // No temporary files remain.
    assert!(
        std::fs::read_dir(&killed)
            .unwrap()
            .flatten()
            .all(|e| !e.file_name().to_string_lossy().contains(".tmp-"))
    );
    // Shards 0..23 and 23..60 rendered separately equal the full run.
    for (name, range) in [("shard_a", "0..23"), ("shard_b", "23..60")] {
        let mut args = render_args(&scene, &config, &base.join(name), frames);
        args.extend(["--frame-range".into(), range.into()]);
        let o = eyeglare().args(&args).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let mut shards = frame_files(&base.join("shard_a"));
    shards.extend(frame_files(&base.join("shard_b")));
    shards.sort();
    assert_eq!(shards.len(), expected.len());
    for ((na, a), (nb, b)) in expected.iter().zip(&shards) {
        assert_eq!(na, nb);
        assert!(a == b, "{na} differs between the shard and the full run");
    }
    // A non-empty folder is refused without --force or --resume, and nothing is written.
    let before = frame_files(&reference);
    let o = eyeglare()
        .args(render_args(&scene, &config, &reference, frames))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not empty"));
    assert!(frame_files(&reference) == before);
    let _ = std::fs::remove_dir_all(base);
}

#[test]
fn apply_takes_exr_hdr_png_and_folders() {
    let base = temp("apply");
    std::fs::create_dir_all(base.join("seq")).unwrap();
    // An HDR frame with one bright light, written as EXR, Radiance HDR and an LDR PNG.
    let (w, h) = (64usize, 48usize);
    let mut img = HdrImage::new(w, h);
    for p in &mut img.rgb {
        *p = [0.5, 0.5, 0.5];
    }
    img.rgb[20 * w + 30] = [5e4, 4e4, 3e4];
    let exr = eyeglare::io::exr::hdr_exr_bytes(&img, 0, 0.0, Path::new("x.exr")).unwrap();
    std::fs::write(base.join("still.exr"), &exr).unwrap();
    for k in 0..3 {
        std::fs::write(base.join("seq").join(format!("f{k}.exr")), &exr).unwrap();
    }
    let hdr = image::Rgb32FImage::from_fn(w as u32, h as u32, |x, y| {
        image::Rgb(img.rgb[y as usize * w + x as usize])
    });
    image::DynamicImage::ImageRgb32F(hdr)
        .save(base.join("still.hdr"))
        .unwrap();
    let png = image::RgbImage::from_fn(w as u32, h as u32, |x, y| {
        image::Rgb(if (x, y) == (30, 20) {
            [255; 3]
        } else {
            [40; 3]
        })
    });
    png.save(base.join("still.png")).unwrap();
    let config = base.join("fast.toml");
    std::fs::write(&config, "[aperture]\ngrid = 128\n").unwrap();
    for (input, frames) in [
        ("still.exr", 3usize),
        ("still.hdr", 2),
        ("still.png", 2),
        ("seq", 3),
    ] {
        let out = base.join(format!("out-{input}"));
        let mut args = vec![
            "apply".to_string(),
            base.join(input).display().to_string(),
            "--vfov-deg".into(),
            "10".into(),
        ];
        args.extend([
            "--config".into(),
            config.display().to_string(),
            "--out".into(),
            out.display().to_string(),
            "--quiet".into(),
        ]);
        if input != "seq" {
            args.extend(["--frames".into(), frames.to_string()]);
        }
        let o = eyeglare().args(&args).output().unwrap();
        assert!(
            o.status.success(),
            "{input}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let files = frame_files(&out);
        assert_eq!(
            files
                .iter()
                .filter(|(n, _)| n.ends_with(".exr") && n.starts_with("frame_"))
                .count(),
            frames,
            "{input}"
        );
        // The bright pixel's light spread to its neighbours.
        let frame = eyeglare::io::read::load_input_frame(&out.join("frame_0000.exr"), 1.0).unwrap();
        assert!(
            frame.rgb[20 * w + 31][1] > frame.rgb[40 * w + 5][1],
            "{input}: no glare next to the light"
        );
    }
    // Refused: a non-empty folder, a missing vfov, a missing file.
    let out = base.join("out-still.exr");
    let o = eyeglare()
        .args([
            "apply",
            base.join("still.exr").to_str().unwrap(),
            "--vfov-deg",
            "10",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let o = eyeglare()
        .args([
            "apply",
            base.join("still.exr").to_str().unwrap(),
            "--out",
            base.join("x").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--vfov-deg"));
    let o = eyeglare()
        .args([
            "apply",
            "/nonexistent.exr",
            "--vfov-deg",
            "10",
            "--out",
            base.join("y").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(!base.join("x").exists() && !base.join("y").exists());
    let _ = std::fs::remove_dir_all(base);
}

#[test]
fn outputs_do_not_depend_on_the_thread_count() {
    let base = temp("threads");
    let (scene, config) = fixture(&base);
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let out = base.join(format!("t{threads}"));
        let o = eyeglare()
            .env("RAYON_NUM_THREADS", threads)
            .args(render_args(&scene, &config, &out, "6"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let mut files = frame_files(&out);
        files.push((
            "state.csv".into(),
            std::fs::read(out.join("state.csv")).unwrap(),
        ));
        outputs.push(files);
    }
    assert_eq!(outputs[0].len(), outputs[1].len());
    for ((na, a), (_, b)) in outputs[0].iter().zip(&outputs[1]) {
        assert!(a == b, "{na} differs between 1 and 2 threads");
    }
    let _ = std::fs::remove_dir_all(base);
}
