//! The run configuration: every tunable of the eye, with its unit, default and allowed range.
//!
//! A config file is TOML with one table per part (`[pupil]`, `[lens]`, …). Every key is optional; a missing
//! key takes the default written in [`KEYS`]. Unknown keys, wrong types, NaN, infinities and out-of-range
//! values are refused with a [`ConfigError`] naming the file, the key, the value and what is allowed.
//!
//! [`KEYS`] is the single table that documents each key (unit, range, meaning) and drives both the
//! validation and `eyeglare config`, which prints the complete default file with these comments.
//! Constants marked *choose* in `shared/MODEL.md` (time constants, stiffness, rates) are documented here as
//! this crate's choices.

use std::fmt::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{ConfigError, Error};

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
}

/// Seed, frame rate and integrator substeps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// Seed of every random stream, 0..=2^63-1. Default 1.
    pub seed: u64,
    /// Frames per second, 1..=1000. Default 24.
    pub fps: f64,
    /// Integrator substeps per frame, 0..=1000; 0 picks enough for a substep of at most 2 ms. Default 0.
    pub substeps: u32,
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            fps: 24.0,
            substeps: 0,
        }
    }
}

/// Eye geometry shared by all parts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EyeConfig {
    /// Distance from the pupil plane to the retina in mm, 15..=30. Default 22 (*choose*: MODEL.md gives 20–24).
    pub pupil_retina_mm: f64,
    /// Static refractive error in diopters, -20..=20, added to the lens's accommodation fluctuation. Default 0.
    pub refractive_error_d: f64,
}

impl Default for EyeConfig {
    fn default() -> Self {
        Self {
            pupil_retina_mm: 22.0,
            refractive_error_d: 0.0,
        }
    }
}

/// A step in the adaptation luminance at a given time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LuminanceStep {
    /// When the step happens, in seconds from the start, >= 0.
    pub time_s: f64,
    /// The field luminance from then on, in cd/m², 1e-6..=1e9.
    pub luminance_cd_m2: f64,
}

/// The luminance the eye adapts to, and how fast.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdaptationConfig {
    /// Field luminance at t = 0 in cd/m², 1e-6..=1e9; the eye starts adapted to it. Default 1 (a lit street at night).
    pub luminance_cd_m2: f64,
    /// Time constant of adaptation to a brighter field (pupil constricts) in s, 0.01..=60. Default 0.3.
    pub constrict_time_s: f64,
    /// Time constant of adaptation to a darker field (pupil dilates) in s, 0.01..=60. Default 3.
    pub dilate_time_s: f64,
    /// Luminance steps over time, in time order. Default none.
    pub steps: Vec<LuminanceStep>,
}

impl Default for AdaptationConfig {
    fn default() -> Self {
        Self {
            luminance_cd_m2: 1.0,
            constrict_time_s: 0.3,
            dilate_time_s: 3.0,
            steps: Vec::new(),
        }
    }
}

/// Which formula maps adaptation luminance to the mean pupil diameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PupilModel {
    /// Moon & Spencer 1944 as used by Ritschel et al. 2009, Eq. 2: p = 4.9 − 3 tanh(0.4 (log₁₀ L + 1)) mm.
    MoonSpencer,
    /// Frisvad's 2019 refit: p = 9 − 2.5 (1 + tanh(0.4 (ln(L π 10⁻¹) + 0.5))) mm.
    Frisvad2019,
}

/// Pupil size model and hippus.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PupilConfig {
    /// Mean-diameter model: "moon-spencer" or "frisvad-2019". Default "moon-spencer".
    pub model: PupilModel,
    /// Fixed pupil diameter in mm, 1.5..=9: no adaptation, no hippus (for measurements). Default unset.
    pub diameter_mm: Option<f64>,
    /// Pupil unrest (hippus, Ritschel et al. Eq. 1) on or off. Default true.
    pub hippus: bool,
    /// Standard deviation of the hippus noise term before the (p_max/p)√(1 − p/p_max) factor, in mm,
    /// 0..=2. Default 0.162, calibrated so a 6.66 mm mean pupil has SD ≈ 0.11 mm (the authors' demo).
    pub hippus_amplitude_mm: f64,
    /// Speed of the noise argument in mm/s: the noise is evaluated at speed·t/p cells (p in mm), 0.01..=100.
    /// Default 2.9, calibrated so a 6.66 mm pupil decorrelates (1/e) in ≈ 0.73 s with 90 % of its power
    /// below 0.63 Hz (the authors' demo: 0.74 s, 0.63 Hz).
    pub hippus_speed_mm_per_s: f64,
}

