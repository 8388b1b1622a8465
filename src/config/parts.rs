//! The eye's parts in the config: run, eye geometry, adaptation, pupil, lens, cornea and retina layers,
//! vitreous (lids and lashes are in [`super::lids`]). Allowed values are stated once, in
//! [`super::KEYS`].

use serde::{Deserialize, Serialize};

/// Seed, frame rate and integrator substeps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// Seed of every random stream. Default 1.
    pub seed: u64,
    /// Frames per second. Default 24.
    pub fps: f64,
    /// Integrator substeps per frame; 0 picks enough for a substep of at most 2 ms. Default 0.
    pub substeps: u32,
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            fps: 24.0,
            substeps: 0,
        }
    }
}

/// Eye geometry shared by all parts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EyeConfig {
    /// Distance from the pupil plane to the retina in mm. Default 22 (*choose*: the DTU 02941 lecture notes, Frisvad 2018, give 20–24 mm).
    pub pupil_retina_mm: f64,
    /// Static refractive error in diopters, added to the lens's accommodation fluctuation. Default 0.
    pub refractive_error_d: f64,
    /// Age of the eye in years, for the CIE 180:2010 glare spread function that the wide-angle scatter
    /// is filled up to (the particle counts do not change with it). Default 25.
    pub age_years: f64,
    /// Iris pigmentation p of the CIE 180:2010 glare spread function: 0 very dark, 0.5 brown, 1
    /// blue-green, 1.2 very light blue. Default 0.5.
    pub pigmentation: f64,
    /// Exponent q of the particles' size distribution n(a) ∝ a⁻ᵠ, for every particle population (see
    /// [`ParticleLayerConfig::radius_range_mm`]). Default 2.2 (*choose*: with the radius range, the
    /// particles' summed Airy patterns then follow the CIE 180 function's fall from θ⁻³ near 1° towards
    /// θ⁻² at several degrees; q = 3 would give θ⁻² throughout, q = 2 θ⁻³).
    pub particle_size_exponent: f64,
}

impl Default for EyeConfig {
    fn default() -> Self {
        Self {
            pupil_retina_mm: 22.0,
            refractive_error_d: 0.0,
            age_years: 25.0,
            pigmentation: 0.5,
            particle_size_exponent: 2.2,
        }
    }
}

/// A step in the adaptation luminance at a given time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LuminanceStep {
    /// When the step happens, in seconds from the start, >= 0.
    pub time_s: f64,
    /// The field luminance from then on, in cd/m².
    pub luminance_cd_m2: f64,
}

/// What `apply` adapts the eye to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AdaptationMode {
    /// Each input frame's log-average luminance (the eye starts adapted to frame 0's).
    Image,
    /// `luminance_cd_m2` and its `steps`, whatever the image.
    Fixed,
}

/// The luminance the eye adapts to, and how fast.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdaptationConfig {
    /// What `apply` adapts the eye to: "image" (each frame's log-average luminance) or "fixed"
    /// (`luminance_cd_m2` and `steps`). `render` and `demo` follow the scene's `eye_mode`. Default
    /// "image".
    pub mode: AdaptationMode,
    /// Field luminance at t = 0 in cd/m²; the eye starts adapted to it. Default 1 (a lit street at night).
    pub luminance_cd_m2: f64,
    /// Time constant of adaptation to a brighter field (pupil constricts) in s. Default 0.3.
    pub constrict_time_s: f64,
    /// Time constant of adaptation to a darker field (pupil dilates) in s. Default 3.
    pub dilate_time_s: f64,
    /// Latency of the pupil light reflex in s: the pupil reacts to the field luminance of this long ago.
    /// Default 0.25 (the 0.2–0.3 s most studies agree on, reviewed by Feinberg & Podolak 1965).
    pub latency_s: f64,
    /// Luminance steps over time, in time order. Default none.
    pub steps: Vec<LuminanceStep>,
}

impl Default for AdaptationConfig {
    fn default() -> Self {
        Self {
            mode: AdaptationMode::Image,
            luminance_cd_m2: 1.0,
            constrict_time_s: 0.3,
            dilate_time_s: 3.0,
            latency_s: 0.25,
            steps: Vec::new(),
        }
    }
}

