//! The ECS systems, one per file, named verb_object. Each file opens with what it reads and writes.
//! They are ordered once, in [`crate::schedule::build_schedule`].

pub mod attach_eyelashes;
pub mod drift_vitreous;
pub mod follow_luminance;
pub mod move_eyelids;
pub mod move_lens_particles;
pub mod record_state;
pub mod step_lens_springs;
pub mod step_pupil;
pub mod tick_clock;

pub use attach_eyelashes::attach_eyelashes;
pub use drift_vitreous::drift_vitreous;
pub use follow_luminance::{LuminanceSchedule, follow_luminance};
pub use move_eyelids::move_eyelids;
pub use move_lens_particles::move_lens_particles;
pub use record_state::record_state;
pub use step_lens_springs::step_lens_springs;
pub use step_pupil::step_pupil;
pub use tick_clock::tick_clock;