impl Default for PupilConfig {
    fn default() -> Self {
        Self {
            model: PupilModel::MoonSpencer,
            diameter_mm: None,
            hippus: true,
            hippus_amplitude_mm: 0.162,
            hippus_speed_mm_per_s: 2.9,
        }
    }
}

/// Crystalline lens: fibres, particles and the mass–spring grid that carries the particles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LensConfig {
    /// Lens part on or off (off: no fibres, no particles, no accommodation defocus). Default true.
    pub enabled: bool,
    /// Radial fibres (the gratings behind the lenticular halo), 0..=1000000. Default 200.
    pub fibres: u32,
    /// Fibre width in mm, 0.001..=1. Default 0.012.
    pub fibre_width_mm: f64,
    /// Fibre opacity (1 − transmittance at its centre line), 0..=1. Default 0.12.
    pub fibre_opacity: f64,
    /// Radius where fibres start, in mm, 0..=10. Default 0.6.
    pub fibre_inner_mm: f64,
    /// Lens particles riding the grid (the ciliary corona), 0..=1000000. Default 750.
    pub particles: u32,
    /// Mean lens-particle radius in mm, 0.0005..=1. Default 0.008.
    pub particle_radius_mm: f64,
    /// Lens-particle transmittance, 0..=1. Default 0.2.
    pub particle_transmittance: f64,
    /// Masses per side of the spring grid, 3..=129. Default 17 (Ritschel et al.).
    pub grid: u32,
    /// Half-width of the square grid in the pupil plane, in mm, 4.5..=10. Default 5.
    pub half_width_mm: f64,
    /// Natural frequency of a mass on its anchor spring in Hz, 0.1..=100 (*choose*). Default 8.
    pub natural_hz: f64,
    /// Damping ratio of the grid, 0.01..=10 (*choose*). Default 0.7.
    pub damping_ratio: f64,
    /// Neighbour-spring stiffness relative to the anchor spring, 0..=100 (*choose*). Default 1.
    pub coupling: f64,
    /// Radial strain of the lens per diopter of accommodation, 0..=0.2 (*choose*). Default 0.01.
    pub strain_per_diopter: f64,
    /// Standard deviation of the slow accommodation fluctuation (content below `lf_cutoff_hz`) in D,
    /// 0..=5 (*choose*). Default 0.12.
    pub lf_amplitude_d: f64,
    /// Upper frequency of the slow fluctuation in Hz, 0.05..=2. Default 0.6.
    pub lf_cutoff_hz: f64,
    /// Amplitude of the fast accommodation fluctuation in D, 0..=5 (*choose*). Default 0.05.
    pub hf_amplitude_d: f64,
    /// Band of the fast fluctuation's frequency in Hz [low, high], each 0.1..=10. Default [1.3, 2.1].
    pub hf_band_hz: [f64; 2],
}

impl Default for LensConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            fibres: 200,
            fibre_width_mm: 0.012,
            fibre_opacity: 0.12,
            fibre_inner_mm: 0.6,
            particles: 750,
            particle_radius_mm: 0.008,
            particle_transmittance: 0.2,
            grid: 17,
            half_width_mm: 5.0,
            natural_hz: 8.0,
            damping_ratio: 0.7,
            coupling: 1.0,
            strain_per_diopter: 0.01,
            lf_amplitude_d: 0.12,
            lf_cutoff_hz: 0.6,
            hf_amplitude_d: 0.05,
            hf_band_hz: [1.3, 2.1],
        }
    }
}

/// A layer of static particles: the cornea ([`CorneaLayer`]) or the retina ([`RetinaLayer`]).
///
/// One type for both layers; the marker type only picks the defaults, so that a partial `[retina]` table
/// fills its missing keys with the retina's defaults, not the cornea's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, bound = "")]
pub struct ParticleLayerConfig<L: LayerDefaults> {
    /// Part on or off. Default true.
    pub enabled: bool,
    /// Number of particles, 0..=1000000. Default 200 (cornea), 6 (retina).
    pub particles: u32,
    /// Mean particle radius in mm, 0.0005..=2. Default 0.02 (cornea), 0.12 (retina).
    pub radius_mm: f64,
    /// Particle transmittance, 0..=1. Default 0.3 (cornea), 0.5 (retina).
    pub transmittance: f64,
    /// Radius of the disc the particles are scattered over, in mm, 0.1..=10. Default 4.8.
    pub extent_mm: f64,
    #[serde(skip)]
    #[doc(hidden)]
    pub _layer: std::marker::PhantomData<L>,
}

