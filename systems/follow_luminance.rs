//! Reads `SimClock` and `LuminanceSchedule`; writes `AdaptationInput` (the field luminance this frame).

use bevy_ecs::prelude::*;

use crate::eye::resources::{AdaptationInput, LuminanceSchedule, SimClock};

/// Remembers last frame's input and, when a schedule drives the eye, sets this frame's luminance.
/// Without a schedule (the camera drives the eye) the input is left to whoever writes it.
pub fn follow_luminance(
    clock: Res<SimClock>,
    schedule: Option<Res<LuminanceSchedule>>,
    mut input: ResMut<AdaptationInput>,
) {
    input.previous_cd_m2 = input.luminance_cd_m2;
    if let Some(schedule) = schedule {
        input.luminance_cd_m2 = schedule.at(clock.time_s);
    }
}
