//! eyeglare: a dynamic anatomical human eye, as ECS entities, and the glare it sees.
//!
//! Each frame the systems in `systems/` step the pupil (adaptation and hippus), the lids and lashes
//! (blinks, squints, flinches), the lens (a mass–spring grid carrying particles) and the vitreous (a damped
//! body pushed by saccades); rasterise every part into one pupil-plane aperture; FFT it into the eye's PSF
//! and its 32-wavelength colour PSF; ray-cast a scene; and convolve the frame with that frame's PSF.
//! Stages are one [`Stage`] set ordered in [`build_schedule`]. Physics and sources are in each module's
//! doc comment.
//!
//! The folders are the pipeline, and depend one way (bottom up; `tests/layout.rs` fails on an import
//! cycle or a use against the layers):
//! - plumbing: [`error`], [`util`] (the frame type, colour, lane-fixed sums, noise), [`config`] (the key
//!   table and its checks), [`io`] (atomic files, EXR, PNG, reading images);
//! - [`eye`]: the eye's parts as components, its resources and each model's parameters;
//! - the stages' models, plain functions with their oracles beside them: [`dynamics`] (pupil, lids, lens,
//!   vitreous), [`aperture`] (the pupil-plane grid), [`spectral`] (spectra, CIE observer, the chromatic
//!   PSF), [`psf`] (FFT, chirp-z, naive DFTs), [`camera`] (view, BVH, packets, shading, scenes),
//!   [`glare`] (resampling, FFT convolution, composite, tone mapping);
//! - [`systems`]: one ECS system per file, applying those models to the world; [`schedule`]: the eye
//!   spawned and the systems ordered by [`Stage`];
//! - [`export`]: runs of many frames and the files they leave; [`app`]: the command line.
//!
//! ```
//! use eyeglare::{Config, Simulation, psf::{Psf, insert_optics}};
//!
//! let mut config = Config::default();
//! config.aperture.grid = 128; // PSF samples per side
//! let mut eye = Simulation::new(&config); // a bevy_ecs World + the per-frame Schedule
//! insert_optics(&mut eye.world, &config, false).unwrap(); // enable the Aperture and Psf stages
//! let state = eye.step().clone(); // one frame of 1/fps
//! let psf = eye.world.resource::<Psf>();
//! let total: f32 = psf.mono.iter().sum();
//! assert!((total - 1.0).abs() < 1e-4 && (1.5..=9.0).contains(&state.pupil_mm));
//! println!("pupil {:.2} mm, {:.5}°/sample", state.pupil_mm, psf.degrees_per_pixel);
//! ```

// No unsafe code, but for one module: the AVX-512 and AVX2 builds of the chromatic loops (spectral::simd),
// behind CPU checks, whose gathers are the measured hot path of the spectral stage. The ray packets' and
// ray generation's builds (camera::packet, camera::samples, camera::render) are plain safe lane loops; the
// `multiversion` crate's macro compiles them per CPU feature set and makes the checked calls.
#![deny(unsafe_code)]
#![warn(missing_docs)]

// The layers, bottom up; a module uses only its own folder and lower layers (tests/layout.rs checks it).
// Plumbing: no knowledge of the eye.
pub mod error;
pub mod util;

pub mod config;
pub mod io;

// The eye as ECS data.
pub mod eye;

// The stages' models and algorithms, as plain functions and types.
pub mod aperture;
pub mod camera;
pub mod dynamics;
pub mod spectral;

pub mod psf;

pub mod glare;

// The systems that apply them to the world, and the schedule that orders them.
#[path = "../systems/mod.rs"]
pub mod systems;

pub mod schedule;

// Runs of many frames and their files; the command line.
pub mod export;

pub mod app;

pub use config::Config;
pub use error::Error;
pub use schedule::{Simulation, Stage, build_schedule};