/// The defaults of one particle layer: (particles, radius_mm, transmittance).
pub trait LayerDefaults:
    Clone + std::fmt::Debug + PartialEq + Default + Send + Sync + 'static
{
    /// Default particle count, mean radius in mm and transmittance.
    const DEFAULTS: (u32, f64, f64);
}

/// Marker of the cornea layer: many small, fairly faint, static particles.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct CorneaLayer;
impl LayerDefaults for CorneaLayer {
    const DEFAULTS: (u32, f64, f64) = (200, 0.02, 0.3);
}

/// Marker of the retina layer: few, larger, static particles.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RetinaLayer;
impl LayerDefaults for RetinaLayer {
    const DEFAULTS: (u32, f64, f64) = (6, 0.12, 0.5);
}

/// The cornea's particle layer.
pub type CorneaConfig = ParticleLayerConfig<CorneaLayer>;
/// The retina's particle layer.
pub type RetinaConfig = ParticleLayerConfig<RetinaLayer>;

impl<L: LayerDefaults> Default for ParticleLayerConfig<L> {
    fn default() -> Self {
        let (particles, radius_mm, transmittance) = L::DEFAULTS;
        Self {
            enabled: true,
            particles,
            radius_mm,
            transmittance,
            extent_mm: 4.8,
            _layer: std::marker::PhantomData,
        }
    }
}

/// Vitreous particles on a damped rigid body pushed by saccades.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VitreousConfig {
    /// Part on or off. Default true.
    pub enabled: bool,
    /// Number of particles, 0..=1000000. Default 100.
    pub particles: u32,
    /// Mean particle radius in mm, 0.0005..=2. Default 0.03.
    pub radius_mm: f64,
    /// Particle transmittance, 0..=1. Default 0.3.
    pub transmittance: f64,
    /// Depth of the body's centre behind the pupil in mm, 5..=25. Default 12.
    pub centre_depth_mm: f64,
    /// Radius of the body in mm, 1..=15. Default 8.
    pub radius_body_mm: f64,
    /// Mean saccade rate (Poisson) in 1/s, 0..=20 (*choose*). Default 1.5.
    pub saccade_rate_hz: f64,
    /// Standard deviation of the angular-velocity kick of one saccade per axis, in rad/s, 0..=10. Default 0.08.
    pub impulse_rad_s: f64,
    /// Natural frequency of the body's restoring spring in Hz, 0.01..=20 (*choose*). Default 0.5.
    pub natural_hz: f64,
    /// Damping ratio of the body, 1..=20 (overdamped by MODEL.md; *choose*). Default 1.5.
    pub damping_ratio: f64,
}

impl Default for VitreousConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            particles: 100,
            radius_mm: 0.03,
            transmittance: 0.3,
            centre_depth_mm: 12.0,
            radius_body_mm: 8.0,
            saccade_rate_hz: 1.5,
            impulse_rad_s: 0.08,
            natural_hz: 0.5,
            damping_ratio: 1.5,
        }
    }
}

/// Eyelids: positions of their edges and their motions.
///
/// Lid edges are heights in the pupil plane in mm, + up, 0 at the pupil centre.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LidsConfig {
    /// Lids on or off (off: never in the aperture, never move). Default true.
    pub enabled: bool,
    /// Upper lid edge when open, in mm, -10..=10. Default 4.6.
    pub open_upper_mm: f64,
    /// Lower lid edge when open, in mm, -10..=10. Default -5.2.
    pub open_lower_mm: f64,
    /// Height where the closed lids meet, in mm, between the open edges; at or below -4.5 the closed upper
    /// lid covers any pupil (the lower lid rises only from `open_lower_mm` to here). Default -4.8.
    pub closed_mm: f64,
    /// Mean spontaneous blink rate (Poisson) per minute, 0..=120 (*choose*). Default 15.
    pub blink_rate_per_min: f64,
    /// Range of a blink's closing-and-opening time in s [min, max], each 0.05..=2. Default [0.15, 0.35].
    pub blink_duration_s: [f64; 2],
    /// Share of a blink spent closing (closing is faster than opening), 0.05..=0.95. Default 0.35.
    pub blink_close_share: f64,
    /// Mean squint rate (Poisson) per minute, 0..=60 (*choose*). Default 0.5.
    pub squint_rate_per_min: f64,
    /// Range of how long a squint is held, in s [min, max], each 0.05..=60. Default [1, 4].
    pub squint_hold_s: [f64; 2],
    /// Closure of a squint (0 open, 1 closed), 0..=1. Default 0.45.
    pub squint_closure: f64,
    /// Time to go into and out of a squint, in s, 0.01..=5. Default 0.3.
    pub squint_ramp_s: f64,
    /// Flinch when the field luminance jumps up by more than this many decades between frames, 0.1..=12. Default 1.
    pub flinch_threshold_decades: f64,
    /// Closure at a flinch's peak, 0..=1; 0 disables flinches. Default 0.6.
    pub flinch_closure: f64,
    /// Duration of a flinch (fast close, slower reopen) in s, 0.05..=5. Default 0.3.
    pub flinch_duration_s: f64,
}

