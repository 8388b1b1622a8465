//! Frame sequences: the loops behind `psf`, `render`, `apply` and `demo`, with resumable, shardable,
//! atomic output.
//!
//! Every file is written atomically. A run refuses a non-empty output folder unless `force` (overwrite)
//! or `resume` (keep frames whose files are all present, remove stale temporary files). Frames outside a
//! `--frame-range A..B` shard, and frames a resumed run keeps, run the dynamics only (`Simulation::skip`),
//! so the eye reaches each frame in exactly the state an uninterrupted run has there: shards and resumed
//! runs write byte-identical frames. `state.csv`, `state.png` and `run.json` describe the frames of this
//! run's range.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use crate::app::cli::run_json;
use crate::camera::render::{RenderTarget, Renderer};
use crate::camera::scene::Scene;
use crate::config::Config;
use crate::error::Error;
use crate::export::plot::state_plot_png;
use crate::export::state::StateLog;
use crate::eye::resources::FrameState;
use crate::glare::composite::{Composite, SourceFrame};
use crate::glare::tonemap::tone_map;
use crate::io::atomic::write_atomic;
use crate::io::image::{
    PsfHeader, hdr_exr_bytes, log_preview, png_grey16, png_rgb8, psf_exr_bytes,
};
use crate::psf::{Psf, insert_optics};
use crate::schedule::Simulation;
use crate::util::image::HdrImage;

/// How a sequence treats its output folder and which frames it writes.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Overwrite files in a non-empty output folder.
    pub force: bool,
    /// Keep frames whose outputs are complete; write the rest.
    pub resume: bool,
    /// Print nothing but errors (no progress bar).
    pub quiet: bool,
    /// Only frames A..B (half-open).
    pub range: Option<(u64, u64)>,
}

/// Prepares the output folder: created if missing; non-empty only with `force` or `resume`; stale
/// temporary files of killed runs are removed.
pub fn prepare_output(out: &Path, options: &RunOptions) -> Result<(), Error> {
    crate::io::atomic::prepare_output_dir(out, options.force || options.resume)?;
    if let Ok(entries) = std::fs::read_dir(out) {
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') && name.contains(".tmp-") {
                let _ = std::fs::remove_file(entry.path());
            }
        }
    }
    Ok(())
}

/// A progress bar with ETA on a terminal, hidden otherwise or when quiet.
fn progress(frames: u64, quiet: bool, what: &str) -> indicatif::ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(frames);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{msg} [{bar:40}] {pos}/{len} frames, {per_sec}, ETA {eta}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(what.to_string());
    bar
}

