//! Reads and writes `SimClock`: advances the fixed-step clock by one frame (frame 0 takes no step).

use bevy_ecs::prelude::*;

use crate::eye::resources::SimClock;

/// Advances the clock: the first run is frame 0 at t = 0 with `step_s = 0`; each later run adds `dt_s`.
pub fn tick_clock(mut clock: ResMut<SimClock>) {
    if clock.started {
        clock.frame += 1;
        clock.step_s = clock.dt_s;
    } else {
        clock.started = true;
        clock.step_s = 0.0;
    }
    // Time from the frame index, not by summing dt, so frame k is at exactly k·dt.
    clock.time_s = clock.frame as f64 * clock.dt_s;
}
