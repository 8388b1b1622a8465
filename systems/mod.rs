//! The ECS systems, one per file, named verb_object. Each file opens with what it reads and writes.
//! They are ordered once, in [`crate::schedule::build_schedule`].

pub mod attach_eyelashes;
pub mod cast_rays;
pub mod compute_psf;
pub mod convolve_glare;
pub mod draw_static_parts;
pub mod drift_vitreous;
pub mod follow_luminance;
pub mod integrate_spectrum;
pub mod move_eyelids;
pub mod move_lens_particles;
pub mod probe_field;
pub mod rasterise_aperture;
pub mod record_state;
pub mod step_lens_springs;
pub mod step_pupil;
pub mod tick_clock;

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
pub use tick_clock::tick_clock;
