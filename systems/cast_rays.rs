//! Reads `SimClock`, `EyeGeometry`, `Pupil` and the scene in `RenderTarget`; writes `SourceFrame` (the
//! frame in HDR, cd/m², with a margin around it for glare from lights just outside).
//!
//! In eye mode the camera is the simulated eye: its aperture is the pupil's current diameter and its
//! camera constant the pupil–retina distance (see `probe_field` for the luminance loop). A frame whose view
//! equals the last one reuses its image.

use bevy_ecs::prelude::*;

use crate::camera::render::RenderTarget;
use crate::camera::view::CameraView;
use crate::eye::components::Pupil;
use crate::eye::params::EyeGeometry;
use crate::eye::resources::SimClock;
use crate::glare::composite::SourceFrame;

/// The camera view of this frame (eye mode: the pupil is the aperture), without margin.
pub fn frame_view(
    target: &RenderTarget,
    clock: &SimClock,
    geometry: &EyeGeometry,
    pupil_mm: f64,
) -> CameraView {
    let camera = &target.renderer.scene().camera;
    let (aperture, constant) = if camera.eye_mode {
        (Some(pupil_mm as f32), Some(geometry.pupil_retina_mm as f32))
    } else {
        (None, None)
    };
    CameraView::at(camera, clock.time_s, aperture, constant)
}

/// Renders this frame's view of the scene with its margin.
pub fn cast_rays(
    clock: Res<SimClock>,
    geometry: Res<EyeGeometry>,
    mut target: ResMut<RenderTarget>,
    mut source: ResMut<SourceFrame>,
    pupil: Option<Single<&Pupil>>,
) {
    let pupil_mm = pupil.map_or(0.0, |p| p.diameter_mm);
    let view = frame_view(&target, &clock, &geometry, pupil_mm).with_margin(target.margin);
    if target.view != Some(view) {
        target
            .renderer
            .render(&view, target.seed, clock.frame, &mut source.image);
        source.margin = target.margin as usize;
        target.view = Some(view);
        target.renders += 1;
    }
}
