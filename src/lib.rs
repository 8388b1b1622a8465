//! eyeglare: a dynamic anatomical human eye, as ECS entities, that produces the glare it sees.
//!
//! Each frame the systems in `systems/` step the pupil (adaptation and hippus), the lids and lashes
//! (blinks, squints, flinches), the lens (a mass–spring grid carrying particles) and the vitreous (a damped
//! body pushed by saccades). Physics and sources are in each module's doc comment.
//!
//! ```
//! use eyeglare::{Config, Simulation};
//!
//! let mut config = Config::default();
//! config.adaptation.luminance_cd_m2 = 100.0; // a bright field, cd/m²
//! let mut eye = Simulation::new(&config);
//! for _ in 0..24 {
//!     eye.step(); // one frame at config.run.fps
//! }
//! let state = eye.state();
//! assert!((1.5..=9.0).contains(&state.pupil_mm));
//! println!("t = {:.2} s, pupil {:.2} mm, defocus {:.3} D", state.time_s, state.pupil_mm, state.defocus_d);
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod aperture;
pub mod bvh;
pub mod camera;
pub mod chromatic;
pub mod cli;
pub mod components;
pub mod composite;
pub mod config;
pub mod convolve;
pub mod czt;
pub mod demo_scene;
pub mod error;
pub mod eye;
pub mod fft2;
pub mod image_io;
pub mod io;
pub mod noise;
pub mod params;
pub mod plot;
pub mod psf;
pub mod render;
pub mod resources;
pub mod scatter;
pub mod scene;
pub mod schedule;
pub mod sequence;
pub mod spectrum;
pub mod stage_timing;
pub mod state;
#[path = "../systems/mod.rs"]
pub mod systems;
pub mod tonemap;

pub use config::Config;
pub use error::Error;
pub use schedule::{Simulation, Stage, build_schedule};