/// Which formula maps adaptation luminance to the mean pupil diameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PupilModel {
    /// Moon & Spencer 1944 as used by Ritschel et al. 2009, Eq. 2: p = 4.9 − 3 tanh(0.4 (log₁₀ L + 1)) mm.
    MoonSpencer,
    /// Frisvad's 2019 refit: p = 9 − 2.5 (1 + tanh(0.4 (ln(L π 10⁻¹) + 0.5))) mm.
    Frisvad2019,
}

/// Pupil size model and hippus.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PupilConfig {
    /// Mean-diameter model: "moon-spencer" or "frisvad-2019". Default "moon-spencer".
    pub model: PupilModel,
    /// Fixed pupil diameter in mm: no adaptation, no hippus (for measurements). Default unset.
    pub diameter_mm: Option<f64>,
    /// Pupil unrest (hippus, Ritschel et al. Eq. 1) on or off. Default true.
    pub hippus: bool,
    /// Standard deviation of the hippus noise term before the (p_max/p)√(1 − p/p_max) factor, in mm,
    /// Default 0.162, calibrated so a 6.66 mm mean pupil has SD ≈ 0.11 mm (the authors' demo).
    pub hippus_amplitude_mm: f64,
    /// Speed of the noise argument in mm/s: the noise is evaluated at speed·t/p cells (p in mm).
    /// Default 2.9, calibrated so a 6.66 mm pupil decorrelates (1/e) in ≈ 0.73 s with 90 % of its power
    /// below 0.63 Hz (the authors' demo: 0.74 s, 0.63 Hz).
    pub hippus_speed_mm_per_s: f64,
    /// Fastest constriction of the mean diameter in mm/s. Default 5.5 (the primary contraction of a
    /// young eye to a flash, 5.48 mm/s, Gradle & Eisendraht 1923).
    pub max_constriction_mm_s: f64,
}

impl Default for PupilConfig {
    fn default() -> Self {
        Self {
            model: PupilModel::MoonSpencer,
            diameter_mm: None,
            hippus: true,
            hippus_amplitude_mm: 0.162,
            hippus_speed_mm_per_s: 2.9,
            max_constriction_mm_s: 5.5,
        }
    }
}

/// Crystalline lens: fibres, particles and the mass–spring grid that carries the particles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LensConfig {
    /// Lens part on or off (off: no fibres, no particles, no accommodation defocus). Default true.
    pub enabled: bool,
    /// Radial fibres (the gratings behind the lenticular halo). Default 200.
    pub fibres: u32,
    /// Fibre width in mm. Default 0.012.
    pub fibre_width_mm: f64,
    /// Fibre opacity (1 − amplitude transmittance at its centre line). Default 0.14.
    pub fibre_opacity: f64,
    /// Radius where fibres start, in mm. Default 0.6.
    pub fibre_inner_mm: f64,
    /// Pitch of the fine fibre grating behind the lenticular halo (the fibres' width seen along the axis)
    /// in mm: the ring sits at sin θ = λ/pitch. Default 0.0093 (*choose*: puts 650 nm at 4°, the radius
    /// of the halo's red ring that Simpson 1953 measured).
    pub halo_pitch_mm: f64,
    /// First-order diffraction efficiency of that grating: the share of the light through the fibred
    /// zone that goes into the halo. Default 0.004 (*choose*).
    pub halo_efficiency: f64,
    /// Lens particles riding the grid (the ciliary corona; calibrated with the other layers, see
    /// [`ParticleLayerConfig::particles`]). Default 28500. The scatterers that lens histology counts,
    /// multilamellar bodies 1–4 µm across at 5.6·10² per mm³ in aged transparent nuclei (Gilliland et
    /// al. 2004, Exp Eye Res), carry a tenth of this lens's scatter when drawn as these discs (101 000
    /// of radii 0.5–2 µm, transmittance 0.4: 0.52 % of the light against 5.9 %, measured with
    /// `eyeglare scatter-budget`), and at 5°–30°; the README's Choices give the comparison.
    pub particles: u32,
    /// [smallest, largest] lens-particle radius in mm; radii follow n(a) ∝ a⁻ᵠ between them (see
    /// [`ParticleLayerConfig::radius_range_mm`]). Default [0.002, 0.06].
    pub particle_radius_range_mm: [f64; 2],
    /// Lens-particle amplitude transmittance. Default 0.2.
    pub particle_transmittance: f64,
    /// Masses per side of the spring grid. Default 17 (Ritschel et al.).
    pub grid: u32,
    /// Half-width of the square grid in the pupil plane, in mm. Default 5.
    pub half_width_mm: f64,
    /// Natural frequency of a mass on its anchor spring in Hz (*choose*). Default 8.
    pub natural_hz: f64,
    /// Damping ratio of the grid (*choose*). Default 0.7.
    pub damping_ratio: f64,
    /// Neighbour-spring stiffness relative to the anchor spring (*choose*). Default 1.
    pub coupling: f64,
    /// Radial strain of the lens per diopter of accommodation (*choose*). Default 0.01.
    pub strain_per_diopter: f64,
    /// Standard deviation of the slow accommodation fluctuation (content below `lf_cutoff_hz`) in D,
    /// Default 0.12.
    pub lf_amplitude_d: f64,
    /// Upper frequency of the slow fluctuation in Hz. Default 0.6.
    pub lf_cutoff_hz: f64,
    /// Amplitude of the fast accommodation fluctuation in D (*choose*). Default 0.05.
    pub hf_amplitude_d: f64,
    /// Band of the fast fluctuation's frequency in Hz [low, high]. Default [1.3, 2.1].
    pub hf_band_hz: [f64; 2],
}

