//! The eye's point spread function from its pupil-plane field (Fresnel / Fourier optics;
//! Goodman, *Introduction to Fourier Optics*, ch. 4–6; the DTU 02941 lecture "Glare and Fourier Optics",
//! Frisvad 2018).
//!
//! For an eye focused on a distant point, the retinal intensity is |F{P}|² with P = t·exp(iπ ΔD r²/λ)
//! (the quadratic phase of the lens cancels the focusing term and leaves the defocus ΔD; Ritschel et al.
//! 2009 Eq. 5 with the eye's own focus). Sampled on an N × N grid of width L, the PSF has samples every
//! λ/L radians, a window of N λ/L radians, and its DC (the optical axis) at sample (N/2, N/2).
//!
//! Normalisation: every mono PSF sums to 1 (Σ F = 1; a fully closed eye gives an all-zero PSF), so the PSF
//! is a pure redistribution of light; the light let in is recorded separately as the transmitted power
//! Σ t² Δ² (mm²), so the hippus can also pulse brightness. The colour PSF's Y plane sums to 1.

pub mod airy;
pub mod binned;
pub mod czt;
pub mod fft2;
pub mod gsf;
pub mod radial;
pub mod scatterers;
pub mod veil;
pub mod wide;
pub mod wide_maps;

use bevy_ecs::prelude::*;
use glam::DMat3;
use rayon::prelude::*;
use rustfft::num_complex::Complex32;

use crate::aperture::ApertureGrid;
use crate::config::{Chromatic, Config, ImageMode};
use crate::error::Error;
use crate::psf::czt::ScaledDft;
use crate::psf::fft2::Fft2;
use crate::psf::gsf::Gsf;
use crate::psf::scatterers::{RadiusBins, Scatterer, SortedDiscs};
use crate::psf::wide::{Fill, Halo, WideFrame, WideModel};
use crate::spectral::chromatic::ScaledChromatic;
use crate::spectral::lca::{Band, band_tolerances, chromatic_defocus_d};
use crate::spectral::spectrum::{
    SpectralSample, Spectrum, spectral_samples, wavelengths_nm, xyz_to_rgb,
};

/// The current frame's PSFs (a resource).
#[derive(Resource, Clone, Debug)]
pub struct Psf {
    /// Side N (same as the aperture grid).
    pub n: usize,
    /// Reference wavelength λ₀ of the mono PSF, nm.
    pub reference_nm: f64,
    /// Angular size of one sample, degrees: (λ₀/L)·180/π.
    pub degrees_per_pixel: f64,
    /// Monochromatic PSF at λ₀, N × N row-major, centred at (N/2, N/2), sums to 1; made every frame
    /// unless [`Optics::needs_mono`] says nothing reads it (then it keeps what it held).
    pub mono: Vec<f32>,
    /// Linear Rec. 709 RGB PSF, three N × N planes; its luminance sums to 1. Made every frame unless
    /// [`Optics::rgb_wanted`] is off and a [`binned::BinnedPsf`] takes the bands instead (then it keeps what it
    /// held).
    pub rgb: [Vec<f32>; 3],
    /// Transmitted power of the aperture this frame, mm².
    pub transmitted_mm2: f64,
    /// The pupil's area left open by the lids this frame, mm² (`ApertureGrid::open_mm2`).
    pub open_mm2: f64,
}

impl Psf {
    /// An empty PSF for a grid of side `n` and width `width_mm` at `reference_nm`.
    pub fn new(n: usize, width_mm: f64, reference_nm: f64) -> Self {
        Self {
            n,
            reference_nm,
            degrees_per_pixel: degrees_per_pixel(reference_nm, width_mm),
            mono: vec![0.0; n * n],
            rgb: [vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n * n]],
            transmitted_mm2: 0.0,
            open_mm2: 0.0,
        }
    }
}

/// Angular sample spacing in degrees for wavelength `nm` on an aperture `width_mm` wide: λ/L radians.
pub fn degrees_per_pixel(nm: f64, width_mm: f64) -> f64 {
    (nm * 1e-9 / (width_mm * 1e-3)).to_degrees()
}

