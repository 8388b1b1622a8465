//! The run configuration: every tunable of the eye, with its unit, default and allowed range.
//!
//! A config file is TOML with one table per part (`[pupil]`, `[lens]`, …). Every key is optional; a missing
//! key takes its field's default. Unknown keys, wrong types, NaN, infinities and out-of-range
//! values are refused with a [`crate::error::ConfigError`] naming the file, the key, the value and what is allowed.
//!
//! [`KEYS`] is the single table that states each key's allowed values (and its unit and meaning in one
//! line); it drives both the validation and `eyeglare config`, which prints the complete default file with
//! these comments. The fields below say what each key means and its default, not its range. Constants
//! marked *choose* (time constants, stiffness, rates) are not measured anatomy: they are this crate's
//! choices, within what the sources allow.

use serde::{Deserialize, Serialize};

/// The whole configuration of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// Seed, frame rate and integrator substeps.
    pub run: RunConfig,
    /// Eye geometry shared by all parts.
    pub eye: EyeConfig,
    /// The luminance the eye adapts to, and how fast.
    pub adaptation: AdaptationConfig,
    /// Pupil size model and hippus.
    pub pupil: PupilConfig,
    /// Crystalline lens: fibres, particles and the mass–spring grid.
    pub lens: LensConfig,
    /// Cornea particles (static).
    pub cornea: CorneaConfig,
    /// Vitreous particles on a damped rigid body.
    pub vitreous: VitreousConfig,
    /// Retina particles (static).
    pub retina: RetinaConfig,
    /// Eyelids: blinks, squints, flinches.
    pub lids: LidsConfig,
    /// Eyelashes on both lids.
    pub lashes: LashesConfig,
    /// The pupil-plane aperture grid.
    pub aperture: ApertureConfig,
    /// Wavelengths, light spectrum and chromatic mode of the PSF.
    pub optics: OpticsConfig,
    /// Glare composition.
    pub glare: GlareConfig,
    /// Tone mapping of the PNG outputs.
    pub tonemap: TonemapConfig,
}

mod keys;
mod lids;
mod optics;
mod parts;
mod print;
mod validate;

pub use keys::{Allowed, KEYS, KeySpec};
pub use lids::*;
pub use optics::*;
pub use parts::*;

/// The largest `aperture.grid`.
pub const MAX_GRID: u32 = 4096;
