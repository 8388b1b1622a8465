//! ECS resources shared by the systems: the clock, the adaptation input, the seeded random streams and the
//! per-frame state record.

use bevy_ecs::prelude::*;
use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;

use crate::util::noise::splitmix64;

/// The fixed-step clock. Frame k is at time k·dt; frame 0 is the initial state (no step taken).
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct SimClock {
    /// Index of the current frame, 0-based.
    pub frame: u64,
    /// Time of the current frame in s (frame · dt).
    pub time_s: f64,
    /// Fixed frame interval in s (1/fps).
    pub dt_s: f64,
    /// Seconds this frame's step covers: 0 on frame 0, `dt_s` after.
    pub step_s: f64,
    /// Integrator substeps per frame, >= 1.
    pub substeps: u32,
    /// Whether the schedule has run at least once (frame 0 done).
    pub started: bool,
}

impl SimClock {
    /// A clock at frame 0 for the given frame rate and substeps (0 = auto: substeps of at most 2 ms).
    pub fn new(fps: f64, substeps: u32) -> Self {
        let dt_s = 1.0 / fps;
        let substeps = if substeps == 0 {
            (dt_s / 0.002).ceil().max(1.0) as u32
        } else {
            substeps
        };
        Self {
            frame: 0,
            time_s: 0.0,
            dt_s,
            step_s: 0.0,
            substeps,
            started: false,
        }
    }

    /// Length of one integrator substep in s.
    pub fn substep_s(&self) -> f64 {
        self.step_s / f64::from(self.substeps)
    }
}

/// The field luminance the eye sees now (the adaptation input), in cd/m².
///
/// The dynamics read it; a driver (config steps, or the camera's frame luminance) writes it.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct AdaptationInput {
    /// Field luminance this frame, cd/m², > 0.
    pub luminance_cd_m2: f64,
    /// Field luminance the previous frame, cd/m² (for flinch detection).
    pub previous_cd_m2: f64,
}

impl AdaptationInput {
    /// An input that has been steady at `luminance_cd_m2`.
    pub fn steady(luminance_cd_m2: f64) -> Self {
        Self {
            luminance_cd_m2,
            previous_cd_m2: luminance_cd_m2,
        }
    }
}

/// The parts of the eye that own a random stream.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stream {
    /// Hippus noise seed.
    Pupil,
    /// Lens fibres (placement).
    LensFibres,
    /// Lens particles (placement).
    LensParticles,
    /// Accommodation fluctuation (frequency, phase, slow-noise seed).
    Accommodation,
    /// Cornea particles (placement).
    Cornea,
    /// Vitreous particles (placement).
    VitreousParticles,
    /// Saccade timing and impulses.
    Saccades,
    /// Retina particles (placement).
    Retina,
    /// Blink, squint and flinch timing.
    Lids,
    /// Eyelash placement.
    Lashes,
}

impl Stream {
    /// A fixed tag per stream: streams stay put when others are added.
    fn tag(self) -> u64 {
        match self {
            Stream::Pupil => 1,
            Stream::LensFibres => 2,
            Stream::LensParticles => 3,
            Stream::Accommodation => 4,
            Stream::Cornea => 5,
            Stream::VitreousParticles => 6,
            Stream::Saccades => 7,
            Stream::Retina => 8,
            Stream::Lids => 9,
            Stream::Lashes => 10,
        }
    }

    /// The 64-bit seed of this stream for a run seed.
    pub fn seed(self, run_seed: u64) -> u64 {
        let mut s = run_seed ^ self.tag().wrapping_mul(0x9E37_79B9_7F4A_7C15);
        splitmix64(&mut s)
    }

    /// A fresh generator for this stream (Xoshiro256++: a fixed, portable algorithm).
    pub fn rng(self, run_seed: u64) -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(self.seed(run_seed))
    }
}

/// The random streams that the dynamics draw from as they run (placement streams are used once at spawn).
#[derive(Resource, Clone, Debug)]
pub struct EyeRng {
    /// Saccade timing and impulses.
    pub saccades: Xoshiro256PlusPlus,
    /// Blink, squint and flinch timing.
    pub lids: Xoshiro256PlusPlus,
}

impl EyeRng {
    /// The dynamic streams for a run seed.
    pub fn new(run_seed: u64) -> Self {
        Self {
            saccades: Stream::Saccades.rng(run_seed),
            lids: Stream::Lids.rng(run_seed),
        }
    }
}

/// The scheduled lid events (a resource: both lids share one controller).
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct LidSchedule {
    /// Time of the next spontaneous blink in s.
    pub next_blink_s: f64,
    /// Time of the next squint in s.
    pub next_squint_s: f64,
    /// Current shared action.
    pub action: LidAction,
    /// Blinks started so far.
    pub blinks: u64,
    /// Squints started so far.
    pub squints: u64,
    /// Flinches started so far.
    pub flinches: u64,
}

pub use crate::eye::components::LidAction;

/// The state of the current frame, written at the end of each frame (one row of `state.csv`).
#[derive(Resource, Clone, Debug, PartialEq, Default)]
pub struct FrameState {
    /// Frame index.
    pub frame: u64,
    /// Time in s.
    pub time_s: f64,
    /// Pupil diameter in mm.
    pub pupil_mm: f64,
    /// Mean pupil diameter in mm.
    pub pupil_mean_mm: f64,
    /// Field luminance input in cd/m².
    pub input_cd_m2: f64,
    /// Adapted luminance in cd/m².
    pub adaptation_cd_m2: f64,
    /// Upper lid edge in mm.
    pub upper_lid_mm: f64,
    /// Lower lid edge in mm.
    pub lower_lid_mm: f64,
    /// Lid closure 0..=1.
    pub closure: f64,
    /// Lid action name.
    pub lid_action: &'static str,
    /// Total defocus (refractive error + accommodation response) in diopters.
    pub defocus_d: f64,
    /// Vitreous angles (tilt x, tilt y, roll) in degrees.
    pub vitreous_deg: [f64; 3],
}

/// Warnings raised while running, printed once by the command line (e.g. phase aliasing).
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct Warnings {
    /// One-line messages, in order.
    pub messages: Vec<String>,
    /// Whether the defocus phase-aliasing warning has been raised.
    pub phase_aliasing: bool,
}

/// A piecewise-constant field luminance over time, from the config's `[adaptation]` table.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct LuminanceSchedule {
    /// Luminance before the first step, cd/m².
    pub initial_cd_m2: f64,
    /// (time in s, luminance in cd/m²) in time order.
    pub steps: Vec<(f64, f64)>,
}

impl LuminanceSchedule {
    /// The field luminance at time `t_s`, cd/m².
    pub fn at(&self, t_s: f64) -> f64 {
        self.steps
            .iter()
            .take_while(|(t, _)| *t <= t_s)
            .last()
            .map_or(self.initial_cd_m2, |s| s.1)
    }
}
