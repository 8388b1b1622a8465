//! Runs of many frames and the files they leave: the frame loops of `psf`, `render` and `apply`
//! ([`series`]), the per-frame state log ([`state`]) and its plot ([`plot`]), and the memory estimate
//! checked before anything large is allocated ([`memory`]).

pub mod memory;
pub mod plot;
pub mod series;
pub mod state;
