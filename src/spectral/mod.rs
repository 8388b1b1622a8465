//! From one monochromatic PSF to the colour PSF: the light's spectrum and the CIE 1931 observer binned over
//! the wavelengths ([`spectrum`]), and the per-wavelength rescaling integrated into linear RGB
//! ([`chromatic`]).

pub mod chromatic;
pub mod spectrum;
