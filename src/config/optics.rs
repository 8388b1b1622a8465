//! The optics and output in the config: aperture grid, wavelengths and spectrum, glare composition and
//! tone mapping. Allowed values are stated once, in [`super::KEYS`].

use serde::{Deserialize, Serialize};

/// How a user aperture image combines with the eye.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ImageMode {
    /// The image multiplies into the eye's aperture (dirt, extra lashes, a polygon iris).
    Multiply,
    /// The image is the whole aperture; the eye's parts are not drawn (the defocus phase still applies).
    Replace,
}

/// The pupil-plane aperture grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ApertureConfig {
    /// Samples per side N. Default 512.
    pub grid: u32,
    /// Physical width L of the grid in mm (it must hold a 9 mm pupil). Default 10.
    pub width_mm: f64,
    /// Aperture image (PNG or EXR; grey = amplitude transmission 0..=1, spanning the whole grid). Default unset.
    pub image: Option<String>,
    /// How the image combines: "multiply" or "replace". Default "multiply".
    pub image_mode: ImageMode,
    /// Non-physical override of the defocus: phase at the pupil rim in radians, phase = rim·(r/R)², as in the
    /// normalised-E reimplementations of Ritschel et al. Default unset (physical: π ΔD r²/λ).
    pub rim_phase_rad: Option<f64>,
}

impl Default for ApertureConfig {
    fn default() -> Self {
        Self {
            grid: 512,
            width_mm: 10.0,
            image: None,
            image_mode: ImageMode::Multiply,
            rim_phase_rad: None,
        }
    }
}

/// Whether the chromatic PSF rescales one FFT or runs one transform per wavelength.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Chromatic {
    /// One FFT at the reference wavelength, rescaled per wavelength (Ritschel et al. 2009).
    Scaled,
    /// One scaled DFT (chirp-z) per wavelength with λ in the defocus phase: the reference.
    Exact,
}

/// The spectrum of the light whose PSF is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpectrumKind {
    /// Equal energy per nm (CIE illuminant E).
    EqualEnergy,
    /// CIE standard illuminant D65 (daylight).
    D65,
    /// A blackbody at `blackbody_k` kelvin (Planck's law).
    Blackbody,
    /// Low-pressure sodium: the 589.0 / 589.6 nm doublet.
    Sodium,
    /// A CSV file `spectrum_file` with columns wavelength_nm, value.
    Csv,
}

/// Wavelengths, light spectrum and chromatic mode of the PSF.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OpticsConfig {
    /// Number of wavelengths, spaced evenly over min_nm..=max_nm. Default 32.
    pub wavelengths: u32,
    /// Shortest wavelength in nm. Default 380.
    pub min_nm: f64,
    /// Longest wavelength in nm. Default 770.
    pub max_nm: f64,
    /// Reference wavelength λ₀ of the monochromatic FFT in nm. Default 575.
    pub reference_nm: f64,
    /// "scaled" (fast) or "exact" (one transform per wavelength). Default "scaled".
    pub chromatic: Chromatic,
    /// Light spectrum: "equal-energy", "d65", "blackbody", "sodium" or "csv". Default "equal-energy".
    pub spectrum: SpectrumKind,
    /// Blackbody temperature in K. Default 6500.
    pub blackbody_k: f64,
    /// Spectrum CSV (wavelength_nm, value) for spectrum = "csv". Default unset.
    pub spectrum_file: Option<String>,
    /// Longitudinal chromatic aberration: each wavelength's defocus carries the chromatic eye's ΔD(λ)
    /// (Thibos et al. 1992), referenced to `reference_nm`. Default true.
    pub lca: bool,
    /// Add the scatter beyond the grid's window (the wide part: small structures' own diffraction and
    /// the CIE 180 glare spread function). Default true.
    pub wide_scatter: bool,
    /// Half-width of the wide-part PSF that `psf` writes (psf_wide_NNNN.exr), degrees. Default 60.
    pub wide_field_deg: f64,
}

impl Default for OpticsConfig {
    fn default() -> Self {
        Self {
            wavelengths: 32,
            min_nm: 380.0,
            max_nm: 770.0,
            reference_nm: 575.0,
            chromatic: Chromatic::Scaled,
            spectrum: SpectrumKind::EqualEnergy,
            blackbody_k: 6500.0,
            spectrum_file: None,
            lca: true,
            wide_scatter: true,
            wide_field_deg: 60.0,
        }
    }
}

/// How bright a frame with glare is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Brightness {
    /// Scaled by the light that gets through the aperture relative to the adapted open eye's: lids,
    /// squints, blinks and the pupil change the image's brightness.
    Retinal,
    /// The kernel redistributes light only: the image's brightness never changes (a closed eye is black).
    Normalised,
}

/// Glare composition: the PSF convolved with the HDR frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GlareConfig {
    /// Angular scale of the PSF; 1 is physical, other values are for artists. Default 1.
    pub scale: f64,
    /// Only pixels brighter than this luminance in cd/m² are convolved; the rest pass through.
    /// Default 0 (the whole image: the physical answer).
    pub threshold_cd_m2: f64,
    /// Largest margin in pixels rendered around the frame so lights just outside bloom in. Default 256.
    pub max_margin_px: u32,
    /// Also write the glare alone (frame with glare minus frame without), glare_NNNN.exr. Default false.
    pub write_glare_only: bool,
    /// Write the PSF each frame was convolved with, psf/psf_NNNN.exr. Default true. Off, a frame's
    /// colour PSF is made only on the kernel's grid (see `crate::spectral::binned`), not N × N.
    pub write_psf: bool,
    /// "retinal" (the frame scales with the transmitted light relative to the adapted open eye) or
    /// "normalised" (the kernel only redistributes). Default "retinal".
    pub brightness: Brightness,
}

impl Default for GlareConfig {
    fn default() -> Self {
        Self {
            scale: 1.0,
            threshold_cd_m2: 0.0,
            max_margin_px: 256,
            write_glare_only: false,
            write_psf: true,
            brightness: Brightness::Retinal,
        }
    }
}

/// The display model of the PNG outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ToneModel {
    /// What the adapted eye sees: CIE 191 mesopic vision, CIECAM02 brightness, colour and acuity loss
    /// (`glare::night_vision`).
    NightVision,
    /// A filmic curve (Narkowicz's ACES fit) then sRGB encoding, exposure 0.18 / L_a.
    Filmic,
    /// Clamp and gamma 2.2 (Ritschel et al. 2009), exposure 0.18 / L_a.
    Gamma,
}

/// Tone mapping of the PNG outputs (EXR outputs are always scene-linear).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TonemapConfig {
    /// "night-vision", "filmic" or "gamma". Default "night-vision", for every command.
    pub model: ToneModel,
    /// The display's white (peak) luminance, cd/m², for "night-vision". Default 80 (the sRGB reference
    /// display, IEC 61966-2-1).
    pub display_peak_cd_m2: f64,
    /// Fixed exposure in EV for "filmic" and "gamma": scale 2^EV / (1 cd/m²). Default unset: automatic,
    /// the eye's adaptation luminance maps to 0.18.
    pub exposure_ev: Option<f64>,
}

impl Default for TonemapConfig {
    fn default() -> Self {
        Self {
            model: ToneModel::NightVision,
            display_peak_cd_m2: 80.0,
            exposure_ev: None,
        }
    }
}
