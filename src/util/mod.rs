//! Plumbing shared by every stage, with no knowledge of the eye: lane-fixed sums whose result does not
//! depend on the thread count ([`sums`]), and seedable, seekable noise ([`noise`]).

pub mod noise;
pub mod sums;
