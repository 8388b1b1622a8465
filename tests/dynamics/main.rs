//! The dynamics stage: the pupil, the lens's spring grid and particles, the vitreous body and the lids,
//! each system in a bare world against analytic answers and the published statistics.

#[path = "../common/mod.rs"]
mod common;

mod lens;
mod pupil;
mod vitreous_and_lids;