impl Default for LidsConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            open_upper_mm: 4.6,
            open_lower_mm: -5.2,
            closed_mm: -4.8,
            blink_rate_per_min: 15.0,
            blink_duration_s: [0.15, 0.35],
            blink_close_share: 0.35,
            squint_rate_per_min: 0.5,
            squint_hold_s: [1.0, 4.0],
            squint_closure: 0.45,
            squint_ramp_s: 0.3,
            flinch_threshold_decades: 1.0,
            flinch_closure: 0.6,
            flinch_duration_s: 0.3,
        }
    }
}

/// Eyelashes on both lids.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LashesConfig {
    /// Lashes on or off. Default true.
    pub enabled: bool,
    /// Lashes on the upper lid, 0..=1000000. Default 40.
    pub upper: u32,
    /// Lashes on the lower lid, 0..=1000000. Default 15.
    pub lower: u32,
    /// Range of the visible length of a lash in mm [min, max], each 0.1..=20. Default [1.5, 3].
    pub length_mm: [f64; 2],
    /// Lash width in mm, 0.005..=1. Default 0.08.
    pub width_mm: f64,
    /// Curvature of a lash in 1/mm (how fast its direction turns along it), -5..=5. Default 0.15.
    pub curvature_per_mm: f64,
    /// Spread of lash directions around the vertical in degrees, 0..=90. Default 25.
    pub spread_deg: f64,
    /// Half-width of the lid margin that carries lashes, in mm, 0.5..=15. Default 6.
    pub half_span_mm: f64,
}

impl Default for LashesConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            upper: 40,
            lower: 15,
            length_mm: [1.5, 3.0],
            width_mm: 0.08,
            curvature_per_mm: 0.15,
            spread_deg: 25.0,
            half_span_mm: 6.0,
        }
    }
}

/// What values a key allows.
#[derive(Clone, Copy, Debug)]
pub enum Allowed {
    /// A finite number (or each element of an array) in `min..=max`.
    Range(f64, f64),
    /// A boolean.
    Bool,
    /// One of the listed strings.
    Choice(&'static [&'static str]),
    /// A list of tables, checked by hand.
    Table,
}

/// One documented key: dotted name, allowed values, and the doc line printed by `eyeglare config`.
pub struct KeySpec {
    /// Dotted key, e.g. `pupil.diameter_mm`.
    pub key: &'static str,
    /// What values are allowed.
    pub allowed: Allowed,
    /// Unit and meaning.
    pub doc: &'static str,
    /// For optional keys without a default: an example value, printed commented out.
    pub example: Option<&'static str>,
}

const fn k(key: &'static str, allowed: Allowed, doc: &'static str) -> KeySpec {
    KeySpec {
        key,
        allowed,
        doc,
        example: None,
    }
}

use Allowed::{Bool, Choice, Range, Table};

