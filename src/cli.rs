//! The command line: `eyeglare [config|simulate|demo]`. Bare `eyeglare` runs the demo.
//!
//! Every error is printed as one line `eyeglare: error: …` naming the file, key, value and what is allowed;
//! input and usage errors exit with code 2, runtime failures (disk, permissions) with 1.

use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand};

use crate::config::Config;
use crate::error::{ConfigError, Error};
use crate::io::{prepare_output_dir, write_atomic};
use crate::plot::state_plot_png;
use crate::resources::FrameState;
use crate::schedule::Simulation;
use crate::state::to_csv;

/// Most frames one run may ask for.
pub const MAX_FRAMES: u64 = 1_000_000;

#[derive(Parser, Debug)]
#[command(
    name = "eyeglare",
    version,
    about = "A dynamic human eye and the glare it sees"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Print the complete default config as commented TOML (every key, unit, range, default).
    Config,
    /// Run the eye's dynamics only and write state.csv, state.png and run.json.
    Simulate(SimulateArgs),
    /// A time series of the eye's PSFs: psf_NNNN.exr (+ .png previews), state.csv, run.json.
    Psf(PsfArgs),
    /// Ray-cast a scene (a TOML file or the built-in `demo`) in HDR: frame_NNNN.exr and .png.
    Render(RenderArgs),
    /// Print each part's share of the light scattered out of the diffraction core.
    ScatterBudget(BudgetArgs),
    /// The main job on embedded defaults (today: 2 s of the default eye's PSFs at 24 fps into out/demo).
    Demo(DemoArgs),
}

#[derive(Args, Debug)]
struct RunArgs {
    /// Config file (TOML); see `eyeglare config`.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Frames to simulate, 1..=1000000 [default: 2 s at the frame rate].
    #[arg(long, value_name = "N")]
    frames: Option<u64>,
    /// Frames per second, 1..=1000 (overrides run.fps; fixed dt = 1/fps).
    #[arg(long, value_name = "HZ")]
    fps: Option<f64>,
    /// Seed of all random streams, 0..=2^63-1 (overrides run.seed).
    #[arg(long, value_name = "S")]
    seed: Option<u64>,
    /// Print nothing but errors.
    #[arg(long)]
    quiet: bool,
}

#[derive(Args, Debug)]
struct SimulateArgs {
    #[command(flatten)]
    run: RunArgs,
    /// Output folder (created; must be empty unless --force).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Overwrite files in a non-empty output folder.
    #[arg(long)]
    force: bool,
}

#[derive(Args, Debug)]
struct PsfArgs {
    #[command(flatten)]
    run: RunArgs,
    /// Aperture samples per side, 2^a·3^b in 64..=4096 (overrides aperture.grid).
    #[arg(long, value_name = "N")]
    grid: Option<u32>,
    /// Aperture image, PNG or EXR, grey = amplitude transmission (overrides aperture.image).
    #[arg(long, value_name = "FILE")]
    aperture: Option<PathBuf>,
    /// Write only the monochromatic PSF at optics.reference_nm (EXR channel Y).
    #[arg(long)]
    mono: bool,
    /// Also write each frame's aperture transmission as aperture_NNNN.png (16-bit grey).
    #[arg(long)]
    save_aperture: bool,
    /// Output folder (created; must be empty unless --force).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Overwrite files in a non-empty output folder.
    #[arg(long)]
    force: bool,
}

#[derive(Args, Debug)]
struct RenderArgs {
    #[command(flatten)]
    run: RunArgs,
    /// Scene file (TOML) or `demo` for the built-in night street.
    #[arg(long, value_name = "FILE|demo", default_value = "demo")]
    scene: String,
    /// Write the frames without glare (the only mode until the composition stage exists).
    #[arg(long)]
    no_glare: bool,
    /// Output folder (created; must be empty unless --force).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Overwrite files in a non-empty output folder.
    #[arg(long)]
    force: bool,
}

#[derive(Args, Debug)]
struct BudgetArgs {
    /// Config file (TOML); see `eyeglare config`.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct DemoArgs {
    /// Output folder [default: out/demo].
    #[arg(long, value_name = "DIR", default_value = "out/demo")]
    out: PathBuf,
    /// Print nothing but errors.
    #[arg(long)]
    quiet: bool,
}