/// Runs frames 0..end of `sim`, writing frames in range whose files are not all present (when resuming),
/// and streams the states of the frames in range into `out/state.csv` (see [`StateLog`]).
#[allow(clippy::too_many_arguments)]
fn run_frames(
    sim: &mut Simulation,
    frames: u64,
    out: &Path,
    options: &RunOptions,
    what: &str,
    files: impl Fn(u64) -> Vec<PathBuf>,
    mut prepare: impl FnMut(&mut Simulation, u64) -> Result<(), Error>,
    mut write: impl FnMut(&mut Simulation, u64, &FrameState) -> Result<(), Error>,
) -> Result<StateLog, Error> {
    let (start, end) = options.range.unwrap_or((0, frames));
    let end = end.min(frames);
    let bar = progress(end.saturating_sub(start), options.quiet, what);
    let mut log = StateLog::create(&out.join("state.csv"), start, end)?;
    for frame in 0..end {
        let keep = frame < start || (options.resume && files(frame).iter().all(|f| f.is_file()));
        prepare(sim, frame)?;
        if keep {
            let state = sim.skip();
            if frame >= start {
                log.push(state)?;
            }
        } else {
            let state = sim.step().clone();
            write(sim, frame, &state)?;
            log.push(&state)?;
        }
        if frame >= start {
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    Ok(log)
}

/// Writes state.csv, state.png and run.json (with `extra` fields) and returns their paths.
fn write_run_files(
    out: &Path,
    command: &str,
    config: &Config,
    frames: u64,
    log: StateLog,
    extra: serde_json::Value,
) -> Result<(Vec<PathBuf>, u64), Error> {
    let csv_path = out.join("state.csv");
    let (envelope, rows) = log.finish()?;
    let png_path = out.join("state.png");
    if !envelope.is_empty() {
        write_atomic(&png_path, &state_plot_png(&envelope, &png_path)?)?;
    }
    let json_path = out.join("run.json");
    let mut record: serde_json::Value =
        serde_json::from_str(&run_json(command, config, frames)).expect("run.json is JSON");
    if let (Some(map), serde_json::Value::Object(extra)) = (record.as_object_mut(), extra) {
        map.extend(extra);
    }
    write_atomic(
        &json_path,
        (serde_json::to_string_pretty(&record).expect("JSON") + "\n").as_bytes(),
    )?;
    Ok((vec![csv_path, png_path, json_path], rows))
}

fn print_warnings(sim: &Simulation) {
    if let Some(w) = sim.world.get_resource::<crate::eye::resources::Warnings>() {
        for message in &w.messages {
            eprintln!("eyeglare: warning: {message}");
        }
    }
}

/// Options of a PSF time series.
#[derive(Clone, Copy, Debug, Default)]
pub struct PsfOptions {
    /// Only the mono PSF (EXR channel Y).
    pub mono: bool,
    /// Also write aperture PNGs.
    pub save_aperture: bool,
}

fn psf_header(psf: &Psf, state: &FrameState, frame: u64, seed: u64) -> PsfHeader {
    PsfHeader {
        degrees_per_pixel: psf.degrees_per_pixel,
        wavelength_nm: psf.reference_nm,
        frame,
        time_s: state.time_s,
        pupil_diameter_mm: state.pupil_mm,
        seed,
    }
}

/// `eyeglare psf`: psf_NNNN.exr and .png (+ aperture_NNNN.png), state.csv, state.png, run.json.
pub fn psf_series(
    config: &Config,
    frames: u64,
    out: &Path,
    psf_options: PsfOptions,
    options: &RunOptions,
) -> Result<(), Error> {
    crate::export::memory::check_fits(
        crate::export::memory::estimate_bytes(config, None, 0),
        "psf",
    )?;
    let mut sim = Simulation::new(config);
    insert_optics(&mut sim.world, config, psf_options.mono)?;
    prepare_output(out, options)?;
    let files = |f: u64| {
        let mut v = vec![
            out.join(format!("psf_{f:04}.exr")),
            out.join(format!("psf_{f:04}.png")),
        ];
        if psf_options.save_aperture {
            v.push(out.join(format!("aperture_{f:04}.png")));
        }
        v
    };
    let log = run_frames(
        &mut sim,
        frames,
        out,
        options,
        "psf",
        files,
        |_, _| Ok(()),
        |sim, frame, state| {
            let psf = sim.world.resource::<Psf>();
            let n = psf.n;
            let header = psf_header(psf, state, frame, config.run.seed);
            let [exr_path, png_path] = [
                out.join(format!("psf_{frame:04}.exr")),
                out.join(format!("psf_{frame:04}.png")),
            ];
            let (exr, preview) = if psf_options.mono {
                let m = psf.mono.as_slice();
                (
                    psf_exr_bytes(n, &[("Y", m)], &header, &exr_path)?,
                    log_preview(n, [m, m, m], 6.0),
                )
            } else {
                let [r, g, b] = &psf.rgb;
                (
                    psf_exr_bytes(n, &[("R", r), ("G", g), ("B", b)], &header, &exr_path)?,
                    log_preview(n, [r, g, b], 6.0),
                )
            };
            write_atomic(&exr_path, &exr)?;
            write_atomic(
                &png_path,
                &png_rgb8(n as u32, n as u32, preview, &png_path)?,
            )?;
            if psf_options.save_aperture {
                let path = out.join(format!("aperture_{frame:04}.png"));
                let grid = sim.world.resource::<crate::aperture::ApertureGrid>();
                write_atomic(&path, &png_grey16(n, &grid.transmission, &path)?)?;
            }
            Ok(())
        },
    )?;
    let dpp = sim.world.resource::<Psf>().degrees_per_pixel;
    let (paths, rows) = write_run_files(
        out,
        "psf",
        config,
        frames,
        log,
        serde_json::json!({"degrees_per_pixel": dpp, "mono": psf_options.mono}),
    )?;
    print_warnings(&sim);
    if !options.quiet {
        println!(
            "{} PSFs, {} x {} samples, {dpp:.6} degrees per pixel, seed {}",
            rows, config.aperture.grid, config.aperture.grid, config.run.seed
        );
        println!("  {}/psf_NNNN.exr (+ .png previews)", out.display());
        for p in paths {
            println!("  {}", p.display());
        }
    }
    Ok(())
}

/// Where a glare sequence's frames come from.
pub enum FrameSource {
    /// Ray-cast a scene (the camera may move; eye mode closes the pupil loop).
    Scene(Box<Scene>),
    /// Input images with their vertical field of view in degrees: one still (repeated) or a sequence.
    Images(Vec<PathBuf>, f64, f64),
}

/// What a glare sequence writes per frame.
#[derive(Clone, Copy, Debug)]
pub struct GlareOptions {
    /// Skip the glare (render only).
    pub no_glare: bool,
    /// Write the contact sheet (demo).
    pub contact_sheet: bool,
}

/// `eyeglare render`, `apply` and `demo`: frame_NNNN.exr (HDR, cd/m²) and .png, psf/psf_NNNN.exr,
/// optional glare_NNNN.exr, state.csv, state.png, run.json.
pub fn glare_series(
    config: &Config,
    source: FrameSource,
    frames: u64,
    out: &Path,
    glare: GlareOptions,
    options: &RunOptions,
) -> Result<(), Error> {
    let mut config = config.clone();
    let mut sim;
    let (width, height, vfov, with_margin, inputs, peak) = match source {
        FrameSource::Scene(scene) => {
            let (w, h) = (scene.camera.width as usize, scene.camera.height as usize);
            let margin = config.glare.max_margin_px as usize;
            let estimate = crate::export::memory::estimate_bytes(
                &config,
                Some((w, h, margin)),
                scene.triangles.len(),
            );
            crate::export::memory::check_fits(estimate, "render")?;
            let renderer = Renderer::new(*scene);
            let camera = renderer.scene().camera.clone();
            if camera.eye_mode {
                // Start adapted to the scene's frame-0 field.
                let view = crate::camera::view::CameraView::at(&camera, 0.0, Some(0.0), None);
                config.adaptation.luminance_cd_m2 = crate::camera::render::probe_luminance(
                    &renderer,
                    &view,
                    config.run.seed,
                    0,
                    &mut HdrImage::new(1, 1),
                )
                .clamp(1e-6, 1e9);
            }
            sim = Simulation::new(&config);
            if camera.eye_mode {
                sim.world
                    .remove_resource::<crate::eye::resources::LuminanceSchedule>();
            }
            sim.world
                .insert_resource(RenderTarget::new(renderer, config.run.seed));
            (
                camera.width as usize,
                camera.height as usize,
                f64::from(camera.vfov_deg),
                true,
                Vec::new(),
                1.0,
            )
        }
        FrameSource::Images(paths, vfov, peak) => {
            let first = crate::io::image::load_input_frame(&paths[0], peak)?;
            sim = Simulation::new(&config);
            let (w, h) = (first.width, first.height);
            sim.world.insert_resource(SourceFrame {
                image: first,
                margin: 0,
            });
            (w, h, vfov, false, paths, peak)
        }
    };
    if !glare.no_glare {
        if !inputs.is_empty() {
            let estimate =
                crate::export::memory::estimate_bytes(&config, Some((width, height, 0)), 0);
            crate::export::memory::check_fits(estimate, "apply")?;
        }
        insert_optics(&mut sim.world, &config, false)?;
        let (n, dpp) = {
            let psf = sim.world.resource::<Psf>();
            (psf.n, psf.degrees_per_pixel)
        };
        let composite = Composite::new(width, height, vfov, n, dpp, &config.glare, with_margin);
        let margin = composite.margin;
        sim.world.insert_resource(composite);
        if let Some(mut target) = sim.world.get_resource_mut::<RenderTarget>() {
            target.margin = margin as u32;
        }
    }
    if sim.world.get_resource::<SourceFrame>().is_none() {
        sim.world.insert_resource(SourceFrame {
            image: HdrImage::new(1, 1),
            margin: 0,
        });
    }
    prepare_output(out, options)?;
    if !glare.no_glare {
        let psf_dir = out.join("psf");
        std::fs::create_dir_all(&psf_dir).map_err(|e| Error::Write {
            path: psf_dir.clone(),
            source: e,
        })?;
    }
    let files = |f: u64| {
        let mut v = vec![
            out.join(format!("frame_{f:04}.exr")),
            out.join(format!("frame_{f:04}.png")),
        ];
        if !glare.no_glare {
            v.push(out.join("psf").join(format!("psf_{f:04}.exr")));
            if config.glare.write_glare_only {
                v.push(out.join(format!("glare_{f:04}.exr")));
            }
        }
        v
    };
    let mut thumbnails: Vec<(u64, Vec<u8>)> = Vec::new();
    let sequence = inputs.len() > 1;
    let tonemap = config.tonemap.clone();
    let prepare = |sim: &mut Simulation, frame: u64| -> Result<(), Error> {
        if sequence {
            let path = &inputs[(frame as usize).min(inputs.len() - 1)];
            let image = crate::io::image::load_input_frame(path, peak)?;
            if (image.width, image.height) != (width, height) {
                return Err(Error::Usage(format!(
                    "{}: size {}x{}: allowed the sequence's size {width}x{height}",
                    path.display(),
                    image.width,
                    image.height
                )));
            }
            sim.world.resource_mut::<SourceFrame>().image = image;
        }
        Ok(())
    };
    let log = run_frames(
        &mut sim,
        frames,
        out,
        options,
        "frames",
        files,
        prepare,
        |sim, frame, state| {
            let exr_path = out.join(format!("frame_{frame:04}.exr"));
            let png_path = out.join(format!("frame_{frame:04}.png"));
            let frame_image: &HdrImage = match sim.world.get_resource::<Composite>() {
                Some(c) => &c.output,
                None => &sim.world.resource::<SourceFrame>().image,
            };
            write_atomic(
                &exr_path,
                &hdr_exr_bytes(frame_image, frame, state.time_s, &exr_path)?,
            )?;
            let ldr = tone_map(&frame_image.rgb, &tonemap, state.adaptation_cd_m2);
            if glare.contact_sheet && frame % 6 == 0 {
                thumbnails.push((
                    frame,
                    thumbnail(&ldr, frame_image.width, frame_image.height, 4),
                ));
            }
            write_atomic(
                &png_path,
                &png_rgb8(
                    frame_image.width as u32,
                    frame_image.height as u32,
                    ldr,
                    &png_path,
                )?,
            )?;
            if !glare.no_glare {
                let psf = sim.world.resource::<Psf>();
                let path = out.join("psf").join(format!("psf_{frame:04}.exr"));
                let [r, g, b] = &psf.rgb;
                let header = psf_header(psf, state, frame, config.run.seed);
                write_atomic(
                    &path,
                    &psf_exr_bytes(psf.n, &[("R", r), ("G", g), ("B", b)], &header, &path)?,
                )?;
                if config.glare.write_glare_only {
                    let composite = sim.world.resource::<Composite>();
                    let source = sim.world.resource::<SourceFrame>();
                    let m = composite.margin;
                    let (w, h) = composite.size;
                    let mut only = HdrImage::new(w, h);
                    for y in 0..h {
                        for x in 0..w {
                            let s = source.image.rgb[(y + m) * source.image.width + x + m];
                            let o = composite.output.rgb[y * w + x];
                            only.rgb[y * w + x] = [o[0] - s[0], o[1] - s[1], o[2] - s[2]];
                        }
                    }
                    let path = out.join(format!("glare_{frame:04}.exr"));
                    write_atomic(&path, &hdr_exr_bytes(&only, frame, state.time_s, &path)?)?;
                }
            }
            Ok(())
        },
    )?;
    let mut extra = serde_json::json!({"width": width, "height": height, "vfov_deg": vfov, "glare": !glare.no_glare});
    if let Some(c) = sim.world.get_resource::<Composite>() {
        extra["margin_px"] = serde_json::json!(c.margin);
        extra["psf_pixels_per_image_pixel"] = serde_json::json!(1.0 / c.q);
        extra["kernel_side_px"] = serde_json::json!(2 * c.r + 1);
    }
    if let Some(t) = sim.world.get_resource::<RenderTarget>() {
        extra["camera"] =
            serde_json::to_value(&t.renderer.scene().camera).expect("camera serialises");
        extra["triangles"] = serde_json::json!(t.renderer.scene().triangles.len());
        extra["frames_ray_cast"] = serde_json::json!(t.renders);
    }
    let (mut paths, rows) = write_run_files(out, "render", &config, frames, log, extra)?;
    if glare.contact_sheet && !thumbnails.is_empty() {
        let path = out.join("contact.png");
        let (tw, th) = ((width / 4).max(1), (height / 4).max(1));
        let sheet = contact_sheet(&thumbnails, tw, th, 4);
        write_atomic(
            &path,
            &png_rgb8(sheet.1 as u32, sheet.2 as u32, sheet.0, &path)?,
        )?;
        paths.push(path);
    }
    print_warnings(&sim);
    if !options.quiet {
        println!(
            "{} frames, {width} x {height}, {}",
            rows,
            if glare.no_glare {
                "no glare"
            } else {
                "with glare"
            }
        );
        println!(
            "  {}/frame_NNNN.exr (+ .png){}",
            out.display(),
            if glare.no_glare {
                ""
            } else {
                ", psf/psf_NNNN.exr"
            }
        );
        for p in paths {
            println!("  {}", p.display());
        }
    }
    Ok(())
}

/// A box-filtered thumbnail of 8-bit RGB at 1/`f` size.
fn thumbnail(rgb: &[u8], w: usize, h: usize, f: usize) -> Vec<u8> {
    let (tw, th) = ((w / f).max(1), (h / f).max(1));
    let mut out = vec![0u8; tw * th * 3];
    for y in 0..th {
        for x in 0..tw {
            for c in 0..3 {
                let mut sum = 0u32;
                for dy in 0..f {
                    for dx in 0..f {
                        let (sx, sy) = ((x * f + dx).min(w - 1), (y * f + dy).min(h - 1));
                        sum += u32::from(rgb[(sy * w + sx) * 3 + c]);
                    }
                }
                out[(y * tw + x) * 3 + c] = (sum / (f * f) as u32) as u8;
            }
        }
    }
    out
}

/// Tiles thumbnails `columns` wide; returns (pixels, width, height).
fn contact_sheet(
    thumbs: &[(u64, Vec<u8>)],
    tw: usize,
    th: usize,
    columns: usize,
) -> (Vec<u8>, usize, usize) {
    let rows = thumbs.len().div_ceil(columns);
    let (w, h) = (tw * columns, th * rows);
    let mut out = vec![0u8; w * h * 3];
    for (k, (_, t)) in thumbs.iter().enumerate() {
        let (ox, oy) = ((k % columns) * tw, (k / columns) * th);
        for y in 0..th {
            let dst = ((oy + y) * w + ox) * 3;
            out[dst..dst + tw * 3].copy_from_slice(&t[y * tw * 3..(y + 1) * tw * 3]);
        }
    }
    (out, w, h)
}
