//! The glare stage: each frame's RGB PSF resampled to the image's angular grid and convolved with the
//! rendered frame ([`convolve`], [`composite`]), then tone mapped for display ([`tonemap`]).

pub mod composite;
pub mod convolve;
pub mod tonemap;
