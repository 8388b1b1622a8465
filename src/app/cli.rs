//! The command line: `eyeglare [config|simulate|psf|render|apply|scatter-budget|demo]`. Bare `eyeglare`
//! runs the demo.
//!
//! Every error is printed as one line `eyeglare: error: …` naming the file, key, value and what is allowed;
//! input and usage errors exit with code 2, runtime failures (disk, permissions) with 1.

use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand};

use crate::config::Config;
use crate::error::{ConfigError, Error};
use crate::export::plot::state_plot_png;
use crate::export::series::{
    FrameSource, GlareOptions, PsfOptions, RunOptions, glare_series, psf_series,
};
use crate::export::state::{PlotEnvelope, to_csv};
use crate::eye::resources::FrameState;
use crate::io::atomic::{prepare_output_dir, write_atomic};
use crate::schedule::Simulation;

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
    /// Ray-cast a scene (a TOML file or the built-in `demo`) and add each frame's glare.
    Render(RenderArgs),
    /// Add moving glare to an HDR image, an LDR image or a folder of EXR frames.
    Apply(ApplyArgs),
    /// Print each part's share of the light scattered out of the diffraction core.
    ScatterBudget(BudgetArgs),
    /// Print a table of per-frame medians of every stage on this machine.
    Bench(BenchArgs),
    /// The main job on embedded defaults: 2 s of the demo night street at 24 fps with glare, into out/demo.
    Demo(DemoArgs),
}

#[derive(Args, Debug)]
struct RunArgs {
    /// Config file (TOML); see `eyeglare config`.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Frames, 1..=1000000 [default: 2 s at the frame rate].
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
struct OutArgs {
    /// Output folder (created; must be empty unless --force or --resume).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Overwrite files in a non-empty output folder.
    #[arg(long)]
    force: bool,
    /// Keep the frames already complete in the output folder and write the rest.
    #[arg(long)]
    resume: bool,
    /// Only frames A..B (half-open, 0-based): a shard of a longer sequence.
    #[arg(long, value_name = "A..B")]
    frame_range: Option<String>,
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
    #[command(flatten)]
    out: OutArgs,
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
}

#[derive(Args, Debug)]
struct RenderArgs {
    #[command(flatten)]
    run: RunArgs,
    #[command(flatten)]
    out: OutArgs,
    /// Scene file (TOML) or `demo` for the built-in night street.
    #[arg(long, value_name = "FILE|demo", default_value = "demo")]
    scene: String,
    /// Write the rendered frames without glare.
    #[arg(long)]
    no_glare: bool,
}

#[derive(Args, Debug)]
struct ApplyArgs {
    /// An EXR or Radiance .hdr image (linear, cd/m²), a PNG/JPEG (sRGB, scaled by --peak-luminance), or a
    /// folder of EXR frames.
    input: PathBuf,
    #[command(flatten)]
    run: RunArgs,
    #[command(flatten)]
    out: OutArgs,
    /// Vertical field of view of the input in degrees, 0.1..=170 (sets the angular size of a pixel).
    #[arg(long, value_name = "DEG")]
    vfov_deg: f64,
    /// Luminance in cd/m² of an LDR input's white (1.0), 1e-6..=1e9.
    #[arg(long, value_name = "CD_M2", default_value_t = 1000.0)]
    peak_luminance: f64,
}

#[derive(Args, Debug)]
struct BudgetArgs {
    /// Config file (TOML); see `eyeglare config`.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct BenchArgs {
    /// Config file (TOML); its aperture.grid sets the PSF size.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Frame width for the glare and ray-cast stages, pixels, 16..=16384.
    #[arg(long, default_value_t = 1920)]
    width: usize,
    /// Frame height, pixels, 16..=16384.
    #[arg(long, default_value_t = 1080)]
    height: usize,
    /// Timed runs per stage (median), 3..=1000.
    #[arg(long, default_value_t = 15)]
    runs: usize,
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
            // clap's message up to its usage block, joined into one line.
            let message: Vec<&str> = text
                .lines()
                .take_while(|l| !l.starts_with("Usage:"))
                .map(str::trim)
                .filter(|l| !l.is_empty())
                .collect();
            let message = message.join(" ");
            eprintln!(
                "eyeglare: error: {} (see eyeglare --help)",
                message.trim_start_matches("error: ")
            );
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
            // One line, whatever a library's message holds.
            let message: Vec<String> = e
                .to_string()
                .lines()
                .map(|l| l.trim().to_string())
                .filter(|l| !l.is_empty())
                .collect();
            eprintln!("eyeglare: error: {}", message.join(" "));
            e.exit_code()
        }
    }
}