/// Every key of the config, in the order `eyeglare config` prints them.
pub const KEYS: &[KeySpec] = &[
    k(
        "run.seed",
        Range(0.0, 9.223_372_036_854_775e18),
        "seed of every random stream",
    ),
    k(
        "run.fps",
        Range(1.0, 1000.0),
        "frames per second (fixed dt = 1/fps)",
    ),
    k(
        "run.substeps",
        Range(0.0, 1000.0),
        "integrator substeps per frame; 0 = enough for <= 2 ms each",
    ),
    k(
        "eye.pupil_retina_mm",
        Range(15.0, 30.0),
        "pupil-to-retina distance d, mm",
    ),
    k(
        "eye.refractive_error_d",
        Range(-20.0, 20.0),
        "static defocus added to the lens fluctuation, diopters",
    ),
    k(
        "adaptation.luminance_cd_m2",
        Range(1e-6, 1e9),
        "field luminance at t = 0 (eye starts adapted), cd/m²",
    ),
    k(
        "adaptation.constrict_time_s",
        Range(0.01, 60.0),
        "time constant towards a brighter field, s (95 % in 3x)",
    ),
    k(
        "adaptation.dilate_time_s",
        Range(0.01, 60.0),
        "time constant towards a darker field, s (95 % in 3x)",
    ),
    KeySpec {
        key: "adaptation.steps",
        allowed: Table,
        doc: "luminance steps in time order: { time_s >= 0, luminance_cd_m2 1e-6..=1e9 }",
        example: Some("[{ time_s = 1.0, luminance_cd_m2 = 1000.0 }]"),
    },
    k(
        "pupil.model",
        Choice(&["moon-spencer", "frisvad-2019"]),
        "mean pupil diameter from luminance",
    ),
    KeySpec {
        key: "pupil.diameter_mm",
        allowed: Range(1.5, 9.0),
        doc: "fixed pupil diameter, mm; set = no adaptation, no hippus",
        example: Some("4.0"),
    },
    k(
        "pupil.hippus",
        Bool,
        "pupil unrest (Ritschel et al. 2009, Eq. 1)",
    ),
    k(
        "pupil.hippus_amplitude_mm",
        Range(0.0, 2.0),
        "SD of the hippus noise term, mm",
    ),
    k(
        "pupil.hippus_speed_mm_per_s",
        Range(0.01, 100.0),
        "noise argument speed: noise(speed·t/p), mm/s",
    ),
    k(
        "lens.enabled",
        Bool,
        "lens fibres, particles and accommodation defocus",
    ),
    k(
        "lens.fibres",
        Range(0.0, 1e6),
        "radial fibres (lenticular halo gratings)",
    ),
    k("lens.fibre_width_mm", Range(0.001, 1.0), "fibre width, mm"),
    k(
        "lens.fibre_opacity",
        Range(0.0, 1.0),
        "fibre opacity at its centre line",
    ),
    k(
        "lens.fibre_inner_mm",
        Range(0.0, 10.0),
        "radius where fibres start, mm",
    ),
    k(
        "lens.particles",
        Range(0.0, 1e6),
        "lens particles riding the spring grid (ciliary corona)",
    ),
    k(
        "lens.particle_radius_mm",
        Range(0.0005, 1.0),
        "mean lens-particle radius, mm",
    ),
    k(
        "lens.particle_transmittance",
        Range(0.0, 1.0),
        "lens-particle transmittance",
    ),
    k(
        "lens.grid",
        Range(3.0, 129.0),
        "masses per side of the spring grid",
    ),
    k(
        "lens.half_width_mm",
        Range(4.5, 10.0),
        "half-width of the spring grid, mm",
    ),
    k(
        "lens.natural_hz",
        Range(0.1, 100.0),
        "natural frequency of a grid mass, Hz",
    ),
    k(
        "lens.damping_ratio",
        Range(0.01, 10.0),
        "damping ratio of the grid",
    ),
    k(
        "lens.coupling",
        Range(0.0, 100.0),
        "neighbour-spring stiffness / anchor stiffness",
    ),
    k(
        "lens.strain_per_diopter",
        Range(0.0, 0.2),
        "radial lens strain per diopter of accommodation",
    ),
    k(
        "lens.lf_amplitude_d",
        Range(0.0, 5.0),
        "SD of the slow accommodation fluctuation, D",
    ),
    k(
        "lens.lf_cutoff_hz",
        Range(0.05, 2.0),
        "upper frequency of the slow fluctuation, Hz",
    ),
    k(
        "lens.hf_amplitude_d",
        Range(0.0, 5.0),
        "amplitude of the fast accommodation fluctuation, D",
    ),
    k(
        "lens.hf_band_hz",
        Range(0.1, 10.0),
        "[low, high] band of the fast fluctuation, Hz",
    ),
    k("cornea.enabled", Bool, "cornea particles"),
    k(
        "cornea.particles",
        Range(0.0, 1e6),
        "number of cornea particles",
    ),
    k(
        "cornea.radius_mm",
        Range(0.0005, 2.0),
        "mean particle radius, mm",
    ),
    k(
        "cornea.transmittance",
        Range(0.0, 1.0),
        "particle transmittance",
    ),
    k(
        "cornea.extent_mm",
        Range(0.1, 10.0),
        "radius of the disc they are scattered over, mm",
    ),
    k(
        "vitreous.enabled",
        Bool,
        "vitreous particles on a damped body",
    ),
    k(
        "vitreous.particles",
        Range(0.0, 1e6),
        "number of vitreous particles",
    ),
    k(
        "vitreous.radius_mm",
        Range(0.0005, 2.0),
        "mean particle radius, mm",
    ),
    k(
        "vitreous.transmittance",
        Range(0.0, 1.0),
        "particle transmittance",
    ),
    k(
        "vitreous.centre_depth_mm",
        Range(5.0, 25.0),
        "depth of the body's centre behind the pupil, mm",
    ),
    k(
        "vitreous.radius_body_mm",
        Range(1.0, 15.0),
        "radius of the vitreous body, mm",
    ),
    k(
        "vitreous.saccade_rate_hz",
        Range(0.0, 20.0),
        "mean saccade rate (Poisson), 1/s",
    ),
    k(
        "vitreous.impulse_rad_s",
        Range(0.0, 10.0),
        "SD of a saccade's angular-velocity kick per axis, rad/s",
    ),
    k(
        "vitreous.natural_hz",
        Range(0.01, 20.0),
        "natural frequency of the body, Hz",
    ),
    k(
        "vitreous.damping_ratio",
        Range(1.0, 20.0),
        "damping ratio of the body (>= 1: overdamped)",
    ),
    k("retina.enabled", Bool, "retina particles"),
    k(
        "retina.particles",
        Range(0.0, 1e6),
        "number of retina particles",
    ),
    k(
        "retina.radius_mm",
        Range(0.0005, 2.0),
        "mean particle radius, mm",
    ),
    k(
        "retina.transmittance",
        Range(0.0, 1.0),
        "particle transmittance",
    ),
    k(
        "retina.extent_mm",
        Range(0.1, 10.0),
        "radius of the disc they are scattered over, mm",
    ),
    k("lids.enabled", Bool, "eyelids in the aperture and moving"),
    k(
        "lids.open_upper_mm",
        Range(-10.0, 10.0),
        "upper lid edge when open, mm above the pupil centre",
    ),
    k(
        "lids.open_lower_mm",
        Range(-10.0, 10.0),
        "lower lid edge when open, mm",
    ),
    k(
        "lids.closed_mm",
        Range(-10.0, 10.0),
        "where the closed lids meet, mm",
    ),
    k(
        "lids.blink_rate_per_min",
        Range(0.0, 120.0),
        "mean blink rate (Poisson), 1/min",
    ),
    k(
        "lids.blink_duration_s",
        Range(0.05, 2.0),
        "[min, max] closing-and-opening time of a blink, s",
    ),
    k(
        "lids.blink_close_share",
        Range(0.05, 0.95),
        "share of a blink spent closing",
    ),
    k(
        "lids.squint_rate_per_min",
        Range(0.0, 60.0),
        "mean squint rate (Poisson), 1/min",
    ),
    k(
        "lids.squint_hold_s",
        Range(0.05, 60.0),
        "[min, max] time a squint is held, s",
    ),
    k(
        "lids.squint_closure",
        Range(0.0, 1.0),
        "closure of a squint (0 open, 1 closed)",
    ),
    k(
        "lids.squint_ramp_s",
        Range(0.01, 5.0),
        "time into and out of a squint, s",
    ),
    k(
        "lids.flinch_threshold_decades",
        Range(0.1, 12.0),
        "luminance jump between frames that makes a flinch, decades",
    ),
    k(
        "lids.flinch_closure",
        Range(0.0, 1.0),
        "closure at a flinch's peak; 0 = no flinches",
    ),
    k(
        "lids.flinch_duration_s",
        Range(0.05, 5.0),
        "duration of a flinch, s",
    ),
    k("lashes.enabled", Bool, "eyelashes"),
    k("lashes.upper", Range(0.0, 1e6), "lashes on the upper lid"),
    k("lashes.lower", Range(0.0, 1e6), "lashes on the lower lid"),
    k(
        "lashes.length_mm",
        Range(0.1, 20.0),
        "[min, max] visible lash length, mm",
    ),
    k("lashes.width_mm", Range(0.005, 1.0), "lash width, mm"),
    k(
        "lashes.curvature_per_mm",
        Range(-5.0, 5.0),
        "how fast a lash's direction turns along it, rad/mm",
    ),
    k(
        "lashes.spread_deg",
        Range(0.0, 90.0),
        "spread of lash directions around the vertical, degrees",
    ),
    k(
        "lashes.half_span_mm",
        Range(0.5, 15.0),
        "half-width of the lid margin carrying lashes, mm",
    ),
];

