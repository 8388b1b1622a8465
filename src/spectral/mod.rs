//! From one monochromatic PSF to the colour PSF: the light's spectrum and the CIE 1931 observer binned over
//! the wavelengths ([`spectrum`]), and the per-wavelength rescaling integrated into linear RGB
//! ([`chromatic`]): its index tables ([`maps`]), its row loops written once ([`rows`]) with SIMD gathers
//! ([`simd`]) in the build [`backend`] picks once per plan, and the naive oracle ([`naive`]); the eye's longitudinal chromatic aberration and the
//! wavelength bands that are transformed once each ([`lca`]); and the colour PSF binned straight onto an
//! image's pixel grid, the glare stage's near kernel ([`binned`]).

pub mod backend;
pub mod binned;
pub mod chromatic;
pub mod lca;
pub mod maps;
pub mod naive;
pub mod rows;
#[cfg(target_arch = "x86_64")]
pub mod simd;
pub mod spectrum;