/// Optics settings made once from the config (a resource).
#[derive(Resource, Clone, Debug)]
pub struct Optics {
    /// Reference wavelength λ₀, nm.
    pub reference_nm: f64,
    /// Scaled or exact chromatic PSF.
    pub chromatic: Chromatic,
    /// Spectral samples (wavelength, XYZ weight).
    pub samples: Vec<SpectralSample>,
    /// XYZ → linear RGB.
    pub xyz_to_rgb: DMat3,
    /// Non-physical rim-phase override, rad.
    pub rim_phase_rad: Option<f64>,
    /// How the user image combines.
    pub image_mode: ImageMode,
    /// The user aperture image resampled to the grid, if any.
    pub user_image: Option<Vec<f32>>,
    /// Skip the colour PSF (mono only).
    pub mono_only: bool,
    /// Compute `Psf::mono` every frame even where the colour PSF does not need it (default true). With
    /// the eye's chromatic aberration, or in the exact mode, the colour PSF transforms its own fields
    /// and `Psf::mono` is read by nothing in `render`, `apply`, `demo`, `kernel` or a colour `psf` run,
    /// so those turn it off: one N × N FFT less per frame (1.0 ms of a 512² glare frame at 2 threads).
    /// Off, `Psf::mono` keeps what it held (zeros from the start).
    pub mono_wanted: bool,
    /// Compute `Psf::rgb` every frame (default true). Where the world holds a [`binned::BinnedPsf`] (the glare
    /// stage's near kernel, binned from the bands' PSFs) and no PSF file is written, nothing reads the
    /// colour PSF on the N × N grid, so `render`, `apply` and `demo` without PSF files turn it off (see
    /// [`binned::binned_kernel_only`]). Off, `Psf::rgb` keeps what it held.
    pub rgb_wanted: bool,
    /// Per spectral sample, the chromatic eye's extra refractive error ΔD(λ) = R(λ) − R(λ₀), diopters
    /// (all zero with `optics.lca` off; see [`crate::spectral::lca`]).
    pub lca_d: Vec<f64>,
}

impl Optics {
    /// Whether the wavelengths' defocus differs (the eye's chromatic aberration is on).
    pub fn has_lca(&self) -> bool {
        self.lca_d.iter().any(|&d| d != 0.0)
    }

    /// Whether this frame's `Psf::mono` is computed: when asked for (`mono_wanted`, `mono_only`), or
    /// when the colour PSF is made from it (the scaled mode without chromatic aberration).
    pub fn needs_mono(&self) -> bool {
        self.mono_wanted
            || self.mono_only
            || (self.chromatic == Chromatic::Scaled && !self.has_lca())
    }

    /// Builds the optics settings; reads the spectrum CSV and aperture image named in the config.
    pub fn from_config(config: &Config) -> Result<Self, Error> {
        let spectrum = Spectrum::from_config(&config.optics)?;
        let samples = spectral_samples(&spectrum, &wavelengths_nm(&config.optics));
        let n = config.aperture.grid as usize;
        let user_image = match &config.aperture.image {
            Some(path) => Some(crate::io::read::load_aperture_image(
                std::path::Path::new(path),
                n,
            )?),
            None => None,
        };
        let lca_d = samples
            .iter()
            .map(|s| {
                if config.optics.lca {
                    chromatic_defocus_d(s.nm, config.optics.reference_nm)
                } else {
                    0.0
                }
            })
            .collect();
        Ok(Self {
            lca_d,
            reference_nm: config.optics.reference_nm,
            chromatic: config.optics.chromatic,
            samples,
            xyz_to_rgb: xyz_to_rgb(),
            rim_phase_rad: config.aperture.rim_phase_rad,
            image_mode: config.aperture.image_mode,
            user_image,
            mono_only: false,
            mono_wanted: true,
            rgb_wanted: true,
        })
    }
}

/// FFT plans, chromatic tables and work buffers, made once (a resource).
#[derive(Resource)]
pub struct PsfPlans {
    /// The FFT, its work grid, phase factors, chromatic integrator and XYZ planes (the exact mode's
    /// accumulators).
    pub lane: BandLane,
    /// One scaled DFT per spectral sample (exact mode only).
    pub exact: Vec<ScaledDft>,
    /// This frame's wavelength bands and the samples' phase coefficients (work lists).
    pub bands: Vec<Band>,
    /// Per sample, this frame's defocus phase coefficient, rad/mm².
    pub coefficients: Vec<f64>,
    /// Per sample, how far (rad at the pupil rim) its phase may be off its band's
    /// ([`crate::spectral::lca::band_tolerances`] of the samples' XYZ weights).
    pub band_tolerances: Vec<f64>,
    /// A second band lane, so that two bands are transformed at once (scaled mode with chromatic
    /// aberration, grids up to [`PAIRED_BANDS_MAX_N`]): the odd bands of a batch go to it, whatever the
    /// thread count.
    pub pair: Option<Box<BandLane>>,
    /// The PSFs of one batch of [`BAND_BATCH`] bands, transposed (see `integrate_spectrum`), added to the
    /// XYZ planes in one pass (scaled mode with chromatic aberration; empty otherwise). After the last
    /// batch the first is scratch.
    pub band_monos: Vec<Vec<f32>>,
}

