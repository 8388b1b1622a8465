//! eyeglare: a dynamic anatomical human eye, as ECS entities, and the glare it sees.
//!
//! Each frame the systems in `systems/` step the pupil (adaptation and hippus), the lids and lashes
//! (blinks, squints, flinches), the lens (a mass–spring grid carrying particles) and the vitreous (a damped
//! body pushed by saccades); rasterise every part into one pupil-plane aperture; FFT it into the eye's PSF
//! and its 32-wavelength colour PSF; ray-cast a scene; and convolve the frame with that frame's PSF.
//! Stages are one [`Stage`] set ordered in [`build_schedule`]. Physics and sources are in each module's
//! doc comment.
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

// No unsafe code, but for one module: the AVX-512 and AVX2 builds of the chromatic loops (chromatic::simd),
// behind CPU checks, whose gathers are the measured hot path of the spectral stage. The ray packets' and
// ray generation's builds (packet, render) are plain safe lane loops; the `multiversion` crate's macro
// compiles them per CPU feature set and makes the checked calls.
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod aperture;
pub mod app;
pub mod camera;
pub mod config;
pub mod dynamics;
pub mod error;
pub mod export;
pub mod eye;
pub mod glare;
pub mod io;
pub mod psf;
pub mod schedule;
pub mod spectral;
#[path = "../systems/mod.rs"]
pub mod systems;
pub mod util;

pub use config::Config;
pub use error::Error;
pub use schedule::{Simulation, Stage, build_schedule};