impl Config {
    /// Parses and validates a config from TOML text; `origin` names the file in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, Error> {
        let config: Config = toml::from_str(text).map_err(|e| {
            let (line, col) = e.span().map(|s| line_col(text, s.start)).unwrap_or((0, 0));
            let message = match e.span().and_then(|s| key_at(text, s.start)) {
                Some(key) => format!("{key}: {}", e.message().replace('\n', " ")),
                None => e.message().replace('\n', " "),
            };
            Error::ConfigSyntax {
                file: origin.to_string(),
                line,
                col,
                message,
            }
        })?;
        config.validate().map_err(|e| Error::Config {
            file: origin.to_string(),
            source: e,
        })?;
        Ok(config)
    }

    /// Loads and validates a config file.
    pub fn load(path: &Path) -> Result<Self, Error> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Read {
            path: path.to_path_buf(),
            source: e,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Checks every key against [`KEYS`] and the cross-key rules.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let value = toml::Value::try_from(self).map_err(|e| ConfigError {
            key: "run.seed".into(),
            value: format!("{}", self.run.seed),
            allowed: format!("a value TOML can hold ({e})"),
        })?;
        for spec in KEYS {
            let Some(v) = lookup(&value, spec.key) else {
                continue;
            };
            check_value(spec, v)?;
        }
        let bad = |key: &str, value: String, allowed: &str| {
            Err(ConfigError {
                key: key.into(),
                value,
                allowed: allowed.into(),
            })
        };
        // Ranges given as [min, max] must be ordered.
        let pairs = [
            ("lens.hf_band_hz", self.lens.hf_band_hz),
            ("lids.blink_duration_s", self.lids.blink_duration_s),
            ("lids.squint_hold_s", self.lids.squint_hold_s),
            ("lashes.length_mm", self.lashes.length_mm),
        ];
        for (key, [lo, hi]) in pairs {
            if lo > hi {
                return bad(key, format!("[{lo}, {hi}]"), "[min, max] with min <= max");
            }
        }
        if self.lens.hf_band_hz[0] <= self.lens.lf_cutoff_hz {
            return bad(
                "lens.hf_band_hz",
                format!("[{}, {}]", self.lens.hf_band_hz[0], self.lens.hf_band_hz[1]),
                "a band above lens.lf_cutoff_hz",
            );
        }
        if self.lids.open_lower_mm >= self.lids.open_upper_mm {
            return bad(
                "lids.open_lower_mm",
                format!("{}", self.lids.open_lower_mm),
                "a value below lids.open_upper_mm",
            );
        }
        if self.lids.closed_mm > self.lids.open_upper_mm
            || self.lids.closed_mm < self.lids.open_lower_mm
        {
            return bad(
                "lids.closed_mm",
                format!("{}", self.lids.closed_mm),
                "a value between lids.open_lower_mm and lids.open_upper_mm",
            );
        }
        if self.vitreous.radius_body_mm >= self.vitreous.centre_depth_mm {
            return bad(
                "vitreous.radius_body_mm",
                format!("{}", self.vitreous.radius_body_mm),
                "a radius below vitreous.centre_depth_mm (the body lies behind the pupil)",
            );
        }
        if self.vitreous.centre_depth_mm + self.vitreous.radius_body_mm
            >= self.eye.pupil_retina_mm + 3.0
        {
            return bad(
                "vitreous.centre_depth_mm",
                format!("{}", self.vitreous.centre_depth_mm),
                "a body that ends at most 3 mm behind eye.pupil_retina_mm",
            );
        }
        let mut last = 0.0;
        for (i, step) in self.adaptation.steps.iter().enumerate() {
            let key = format!("adaptation.steps[{i}].time_s");
            if !step.time_s.is_finite() || step.time_s < last {
                return bad(
                    &key,
                    format!("{}", step.time_s),
                    "finite seconds >= 0, in time order",
                );
            }
            last = step.time_s;
            let key = format!("adaptation.steps[{i}].luminance_cd_m2");
            let l = step.luminance_cd_m2;
            if !(l.is_finite() && (1e-6..=1e9).contains(&l)) {
                return bad(&key, format!("{l}"), "1e-6..=1e9 (cd/m²)");
            }
        }
        Ok(())
    }

    /// The complete default config as commented TOML: every key, its unit and range, its default.
    pub fn default_toml() -> String {
        let value =
            toml::Value::try_from(Config::default()).expect("the default config serialises");
        let mut out = String::from(
            "# eyeglare configuration: every key, its unit and allowed range, and its default value.\n\
             # All keys are optional. Keys marked (unset) are commented out: remove the '#' to set them.\n",
        );
        let mut section = "";
        for spec in KEYS {
            let (table, name) = spec.key.split_once('.').expect("keys are dotted");
            if table != section {
                let _ = write!(out, "\n[{table}]\n");
                section = table;
            }
            let allowed = describe(spec.allowed);
            match lookup(&value, spec.key) {
                Some(v) => {
                    let _ = writeln!(out, "# {} ({allowed})", spec.doc);
                    let _ = writeln!(out, "{name} = {}", render(v));
                }
                None => {
                    let _ = writeln!(out, "# {} ({allowed}) (unset)", spec.doc);
                    let _ = writeln!(out, "# {name} = {}", spec.example.unwrap_or(""));
                }
            }
        }
        out
    }
}