/// The bands transformed before each pass that adds them to the XYZ planes. Each pass reads and writes
/// the three planes once; with one pass per band the rescale was 28 % of the banded PSF's profile at
/// 512², and four bands a pass made the 32-λ RGB PSF 10–20 % faster (README, Performance).
pub const BAND_BATCH: usize = 4;

/// The largest grid side whose bands are transformed two at a time. Below it a band's passes are short
/// enough that joining them, band after band, keeps two threads from sharing the work (the PSF frame's
/// two-thread speed-up was 1.13× at 256² with one band at a time); above it one band fills both
/// threads, and a second lane would cost 32 B per sample for nothing.
pub const PAIRED_BANDS_MAX_N: usize = 512;

/// What one band needs of its own: the FFT and its work grid, the phase factors and the chromatic
/// integrator (its gains and scratch); the first lane also holds the exact mode's XYZ planes.
pub struct BandLane {
    /// The N × N FFT.
    pub fft: Fft2,
    /// The scaled chromatic integrator (its scratch is per band).
    pub scaled: ScaledChromatic,
    /// A complex work grid.
    pub work: Vec<Complex32>,
    /// Per-column phase factors.
    pub phase_x: Vec<Complex32>,
    /// Per-row phase factors.
    pub phase_y: Vec<Complex32>,
    /// The exact mode's XYZ accumulators (empty in a second lane).
    pub xyz: [Vec<f32>; 3],
}

impl BandLane {
    /// A lane for grids of side `n`, with XYZ planes where `xyz`.
    fn new(n: usize, optics: &Optics, xyz: bool) -> Self {
        let plane = || if xyz { vec![0.0; n * n] } else { Vec::new() };
        Self {
            fft: Fft2::new(n),
            scaled: ScaledChromatic::new(
                n,
                optics.reference_nm,
                &optics.samples,
                optics.xyz_to_rgb,
            ),
            work: vec![Complex32::new(0.0, 0.0); n * n],
            phase_x: vec![Complex32::new(0.0, 0.0); n],
            phase_y: vec![Complex32::new(0.0, 0.0); n],
            xyz: [plane(), plane(), plane()],
        }
    }
}

impl PsfPlans {
    /// Plans everything for a grid of side `n`.
    pub fn new(n: usize, optics: &Optics) -> Self {
        let exact = match optics.chromatic {
            Chromatic::Exact => optics
                .samples
                .iter()
                .map(|s| ScaledDft::new(n, optics.reference_nm / s.nm))
                .collect(),
            Chromatic::Scaled => Vec::new(),
        };
        let banded = optics.chromatic == Chromatic::Scaled && optics.has_lca();
        Self {
            lane: BandLane::new(n, optics, true),
            exact,
            bands: Vec::new(),
            coefficients: vec![0.0; optics.samples.len()],
            band_tolerances: band_tolerances(&optics.samples),
            pair: (banded && n <= PAIRED_BANDS_MAX_N)
                .then(|| Box::new(BandLane::new(n, optics, false))),
            band_monos: if banded {
                vec![vec![0.0; n * n]; BAND_BATCH]
            } else {
                Vec::new()
            },
        }
    }
}

/// The wide part of this frame's PSF (a resource; see [`wide`]).
#[derive(Resource, Clone, Debug, Default)]
pub struct WidePsf {
    /// The model (None when `optics.wide_scatter` is off: the PSF is the near field alone).
    pub model: Option<WideModel>,
    /// The CIE fill on the model's axis, made on frame 0.
    pub fill: Option<Fill>,
    /// This frame's wide part.
    pub frame: WideFrame,
    /// The radius bins this frame's particles are summed in (work space).
    pub bins: RadiusBins,
    /// This frame's scatterers, one per radius bin (a work list).
    pub scatterers: Vec<Scatterer>,
    /// The static particles sorted by distance from the axis, made on the first frame.
    pub statics: SortedDiscs,
}

