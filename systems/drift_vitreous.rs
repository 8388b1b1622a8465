//! Reads `SimClock` and `VitreousParams`; writes `VitreousBody` (angles, saccade timer), `EyeRng` (saccade
//! stream) and each `VitreousParticle`'s projected centre and radius.
//!
//! The model is [`crate::dynamics::vitreous`]; this system applies it to the world.

use bevy_ecs::prelude::*;
use glam::DVec3;

use crate::dynamics::vitreous::{body_rotation, project_to_pupil, step_body};
use crate::eye::components::{VitreousBody, VitreousParticle};
use crate::eye::params::VitreousParams;
use crate::eye::resources::{EyeRng, SimClock};

/// Steps the vitreous body over this frame and re-projects its particles.
pub fn drift_vitreous(
    clock: Res<SimClock>,
    mut rng: ResMut<EyeRng>,
    body: Option<Single<(&mut VitreousBody, &VitreousParams)>>,
    mut particles: Query<&mut VitreousParticle>,
) {
    let Some(body) = body else {
        return;
    };
    let (mut body, params) = body.into_inner();
    let t0 = clock.time_s - clock.step_s;
    step_body(
        &mut body,
        params,
        &mut rng.saccades,
        t0,
        clock.step_s,
        clock.substeps,
    );
    // Project every particle through the body's current pose.
    let rotation = body_rotation(body.angles_rad);
    let centre = DVec3::new(0.0, 0.0, params.vitreous.centre_depth_mm);
    for mut particle in &mut particles {
        let world = centre + rotation * particle.body_mm;
        let (projected, magnification) = project_to_pupil(world, params.pupil_retina_mm);
        particle.centre_mm = projected;
        particle.projected_radius_mm = particle.radius_mm * magnification;
    }
}
