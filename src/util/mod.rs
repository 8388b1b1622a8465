//! Plumbing shared by every stage, with no knowledge of the eye: the frame type ([`image`]), luminance
//! and sRGB ([`colour`]), lane-fixed sums whose result does not
//! depend on the thread count ([`sums`]), and seedable, seekable noise ([`noise`]).

pub mod colour;
pub mod image;
pub mod noise;
pub mod sums;
