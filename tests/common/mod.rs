//! Shared helpers for the integration tests.
#![allow(dead_code)]

use bevy_ecs::prelude::*;
use eyeglare::resources::{AdaptationInput, FrameState, SimClock};
use eyeglare::systems::tick_clock;

/// A bare world with only a clock (at `fps`, `substeps`) and a steady adaptation input.
pub fn bare_world(fps: f64, substeps: u32, luminance_cd_m2: f64) -> World {
    let mut world = World::new();
    world.insert_resource(SimClock::new(fps, substeps));
    world.insert_resource(AdaptationInput::steady(luminance_cd_m2));
    world.insert_resource(FrameState::default());
    world
}

/// A schedule with the clock tick followed by the given systems, in order.
pub fn schedule_with<M>(
    systems: impl IntoScheduleConfigs<bevy_ecs::system::ScheduleSystem, M>,
) -> Schedule {
    let mut schedule = Schedule::default();
    schedule.add_systems((tick_clock, systems).chain());
    schedule
}

/// Mean and standard deviation.
pub fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// One-sided power spectrum by a naive DFT of the mean-removed series at sample rate `fs_hz`:
/// (frequency in Hz, power) for bins 1..n/2.
pub fn power_spectrum(xs: &[f64], fs_hz: f64, max_hz: f64) -> Vec<(f64, f64)> {
    let n = xs.len();
    let (mean, _) = mean_sd(xs);
    let mut out = Vec::new();
    for k in 1..n / 2 {
        let f = k as f64 * fs_hz / n as f64;
        if f > max_hz {
            break;
        }
        let (mut re, mut im) = (0.0, 0.0);
        for (i, x) in xs.iter().enumerate() {
            let phase = std::f64::consts::TAU * ((k * i) % n) as f64 / n as f64;
            re += (x - mean) * phase.cos();
            im -= (x - mean) * phase.sin();
        }
        out.push((f, re * re + im * im));
    }
    out
}
