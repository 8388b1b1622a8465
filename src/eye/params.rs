//! Per-part parameters as ECS components and resources, made once from the config at spawn.
//!
//! Systems read these instead of the whole config, so each system's signature shows what it uses.

use bevy_ecs::prelude::*;

use crate::config::{LensConfig, LidsConfig, PupilConfig, VitreousConfig};
use crate::util::noise::SparseNoise;

/// Parameters of the pupil (on the pupil entity).
#[derive(Component, Clone, Debug, PartialEq)]
pub struct PupilParams {
    /// The `[pupil]` table.
    pub pupil: PupilConfig,
    /// Adaptation time constant towards a brighter field, s.
    pub constrict_time_s: f64,
    /// Adaptation time constant towards a darker field, s.
    pub dilate_time_s: f64,
    /// Latency of the light reflex, s.
    pub latency_s: f64,
    /// The 3-octave hippus noise.
    pub noise: SparseNoise,
}

/// Parameters of the lens grid and its accommodation drive (on the lens-grid entity).
#[derive(Component, Clone, Debug, PartialEq)]
pub struct LensParams {
    /// The `[lens]` table.
    pub lens: LensConfig,
    /// The 1-octave noise of the slow accommodation component.
    pub slow_noise: SparseNoise,
}

/// Parameters of the vitreous body (on the vitreous-body entity).
#[derive(Component, Clone, Debug, PartialEq)]
pub struct VitreousParams {
    /// The `[vitreous]` table.
    pub vitreous: VitreousConfig,
    /// Pupil-to-retina distance in mm (for the projection onto the pupil plane).
    pub pupil_retina_mm: f64,
}

/// Parameters of the lids (a resource: both lids share one controller).
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct LidParams {
    /// The `[lids]` table.
    pub lids: LidsConfig,
}

/// Eye-wide optics constants (a resource).
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct EyeGeometry {
    /// Pupil-to-retina distance in mm.
    pub pupil_retina_mm: f64,
    /// Static refractive error in diopters.
    pub refractive_error_d: f64,
}