fn render(v: &toml::Value) -> String {
    match v {
        toml::Value::Array(a) if a.is_empty() => "[]".into(),
        other => other.to_string(),
    }
}

fn describe(allowed: Allowed) -> String {
    match allowed {
        Range(lo, hi) if hi > 1e18 => format!("{lo}..={}", "2^63-1"),
        Range(lo, hi) => format!("{lo}..={hi}"),
        Bool => "true or false".into(),
        Choice(c) => c
            .iter()
            .map(|s| format!("\"{s}\""))
            .collect::<Vec<_>>()
            .join(" or "),
        Table => "list of tables".into(),
    }
}

fn lookup<'a>(value: &'a toml::Value, key: &str) -> Option<&'a toml::Value> {
    key.split('.').try_fold(value, |v, part| v.get(part))
}

fn check_value(spec: &KeySpec, v: &toml::Value) -> Result<(), ConfigError> {
    let fail = |value: String| ConfigError {
        key: spec.key.to_string(),
        value,
        allowed: describe(spec.allowed),
    };
    match (spec.allowed, v) {
        (Range(lo, hi), toml::Value::Array(items)) => {
            for item in items {
                check_value(spec, item).map_err(|_| fail(v.to_string()))?;
            }
            let _ = (lo, hi);
            Ok(())
        }
        (Range(lo, hi), _) => {
            let x = match v {
                toml::Value::Float(f) => *f,
                toml::Value::Integer(i) => *i as f64,
                other => return Err(fail(other.to_string())),
            };
            if x.is_finite() && x >= lo && x <= hi {
                Ok(())
            } else {
                Err(fail(v.to_string()))
            }
        }
        _ => Ok(()),
    }
}