fn cli_error(flag: &str, key: &str, value: String, allowed: &str) -> Error {
    Error::Config {
        file: flag.to_string(),
        source: ConfigError {
            key: key.into(),
            value,
            allowed: allowed.into(),
        },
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
            if let Some(grid) = args.grid {
                config.aperture.grid = grid;
                config.validate().map_err(|e| Error::Config {
                    file: "--grid".into(),
                    source: e,
                })?;
            }
            if let Some(path) = &args.aperture {
                config.aperture.image = Some(path.display().to_string());
            }
            let options = run_options(&args.out, args.run.quiet, frames)?;
            psf_series(
                &config,
                frames,
                &args.out.out,
                PsfOptions {
                    mono: args.mono,
                    save_aperture: args.save_aperture,
                },
                &options,
            )
        }
        Some(Command::Render(args)) => {
            let (config, frames) = resolve(&args.run)?;
            let options = run_options(&args.out, args.run.quiet, frames)?;
            let scene = crate::camera::scene::Scene::load(&args.scene)?;
            let glare = GlareOptions {
                no_glare: args.no_glare,
                contact_sheet: false,
            };
            glare_series(
                &config,
                FrameSource::Scene(Box::new(scene)),
                frames,
                &args.out.out,
                glare,
                &options,
            )
        }
        Some(Command::Apply(args)) => {
            let (config, frames) = resolve(&args.run)?;
            if !(args.vfov_deg.is_finite() && (0.1..=170.0).contains(&args.vfov_deg)) {
                return Err(cli_error(
                    "--vfov-deg",
                    "vfov_deg",
                    args.vfov_deg.to_string(),
                    "0.1..=170 (degrees)",
                ));
            }
            if !(args.peak_luminance.is_finite() && (1e-6..=1e9).contains(&args.peak_luminance)) {
                return Err(cli_error(
                    "--peak-luminance",
                    "peak_luminance",
                    args.peak_luminance.to_string(),
                    "1e-6..=1e9 (cd/m²)",
                ));
            }
            let inputs = input_frames(&args.input)?;
            // A sequence runs over its frames unless --frames says otherwise; a still becomes N frames.
            let frames = if inputs.len() > 1 && args.run.frames.is_none() {
                inputs.len() as u64
            } else {
                frames
            };
            let options = run_options(&args.out, args.run.quiet, frames)?;
            let source = FrameSource::Images(inputs, args.vfov_deg, args.peak_luminance);
            glare_series(
                &config,
                source,
                frames,
                &args.out.out,
                GlareOptions {
                    no_glare: false,
                    contact_sheet: false,
                },
                &options,
            )
        }
        Some(Command::ScatterBudget(args)) => {
            let config = match &args.config {
                Some(path) => Config::load(path)?,
                None => Config::default(),
            };
            let (rows, core_px) = crate::app::scatter::scatter_budget(&config)?;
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
        Some(Command::Bench(args)) => {
            let config = match &args.config {
                Some(path) => Config::load(path)?,
                None => Config::default(),
            };
            for (flag, v, lo, hi) in [
                ("--width", args.width, 16, 16384),
                ("--height", args.height, 16, 16384),
                ("--runs", args.runs, 3, 1000),
            ] {
                if !(lo..=hi).contains(&v) {
                    return Err(cli_error(
                        flag,
                        flag.trim_start_matches("--"),
                        v.to_string(),
                        &format!("{lo}..={hi}"),
                    ));
                }
            }
            let rows =
                crate::app::stage_timing::time_stages(&config, args.width, args.height, args.runs)?;
            print!(
                "{}",
                crate::app::stage_timing::table(&rows, rayon::current_num_threads())
            );
            Ok(())
        }
        Some(Command::Demo(args)) => demo(&args.out, args.quiet),
        None => demo(Path::new("out/demo"), false),
    }
}

