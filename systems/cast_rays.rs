//! Reads `SimClock`, `EyeGeometry`, `Pupil` and the scene in `RenderTarget`; writes `RenderTarget::image`
//! (the frame in HDR, cd/m²) and, in eye mode, `AdaptationInput` (the frame's log-average luminance).
//!
//! In eye mode the camera is the simulated eye: its aperture is the pupil's current diameter, its camera
//! constant the pupil–retina distance, and the image's log-average luminance becomes the adaptation input,
//! closing the loop scene → pupil → aperture and depth of field (with one frame of latency: the pupil of
//! frame k+1 sees the luminance of frame k). A frame whose view equals the last one reuses its image.

use bevy_ecs::prelude::*;

use crate::camera::CameraView;
use crate::components::Pupil;
use crate::params::EyeGeometry;
use crate::render::RenderTarget;
use crate::resources::{AdaptationInput, SimClock};

/// Renders this frame's view of the scene.
pub fn cast_rays(
    clock: Res<SimClock>,
    geometry: Res<EyeGeometry>,
    mut target: ResMut<RenderTarget>,
    mut input: ResMut<AdaptationInput>,
    pupils: Query<&Pupil>,
) {
    let camera = &target.renderer.scene.camera;
    let eye_mode = camera.eye_mode;
    let (aperture, constant) = if eye_mode {
        let pupil_mm = pupils.iter().next().map_or(0.0, |p| p.diameter_mm) as f32;
        (Some(pupil_mm), Some(geometry.pupil_retina_mm as f32))
    } else {
        (None, None)
    };
    let view = CameraView::at(camera, clock.time_s, aperture, constant);
    if target.view != Some(view) {
        let RenderTarget {
            renderer,
            image,
            seed,
            ..
        } = &mut *target;
        renderer.render(&view, *seed, clock.frame, image);
        target.view = Some(view);
        target.renders += 1;
    }
    if eye_mode {
        input.luminance_cd_m2 = target.image.log_average_luminance();
    }
}