/// Runs the command line and returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            // Usage errors as one line, like every other error.
            let text = e.render().to_string();
            let first = text
                .lines()
                .next()
                .unwrap_or("error: bad arguments")
                .trim_start_matches("error: ");
            eprintln!("eyeglare: error: {first} (see eyeglare --help)");
            return 2;
        }
        Err(e) => {
            let _ = e.print();
            return 0;
        }
    };
    match run(cli) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("eyeglare: error: {e}");
            e.exit_code()
        }
    }
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Some(Command::Config) => {
            print!("{}", Config::default_toml());
            Ok(())
        }
        Some(Command::Simulate(args)) => {
            let (config, frames) = resolve(&args.run)?;
            simulate(&config, frames, &args.out, args.force, args.run.quiet)
        }
        Some(Command::Psf(args)) => {
            let (mut config, frames) = resolve(&args.run)?;
            let cli_error = |flag: &str, e: ConfigError| Error::Config {
                file: flag.to_string(),
                source: e,
            };
            if let Some(grid) = args.grid {
                config.aperture.grid = grid;
                config.validate().map_err(|e| cli_error("--grid", e))?;
            }
            if let Some(path) = &args.aperture {
                config.aperture.image = Some(path.display().to_string());
            }
            let options = PsfOptions {
                mono: args.mono,
                save_aperture: args.save_aperture,
                quiet: args.run.quiet,
            };
            psf_series(&config, frames, &args.out, args.force, options)
        }
        Some(Command::Render(args)) => {
            let (config, frames) = resolve(&args.run)?;
            if !args.no_glare {
                return Err(Error::Usage(
                    "render: the glare composition stage is not built yet: pass --no-glare".into(),
                ));
            }
            let scene = crate::scene::Scene::load(&args.scene)?;
            render_series(
                &config,
                scene,
                frames,
                &args.out,
                args.force,
                args.run.quiet,
            )
        }
        Some(Command::ScatterBudget(args)) => {
            let config = match &args.config {
                Some(path) => Config::load(path)?,
                None => Config::default(),
            };
            let (rows, core_px) = crate::scatter::scatter_budget(&config)?;
            println!(
                "scatter budget at {} x {} samples over {} mm, core radius {core_px:.2} samples (3 x 1.22 lambda/D)",
                config.aperture.grid, config.aperture.grid, config.aperture.width_mm
            );
            println!("{:<10} {:>14} {:>8}", "part", "scattered", "share");
            for r in rows {
                println!(
                    "{:<10} {:>14.6e} {:>7.1} %",
                    r.part,
                    r.scattered,
                    100.0 * r.share
                );
            }
            Ok(())
        }
        Some(Command::Demo(args)) => demo(&args.out, args.quiet),
        None => demo(Path::new("out/demo"), false),
    }
}

/// Loads the config and applies command-line overrides, validating the result.
fn resolve(args: &RunArgs) -> Result<(Config, u64), Error> {
    let mut config = match &args.config {
        Some(path) => Config::load(path)?,
        None => Config::default(),
    };
    let cli_error = |flag: &str, e: ConfigError| Error::Config {
        file: flag.to_string(),
        source: e,
    };
    if let Some(fps) = args.fps {
        config.run.fps = fps;
        config.validate().map_err(|e| cli_error("--fps", e))?;
    }
    if let Some(seed) = args.seed {
        config.run.seed = seed;
        config.validate().map_err(|e| cli_error("--seed", e))?;
    }
    let frames = args.frames.unwrap_or((2.0 * config.run.fps).round() as u64);
    if !(1..=MAX_FRAMES).contains(&frames) {
        return Err(cli_error(
            "--frames",
            ConfigError {
                key: "frames".into(),
                value: frames.to_string(),
                allowed: format!("1..={MAX_FRAMES}"),
            },
        ));
    }
    Ok((config, frames))
}

/// Runs `frames` frames of dynamics and returns every frame's state.
pub fn simulate_states(config: &Config, frames: u64) -> Vec<FrameState> {
    let mut sim = Simulation::new(config);
    (0..frames).map(|_| sim.step().clone()).collect()
}

/// The `run.json` record: version, command, seed, frames and the resolved config.
pub fn run_json(command: &str, config: &Config, frames: u64) -> String {
    let record = serde_json::json!({
        "eyeglare_version": env!("CARGO_PKG_VERSION"),
        "command": command,
        "seed": config.run.seed,
        "frames": frames,
        "fps": config.run.fps,
        "config": config,
    });
    serde_json::to_string_pretty(&record).expect("the config serialises to JSON") + "\n"
}

