//! Reads `SimClock`, `AdaptationInput` and `PupilParams`; writes `Pupil` (adaptation, mean and current
//! diameter).
//!
//! The model is [`crate::dynamics::pupil`]; this system applies it to every pupil.

use bevy_ecs::prelude::*;

use crate::dynamics::pupil;
use crate::eye::components::Pupil;
use crate::eye::params::PupilParams;
use crate::eye::resources::{AdaptationInput, SimClock};

/// Steps the pupil's adaptation and diameter to the clock's time.
pub fn step_pupil(
    clock: Res<SimClock>,
    input: Res<AdaptationInput>,
    mut pupils: Query<(&mut Pupil, &PupilParams)>,
) {
    for (mut pupil, params) in &mut pupils {
        pupil::step(&mut pupil, params, input.luminance_cd_m2, clock.step_s);
    }
}
