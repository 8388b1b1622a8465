//! Reads `SimClock` and `LensParams`; writes `LensGrid` (node displacements and velocities) and
//! `Accommodation` (drive and defocus).
//!
//! The model is [`crate::dynamics::lens`]; this system applies it to every lens.

use bevy_ecs::prelude::*;

use crate::dynamics::lens;
use crate::eye::components::{Accommodation, LensGrid};
use crate::eye::params::LensParams;
use crate::eye::resources::SimClock;

/// Steps the lens grid over this frame and exports the accommodation defocus.
pub fn step_lens_springs(
    clock: Res<SimClock>,
    mut lenses: Query<(&mut LensGrid, &mut Accommodation, &LensParams)>,
) {
    for (mut grid, mut acc, params) in &mut lenses {
        lens::step(
            &mut grid,
            &mut acc,
            params,
            !clock.started || clock.frame == 0,
            clock.time_s,
            clock.step_s,
            clock.substeps,
        );
    }
}