impl Default for LensConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            fibres: 200,
            fibre_width_mm: 0.012,
            fibre_opacity: 0.14,
            fibre_inner_mm: 0.6,
            halo_pitch_mm: 0.0093,
            halo_efficiency: 0.004,
            particles: 28500,
            particle_radius_range_mm: RADIUS_RANGE_MM,
            particle_transmittance: 0.2,
            grid: 17,
            half_width_mm: 5.0,
            natural_hz: 8.0,
            damping_ratio: 0.7,
            coupling: 1.0,
            strain_per_diopter: 0.01,
            lf_amplitude_d: 0.12,
            lf_cutoff_hz: 0.6,
            hf_amplitude_d: 0.05,
            hf_band_hz: [1.3, 2.1],
        }
    }
}

/// A layer of static particles: the cornea ([`CorneaLayer`]) or the retina ([`RetinaLayer`]).
///
/// One type for both layers; the marker type only picks the defaults, so that a partial `[retina]` table
/// fills its missing keys with the retina's defaults, not the cornea's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, bound = "")]
pub struct ParticleLayerConfig<L: LayerDefaults> {
    /// Part on or off. Default true.
    pub enabled: bool,
    /// Number of particles. Default 27600 (cornea), 57000 (retina). With the lens's 28500 and the
    /// vitreous's 10500 (transmittance 0.4) and the size law of `eye.particle_size_exponent`, the
    /// particles' own diffraction (their overlaps' shadowing included, see [`crate::psf::wide`])
    /// carries about 80 % of the CIE 180 function of a 25-year-old eye at
    /// 1°–2° (Vos 2003, Clin Exp Optom 86:363, on the CIE equations: beyond 1° disability glare is the
    /// eye's intraocular scatter), so that their interference shows as the ciliary corona's needles,
    /// in Ritschel et al.'s scatter budget (cornea 25–30 %, vitreous 10 %, retina 20 % beside the lens's
    /// 40 %; `eyeglare scatter-budget`). The counts do not change with `eye.age_years`: the fill carries
    /// an older eye's extra scatter.
    pub particles: u32,
    /// [smallest, largest] particle radius in mm. Radii follow n(a) ∝ a⁻ᵠ between them
    /// (q = `eye.particle_size_exponent`). A disc of radius a scatters (1 − t)² π a² into its Airy
    /// pattern, which reaches to its first dark ring at sin θ = 0.61 λ/a, so the radii of an ln a interval
    /// scatter ∝ a³⁻ᵠ into angles ∝ 1/a, and the particles' summed patterns fall as θ^(q−5) between about
    /// the largest one's first ring (0.56° for 0.06 mm at 555 nm) and a few degrees inside the smallest
    /// one's (10° for 0.002 mm). The lower end is van den Berg, Hagenouw & Coppens 2005's corona
    /// particles, whose patterns span tens of degrees. Default [0.002, 0.06] (*choose*: the angles of the
    /// corona's needles, with counts a frame can draw).
    pub radius_range_mm: [f64; 2],
    /// Amplitude transmittance of a particle. Default 0.3 (cornea), 0.6 (retina).
    pub transmittance: f64,
    /// Radius of the disc the particles are scattered over, in mm. Default 4.8.
    pub extent_mm: f64,
    #[serde(skip)]
    #[doc(hidden)]
    pub _layer: std::marker::PhantomData<L>,
}