/// The dotted key whose line holds byte `offset`: `table.key` for a `key = value` line below a `[table]`
/// header, or `table` for the header line itself.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next().unwrap_or("").trim();
    let header = |l: &str| {
        l.strip_prefix('[')
            .and_then(|l| l.split(']').next())
            .map(|h| h.trim_matches('[').trim().to_string())
    };
    if line.starts_with('[') {
        return header(line);
    }
    let key = line.split('=').next()?.trim();
    if key.is_empty() || line == key {
        return None;
    }
    let table = text[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .and_then(header);
    Some(match table {
        Some(t) => format!("{t}.{key}"),
        None => key.to_string(),
    })
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_serialised_key_is_documented() {
        let value = toml::Value::try_from(Config::default()).unwrap();
        for (table, inner) in value.as_table().unwrap() {
            for key in inner.as_table().unwrap().keys() {
                let dotted = format!("{table}.{key}");
                assert!(
                    KEYS.iter().any(|s| s.key == dotted),
                    "{dotted} has no KeySpec"
                );
            }
        }
    }

    #[test]
    fn default_toml_parses_back_to_the_default() {
        let text = Config::default_toml();
        let parsed = Config::from_toml_str(&text, "default").unwrap();
        assert_eq!(parsed, Config::default());
    }

    #[test]
    fn default_is_valid() {
        Config::default().validate().unwrap();
    }
}
