//! Plumbing shared by every stage, with no knowledge of the eye: the frame type ([`image`]), luminance
//! and sRGB ([`colour`]), lane-fixed sums whose result does not
//! depend on the thread count ([`sums`]), seedable, seekable noise ([`noise`]) and the natural order of file
//! names ([`natural`]).

pub mod colour;
pub mod image;
pub mod natural;
pub mod noise;
pub mod sums;
