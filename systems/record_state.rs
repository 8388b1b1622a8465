//! Reads `SimClock`, `AdaptationInput`, `EyeGeometry`, `Pupil`, `Eyelid`, `Accommodation` and
//! `VitreousBody`; writes `FrameState` (this frame's row of `state.csv`).

use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemParam;

use crate::eye::components::{Accommodation, Eyelid, LidSide, Pupil, VitreousBody};
use crate::eye::params::{EyeGeometry, LidParams};
use crate::eye::resources::{AdaptationInput, FrameState, SimClock};

/// The parts whose state a frame records: the one pupil, lens and vitreous body (none when the part is
/// off), and the lids.
#[derive(SystemParam)]
pub struct RecordedParts<'w, 's> {
    pupil: Option<Single<'w, 's, &'static Pupil>>,
    accommodation: Option<Single<'w, 's, &'static Accommodation>>,
    body: Option<Single<'w, 's, &'static VitreousBody>>,
    lids: Query<'w, 's, &'static Eyelid>,
}

/// Gathers the eye's state into `FrameState`. Absent parts read as at rest (open lids from the config).
pub fn record_state(
    clock: Res<SimClock>,
    input: Res<AdaptationInput>,
    geometry: Res<EyeGeometry>,
    lid_params: Option<Res<LidParams>>,
    parts: RecordedParts,
    mut state: ResMut<FrameState>,
) {
    let RecordedParts {
        pupil,
        accommodation,
        body,
        lids,
    } = parts;
    state.frame = clock.frame;
    state.time_s = clock.time_s;
    state.input_cd_m2 = input.luminance_cd_m2;
    if let Some(pupil) = pupil {
        state.pupil_mm = pupil.diameter_mm;
        state.pupil_mean_mm = pupil.mean_diameter_mm;
        state.adaptation_cd_m2 = 10f64.powf(pupil.adapted_log10_cd_m2);
    }
    let edge = |side: LidSide| lids.iter().find(|l| l.side == side);
    let open = lid_params
        .map(|p| (p.lids.open_upper_mm, p.lids.open_lower_mm))
        .unwrap_or((f64::NAN, f64::NAN));
    state.upper_lid_mm = edge(LidSide::Upper).map_or(open.0, |l| l.edge_mm);
    state.lower_lid_mm = edge(LidSide::Lower).map_or(open.1, |l| l.edge_mm);
    state.closure = edge(LidSide::Upper).map_or(0.0, |l| l.closure);
    state.lid_action = edge(LidSide::Upper).map_or("none", |l| l.action.name());
    let accommodation = accommodation.map_or(0.0, |a| a.defocus_d);
    state.defocus_d = geometry.refractive_error_d + accommodation;
    let angles = body.map_or(glam::DVec3::ZERO, |b| b.angles_rad);
    state.vitreous_deg = [
        angles.x.to_degrees(),
        angles.y.to_degrees(),
        angles.z.to_degrees(),
    ];
}