fn simulate(
    config: &Config,
    frames: u64,
    out: &Path,
    force: bool,
    quiet: bool,
) -> Result<(), Error> {
    prepare_output_dir(out, force)?;
    let states = simulate_states(config, frames);
    let csv_path = out.join("state.csv");
    write_atomic(&csv_path, to_csv(&states).as_bytes())?;
    let png_path = out.join("state.png");
    write_atomic(&png_path, &state_plot_png(&states, &png_path)?)?;
    let json_path = out.join("run.json");
    write_atomic(&json_path, run_json("simulate", config, frames).as_bytes())?;
    if !quiet {
        let last = states.last().expect("frames >= 1");
        println!(
            "simulated {frames} frames ({:.2} s at {} fps, seed {}): final pupil {:.3} mm",
            last.time_s, config.run.fps, config.run.seed, last.pupil_mm
        );
        for path in [&csv_path, &png_path, &json_path] {
            println!("  {}", path.display());
        }
    }
    Ok(())
}

/// Options of a PSF time series.
#[derive(Clone, Copy, Debug, Default)]
pub struct PsfOptions {
    /// Only the mono PSF (EXR channel Y).
    pub mono: bool,
    /// Also write aperture PNGs.
    pub save_aperture: bool,
    /// Print nothing but errors.
    pub quiet: bool,
}

