//! Reads `SimClock`, `AdaptationInput` and `LidParams`; writes `LidSchedule`, `EyeRng` (lid stream) and
//! each `Eyelid` (edge, velocity, closure, action).
//!
//! The model is [`crate::dynamics::lids`]; this system applies it to both lids.

use bevy_ecs::prelude::*;

use crate::dynamics::lids::{advance, edge_mm};
use crate::eye::components::Eyelid;
use crate::eye::params::LidParams;
use crate::eye::resources::{AdaptationInput, EyeRng, LidSchedule, SimClock};

/// Starts due events, advances the current action and moves both lids to this frame's closure.
pub fn move_eyelids(
    clock: Res<SimClock>,
    input: Res<AdaptationInput>,
    params: Res<LidParams>,
    mut schedule: ResMut<LidSchedule>,
    mut rng: ResMut<EyeRng>,
    mut lids: Query<&mut Eyelid>,
) {
    let cfg = &params.lids;
    let t = clock.time_s;
    let closure = advance(
        &mut schedule,
        &mut rng.lids,
        cfg,
        t,
        clock.step_s,
        input.luminance_cd_m2,
        input.previous_cd_m2,
    );
    for mut lid in &mut lids {
        let edge = edge_mm(lid.side, closure, cfg);
        lid.velocity_mm_s = if clock.step_s > 0.0 {
            (edge - lid.edge_mm) / clock.step_s
        } else {
            0.0
        };
        lid.edge_mm = edge;
        lid.closure = closure;
        lid.action = schedule.action;
    }
}