/// The default radius range of every particle population, mm (see
/// [`ParticleLayerConfig::radius_range_mm`]).
pub const RADIUS_RANGE_MM: [f64; 2] = [0.002, 0.06];

/// The defaults of one particle layer: (particles, transmittance).
pub trait LayerDefaults:
    Clone + std::fmt::Debug + PartialEq + Default + Send + Sync + 'static
{
    /// Default particle count and transmittance.
    const DEFAULTS: (u32, f64);
}

/// Marker of the cornea layer: static particles of amplitude transmittance 0.3.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct CorneaLayer;
impl LayerDefaults for CorneaLayer {
    const DEFAULTS: (u32, f64) = (27600, 0.3);
}

/// Marker of the retina layer: static particles of amplitude transmittance 0.6.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RetinaLayer;
impl LayerDefaults for RetinaLayer {
    const DEFAULTS: (u32, f64) = (57000, 0.6);
}

/// The cornea's particle layer.
pub type CorneaConfig = ParticleLayerConfig<CorneaLayer>;
/// The retina's particle layer.
pub type RetinaConfig = ParticleLayerConfig<RetinaLayer>;

impl<L: LayerDefaults> Default for ParticleLayerConfig<L> {
    fn default() -> Self {
        let (particles, transmittance) = L::DEFAULTS;
        Self {
            enabled: true,
            particles,
            radius_range_mm: RADIUS_RANGE_MM,
            transmittance,
            extent_mm: 4.8,
            _layer: std::marker::PhantomData,
        }
    }
}

/// Vitreous particles on a damped rigid body pushed by saccades.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VitreousConfig {
    /// Part on or off. Default true.
    pub enabled: bool,
    /// Number of particles (calibrated with the other layers; see [`ParticleLayerConfig::particles`]).
    /// Default 10500.
    pub particles: u32,
    /// [smallest, largest] particle radius in mm, n(a) ∝ a⁻ᵠ (see
    /// [`ParticleLayerConfig::radius_range_mm`]). Default [0.002, 0.06].
    pub radius_range_mm: [f64; 2],
    /// Amplitude transmittance of a particle. Default 0.4 (with the count, the vitreous's 10 % of the
    /// scatter budget).
    pub transmittance: f64,
    /// Depth of the body's centre behind the pupil in mm. Default 12.
    pub centre_depth_mm: f64,
    /// Radius of the body in mm. Default 8.
    pub radius_body_mm: f64,
    /// Mean saccade rate (Poisson) in 1/s (*choose*). Default 1.5.
    pub saccade_rate_hz: f64,
    /// Standard deviation of the angular-velocity kick of one saccade per axis, in rad/s. Default 0.08.
    pub impulse_rad_s: f64,
    /// Natural frequency of the body's restoring spring in Hz (*choose*). Default 0.5.
    pub natural_hz: f64,
    /// Damping ratio of the body (overdamped, as Ritschel et al. 2009 model the vitreous; *choose*). Default 1.5.
    pub damping_ratio: f64,
}

impl Default for VitreousConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            particles: 10500,
            radius_range_mm: RADIUS_RANGE_MM,
            transmittance: 0.4,
            centre_depth_mm: 12.0,
            radius_body_mm: 8.0,
            saccade_rate_hz: 1.5,
            impulse_rad_s: 0.08,
            natural_hz: 0.5,
            damping_ratio: 1.5,
        }
    }
}