/// Writes `frames` PSFs of the eye into `out`: psf_NNNN.exr and .png, state.csv, state.png, run.json.
pub fn psf_series(
    config: &Config,
    frames: u64,
    out: &Path,
    force: bool,
    options: PsfOptions,
) -> Result<(), Error> {
    use crate::image_io::{PsfHeader, log_preview, png_grey16, png_rgb8, psf_exr_bytes};
    use crate::psf::{Psf, insert_optics};
    let mut sim = Simulation::new(config);
    insert_optics(&mut sim.world, config, options.mono)?;
    prepare_output_dir(out, force)?;
    let mut states = Vec::with_capacity(frames as usize);
    let mut degrees_per_pixel = 0.0;
    for frame in 0..frames {
        let state = sim.step().clone();
        let psf = sim.world.resource::<Psf>();
        let n = psf.n;
        degrees_per_pixel = psf.degrees_per_pixel;
        let header = PsfHeader {
            degrees_per_pixel: psf.degrees_per_pixel,
            wavelength_nm: psf.reference_nm,
            frame,
            time_s: state.time_s,
            pupil_diameter_mm: state.pupil_mm,
            seed: config.run.seed,
        };
        let exr_path = out.join(format!("psf_{frame:04}.exr"));
        let png_path = out.join(format!("psf_{frame:04}.png"));
        let (exr, preview) = if options.mono {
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
        if options.save_aperture {
            let path = out.join(format!("aperture_{frame:04}.png"));
            let grid = sim.world.resource::<crate::aperture::ApertureGrid>();
            write_atomic(&path, &png_grey16(n, &grid.transmission, &path)?)?;
        }
        states.push(state);
    }
    let csv_path = out.join("state.csv");
    write_atomic(&csv_path, to_csv(&states).as_bytes())?;
    let png_path = out.join("state.png");
    write_atomic(&png_path, &state_plot_png(&states, &png_path)?)?;
    let json_path = out.join("run.json");
    let mut record: serde_json::Value =
        serde_json::from_str(&run_json("psf", config, frames)).expect("run.json is JSON");
    record["degrees_per_pixel"] = serde_json::json!(degrees_per_pixel);
    record["mono"] = serde_json::json!(options.mono);
    write_atomic(
        &json_path,
        (serde_json::to_string_pretty(&record).expect("JSON") + "\n").as_bytes(),
    )?;
    for message in &sim.world.resource::<crate::resources::Warnings>().messages {
        eprintln!("eyeglare: warning: {message}");
    }
    if !options.quiet {
        let last = states.last().expect("frames >= 1");
        println!(
            "{frames} PSFs ({:.2} s at {} fps, seed {}), {} x {} samples, {:.6} degrees per pixel",
            last.time_s,
            config.run.fps,
            config.run.seed,
            config.aperture.grid,
            config.aperture.grid,
            degrees_per_pixel
        );
        println!(
            "  {}/psf_0000.exr .. psf_{:04}.exr (+ .png previews)",
            out.display(),
            frames - 1
        );
        for path in [&csv_path, &png_path, &json_path] {
            println!("  {}", path.display());
        }
    }
    Ok(())
}

/// Renders `frames` frames of `scene` seen by the eye into `out`: frame_NNNN.exr (HDR, cd/m²) and .png,
/// state.csv, state.png, run.json. In eye mode the eye starts adapted to the scene's log-average luminance.
pub fn render_series(
    config: &Config,
    scene: crate::scene::Scene,
    frames: u64,
    out: &Path,
    force: bool,
    quiet: bool,
) -> Result<(), Error> {
    use crate::image_io::{hdr_exr_bytes, png_rgb8, quick_tone_map};
    use crate::render::{HdrImage, RenderTarget, Renderer};
    let renderer = Renderer::new(scene);
    let mut config = config.clone();
    if renderer.scene.camera.eye_mode {
        // Start adapted to the scene: a quarter-size pinhole preview of frame 0.
        let mut preview_camera = renderer.scene.camera.clone();
        preview_camera.width = (preview_camera.width / 4).max(1);
        preview_camera.height = (preview_camera.height / 4).max(1);
        preview_camera.lens_samples = 1;
        let view = crate::camera::CameraView::at(&preview_camera, 0.0, Some(0.0), None);
        let mut preview = HdrImage::new(1, 1);
        renderer.render(&view, config.run.seed, 0, &mut preview);
        config.adaptation.luminance_cd_m2 = preview.log_average_luminance().clamp(1e-6, 1e9);
    }
    let mut sim = Simulation::new(&config);
    if renderer.scene.camera.eye_mode {
        // The camera, not a schedule, drives the adaptation input.
        sim.world
            .remove_resource::<crate::systems::LuminanceSchedule>();
    }
    let (w, h) = (
        renderer.scene.camera.width as usize,
        renderer.scene.camera.height as usize,
    );
    sim.world.insert_resource(RenderTarget {
        renderer,
        image: HdrImage::new(w, h),
        view: None,
        seed: config.run.seed,
        renders: 0,
    });
    prepare_output_dir(out, force)?;
    let mut states = Vec::with_capacity(frames as usize);
    for frame in 0..frames {
        let state = sim.step().clone();
        let target = sim.world.resource::<RenderTarget>();
        let exr_path = out.join(format!("frame_{frame:04}.exr"));
        let png_path = out.join(format!("frame_{frame:04}.png"));
        write_atomic(
            &exr_path,
            &hdr_exr_bytes(&target.image, frame, state.time_s, &exr_path)?,
        )?;
        let png = png_rgb8(w as u32, h as u32, quick_tone_map(&target.image), &png_path)?;
        write_atomic(&png_path, &png)?;
        states.push(state);
    }
    let csv_path = out.join("state.csv");
    write_atomic(&csv_path, to_csv(&states).as_bytes())?;
    let plot_path = out.join("state.png");
    write_atomic(&plot_path, &state_plot_png(&states, &plot_path)?)?;
    let json_path = out.join("run.json");
    let mut record: serde_json::Value =
        serde_json::from_str(&run_json("render", &config, frames)).expect("run.json is JSON");
    let target = sim.world.resource::<RenderTarget>();
    record["camera"] =
        serde_json::to_value(&target.renderer.scene.camera).expect("camera serialises");
    record["triangles"] = serde_json::json!(target.renderer.scene.triangles.len());
    write_atomic(
        &json_path,
        (serde_json::to_string_pretty(&record).expect("JSON") + "\n").as_bytes(),
    )?;
    if !quiet {
        println!(
            "rendered {frames} frames ({} ray-cast, the rest reused an unchanged view), {w} x {h}, {} triangles",
            target.renders,
            target.renderer.scene.triangles.len()
        );
        println!(
            "  {}/frame_0000.exr .. frame_{:04}.exr (+ .png)",
            out.display(),
            frames - 1
        );
        for path in [&csv_path, &plot_path, &json_path] {
            println!("  {}", path.display());
        }
    }
    Ok(())
}

fn demo(out: &Path, quiet: bool) -> Result<(), Error> {
    let config = Config::default();
    let frames = (2.0 * config.run.fps).round() as u64;
    if !quiet {
        println!(
            "eyeglare demo: the default eye's PSFs, {frames} frames at {} fps",
            config.run.fps
        );
    }
    // The demo is reproducible, so it replaces its own earlier output.
    psf_series(
        &config,
        frames,
        out,
        true,
        PsfOptions {
            quiet,
            ..Default::default()
        },
    )
}
