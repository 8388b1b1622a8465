//! The glare stage: each frame's RGB PSF resampled to the image's angular grid and convolved with the
//! rendered frame ([`convolve`], [`composite`]), the wide part on coarser levels ([`wide`]), then tone
//! mapped for display ([`tonemap`]).

pub mod blocks;
pub mod composite;
pub mod convolve;
pub mod tonemap;
pub mod wide;