/// The input frames of `apply`: the file itself, or a folder's EXR files in name order.
fn input_frames(input: &Path) -> Result<Vec<PathBuf>, Error> {
    if !input.is_dir() {
        if !input.exists() {
            return Err(Error::Read {
                path: input.to_path_buf(),
                source: std::io::Error::from(std::io::ErrorKind::NotFound),
            });
        }
        return Ok(vec![input.to_path_buf()]);
    }
    let mut frames: Vec<PathBuf> = std::fs::read_dir(input)
        .map_err(|e| Error::Read {
            path: input.to_path_buf(),
            source: e,
        })?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("exr")))
        .collect();
    frames.sort();
    if frames.is_empty() {
        return Err(Error::Usage(format!(
            "{}: no .exr frames in the folder: allowed a folder of EXR frames",
            input.display()
        )));
    }
    Ok(frames)
}

/// Output options from the flags; `--frame-range A..B` must lie within 0..=frames with A < B.
fn run_options(out: &OutArgs, quiet: bool, frames: u64) -> Result<RunOptions, Error> {
    if out.force && out.resume {
        return Err(Error::Usage(
            "--force and --resume: allowed one of them".into(),
        ));
    }
    let range = match &out.frame_range {
        None => None,
        Some(text) => {
            let parsed = text.split_once("..").and_then(|(a, b)| {
                Some((a.trim().parse::<u64>().ok()?, b.trim().parse::<u64>().ok()?))
            });
            match parsed {
                Some((a, b)) if a < b && b <= frames => Some((a, b)),
                _ => {
                    return Err(cli_error(
                        "--frame-range",
                        "frame_range",
                        text.clone(),
                        &format!("A..B with 0 <= A < B <= {frames} (--frames)"),
                    ));
                }
            }
        }
    };
    Ok(RunOptions {
        force: out.force,
        resume: out.resume,
        quiet,
        range,
    })
}

/// Loads the config and applies command-line overrides, validating the result.
fn resolve(args: &RunArgs) -> Result<(Config, u64), Error> {
    let mut config = match &args.config {
        Some(path) => Config::load(path)?,
        None => Config::default(),
    };
    if let Some(fps) = args.fps {
        config.run.fps = fps;
        config.validate().map_err(|e| Error::Config {
            file: "--fps".into(),
            source: e,
        })?;
    }
    if let Some(seed) = args.seed {
        config.run.seed = seed;
        config.validate().map_err(|e| Error::Config {
            file: "--seed".into(),
            source: e,
        })?;
    }
    let frames = args.frames.unwrap_or((2.0 * config.run.fps).round() as u64);
    if !(1..=MAX_FRAMES).contains(&frames) {
        return Err(cli_error(
            "--frames",
            "frames",
            frames.to_string(),
            &format!("1..={MAX_FRAMES}"),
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
    write_atomic(
        &png_path,
        &state_plot_png(&PlotEnvelope::from_states(&states), &png_path)?,
    )?;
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

/// The demo: the built-in night street, 2 s at 24 fps, 960 × 540, 512² PSFs, with glare, into `out`
/// (replacing its own earlier output: the demo is reproducible), with a contact sheet.
pub fn demo(out: &Path, quiet: bool) -> Result<(), Error> {
    let mut config = Config::default();
    // Highlights roll off instead of clipping, so the glare reads on screen.
    config.tonemap.curve = crate::config::ToneCurve::Filmic;
    let frames = (2.0 * config.run.fps).round() as u64;
    if !quiet {
        println!(
            "eyeglare demo: the night street through the default eye, {frames} frames at {} fps",
            config.run.fps
        );
    }
    let options = RunOptions {
        force: true,
        quiet,
        ..Default::default()
    };
    let scene = crate::camera::scene::demo::demo();
    glare_series(
        &config,
        FrameSource::Scene(Box::new(scene)),
        frames,
        out,
        GlareOptions {
            no_glare: false,
            contact_sheet: true,
        },
        &options,
    )
}