impl WidePsf {
    /// The wide part for `config` with the spectral samples of `optics`.
    pub fn from_config(config: &Config, optics: &Optics) -> Self {
        let model = config.optics.wide_scatter.then(|| {
            WideModel::new(
                config.aperture.grid as usize,
                config.aperture.width_mm,
                optics.reference_nm,
                &optics.samples,
                optics.xyz_to_rgb,
                Halo {
                    pitch_mm: config.lens.halo_pitch_mm,
                    efficiency: if config.lens.enabled {
                        config.lens.halo_efficiency
                    } else {
                        0.0
                    },
                    inner_mm: config.lens.fibre_inner_mm,
                },
                Gsf::new(config.eye.age_years, config.eye.pigmentation),
            )
        });
        Self {
            model,
            ..Default::default()
        }
    }
}

/// Inserts the optics resources (grid, PSF, settings, plans) for `config` into `world`.
pub fn insert_optics(world: &mut World, config: &Config, mono_only: bool) -> Result<(), Error> {
    let mut optics = Optics::from_config(config)?;
    optics.mono_only = mono_only;
    let n = config.aperture.grid as usize;
    world.insert_resource(ApertureGrid::new(n, config.aperture.width_mm));
    world.insert_resource(Psf::new(n, config.aperture.width_mm, optics.reference_nm));
    world.insert_resource(PsfPlans::new(n, &optics));
    world.insert_resource(WidePsf::from_config(config, &optics));
    world.insert_resource(optics);
    world.insert_resource(crate::eye::resources::Warnings::default());
    Ok(())
}

/// Turns off `Psf::mono` where the colour PSF does not need it (see [`Optics::mono_wanted`]): for runs
/// that read only the colour PSF.
pub fn colour_psf_only(world: &mut World) {
    world.resource_mut::<Optics>().mono_wanted = false;
}

/// |F{field}|² with DC moved to (N/2, N/2), normalised to sum 1, written into `mono`. Rows of `work`
/// outside `live` = [r0, r1) are taken as zero (never read). `work` is destroyed.
pub fn mono_psf(fft: &mut Fft2, work: &mut [Complex32], live: (usize, usize), mono: &mut [f32]) {
    let total = fft.power_centred(work, live, mono);
    scale_to_unit_sum(mono, total);
}

/// Divides by `total` (no-op for a zero total: a closed eye keeps an all-zero PSF); in parallel chunks,
/// each value on its own, so the bits do not depend on the thread count.
pub fn scale_to_unit_sum(values: &mut [f32], total: f64) {
    if total > 0.0 {
        let inv = (1.0 / total) as f32;
        values
            .par_chunks_mut(1 << 14)
            .for_each(|chunk| chunk.iter_mut().for_each(|v| *v *= inv));
    }
}

/// The luminance weights of linear R, G and B: the Y row of RGB → XYZ (the inverse of `xyz_to_rgb`).
pub fn luminance_weights(xyz_to_rgb: DMat3) -> [f64; 3] {
    let m = xyz_to_rgb.inverse();
    [m.x_axis.y, m.y_axis.y, m.z_axis.y]
}

/// The luminance plane of the colour PSF `rgb` (Y = wr R + wg G + wb B).
pub fn luminance_plane(rgb: &[Vec<f32>; 3], xyz_to_rgb: DMat3) -> Vec<f32> {
    let [wr, wg, wb] = luminance_weights(xyz_to_rgb).map(|w| w as f32);
    (0..rgb[0].len())
        .map(|i| wr * rgb[0][i] + wg * rgb[1][i] + wb * rgb[2][i])
        .collect()
}

/// Scales the three RGB planes so their luminance (the Y row of RGB → XYZ) sums to 1.
pub fn normalise_luminance(rgb: &mut [Vec<f32>; 3], xyz_to_rgb: DMat3) {
    let [wr, wg, wb] = luminance_weights(xyz_to_rgb);
    let sum = |p: &Vec<f32>| p.iter().map(|&v| f64::from(v)).sum::<f64>();
    let y = wr * sum(&rgb[0]) + wg * sum(&rgb[1]) + wb * sum(&rgb[2]);
    for plane in rgb.iter_mut() {
        scale_to_unit_sum(plane, y);
    }
}
