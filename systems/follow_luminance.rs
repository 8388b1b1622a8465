//! Reads `SimClock` and `LuminanceSchedule`; writes `AdaptationInput` (the field luminance this frame).

use bevy_ecs::prelude::*;

use crate::eye::resources::{AdaptationInput, SimClock};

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
