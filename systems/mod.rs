//! The ECS systems, one per file, named verb_object. Each file opens with what it reads and writes; the
//! models they apply are plain functions in the stage folders (`dynamics/`, `aperture/`, `psf/`,
//! `spectral/`, `camera/`, `glare/`). They are ordered once, in [`crate::schedule::build_schedule`];
//! below they are grouped by [`crate::schedule::Stage`], in schedule order.

// Stage::Dynamics, in this order:
// the clock and this frame's field luminance,
pub mod tick_clock;

pub mod follow_luminance;

// the pupil (adaptation and hippus),
pub mod step_pupil;

// the lids and the lashes on them,
pub mod move_eyelids;

pub mod attach_eyelashes;

// the lens's spring grid and the particles riding it,
pub mod step_lens_springs;

pub mod move_lens_particles;

// the vitreous body and its particles.
pub mod drift_vitreous;

// Stage::Aperture: the static parts once, then every frame's aperture and field.
pub mod draw_static_parts;

pub mod rasterise_aperture;

// Stage::Psf: the monochromatic PSF, then its spectral RGB.
pub mod compute_psf;

pub mod integrate_spectrum;

// the wide part: the CIE fill once (frame 0, also when skipped), then every frame's structures.
pub mod sum_wide_scatter;

// Stage::Camera: the frame ray cast, then (eye mode) the field probe that drives the pupil.
pub mod cast_rays;

pub mod probe_field;

// Stage::Composite: the frame convolved with this frame's PSF.
pub mod convolve_glare;

// Stage::Export: the frame's state record.
pub mod record_state;

pub use attach_eyelashes::attach_eyelashes;
pub use cast_rays::cast_rays;
pub use compute_psf::compute_psf;
pub use convolve_glare::convolve_glare;
pub use draw_static_parts::draw_static_parts;
pub use drift_vitreous::drift_vitreous;
pub use follow_luminance::follow_luminance;
pub use integrate_spectrum::integrate_spectrum;
pub use move_eyelids::move_eyelids;
pub use move_lens_particles::move_lens_particles;
pub use probe_field::probe_field;
pub use rasterise_aperture::rasterise_aperture;
pub use record_state::record_state;
pub use step_lens_springs::step_lens_springs;
pub use step_pupil::step_pupil;
pub use sum_wide_scatter::{make_wide_fill, sum_wide_scatter};
pub use tick_clock::tick_clock;
