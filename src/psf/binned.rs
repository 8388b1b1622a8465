//! The glare stage's near kernel as a resource: this frame's colour PSF binned onto an image's pixel
//! grid by `integrate_spectrum` (the maths is [`crate::spectral::binned`]), and the switch that leaves
//! the N × N colour PSF out where only the kernel reads it.

use bevy_ecs::prelude::*;

use crate::config::Chromatic;
use crate::psf::{Optics, Psf};
use crate::spectral::binned::BinnedChromatic;

/// Turns off `Psf::rgb` where the world's [`BinnedPsf`] is all that reads the colour PSF (see
/// [`Optics::rgb_wanted`]).
pub fn binned_kernel_only(world: &mut World) {
    world.resource_mut::<Optics>().rgb_wanted = false;
}

/// This frame's colour PSF binned onto an image's pixel grid (a resource; see
/// [`crate::spectral::binned`]): the glare stage's near kernel, made by `integrate_spectrum` from the
/// bands' PSFs in the scaled mode. The stage that inserts it reads it instead of resampling `Psf::rgb`.
#[derive(Resource, Clone, Debug)]
pub struct BinnedPsf {
    /// The integrator for the kernel's grid.
    pub integrator: BinnedChromatic,
    /// The kernel's linear Rec. 709 planes, (2r + 1)² each, row-major, centred; its luminance sums to
    /// 1 (all zero for a closed eye).
    pub rgb: [Vec<f32>; 3],
}

impl BinnedPsf {
    /// Whether the glare stage bins a kernel of side `k` in this world (with optics): in the scaled mode
    /// (the exact mode's per-wavelength transforms are resampled from `Psf::rgb` instead), where binning
    /// costs less than the N × N colour PSF's resampling ([`crate::spectral::binned::binning_pays`]:
    /// kernels up to about 200 pixels across at 512²).
    pub fn bins(world: &World, k: usize) -> bool {
        let optics = world.resource::<Optics>();
        let n = world.resource::<Psf>().n;
        optics.chromatic == Chromatic::Scaled
            && !optics.mono_only
            && crate::spectral::binned::binning_pays(n, k, optics.samples.len())
    }

    /// Inserts the binned PSF for kernels of half-width `r` at `q` image pixels per reference PSF
    /// sample into a world with optics where the glare stage bins such kernels ([`BinnedPsf::bins`]);
    /// returns whether it did.
    pub fn insert(world: &mut World, q: f64, r: usize) -> bool {
        let bins = Self::bins(world, 2 * r + 1);
        if bins {
            Self::insert_unchecked(world, q, r);
        }
        bins
    }

    /// Inserts the binned PSF for kernels of half-width `r` at `q` image pixels per reference PSF
    /// sample, whatever [`BinnedPsf::bins`] says (`eyeglare kernel` asks it for the composite's wider
    /// square and bins its own).
    pub fn insert_unchecked(world: &mut World, q: f64, r: usize) {
        let optics = world.resource::<Optics>();
        let n = world.resource::<Psf>().n;
        let integrator = BinnedChromatic::new(
            n,
            q,
            r,
            optics.reference_nm,
            &optics.samples,
            optics.xyz_to_rgb,
        );
        let k = integrator.side();
        world.insert_resource(Self {
            integrator,
            rgb: [vec![0.0; k * k], vec![0.0; k * k], vec![0.0; k * k]],
        });
    }
}
