//! The key table of the config: each key's allowed values and doc line, stated once.
//! [`super::validate`] checks a config against it and [`super::print`] prints the default file from it.

/// What values a key allows.
#[derive(Clone, Copy, Debug)]
pub enum Allowed {
    /// A finite number (or each element of an array) in `min..=max`.
    Range(f64, f64),
    /// A boolean.
    Bool,
    /// One of the listed strings.
    Choice(&'static [&'static str]),
    /// A list of tables, checked by hand.
    Table,
}

/// One documented key: dotted name, allowed values, and the doc line printed by `eyeglare config`.
pub struct KeySpec {
    /// Dotted key, e.g. `pupil.diameter_mm`.
    pub key: &'static str,
    /// What values are allowed.
    pub allowed: Allowed,
    /// Unit and meaning.
    pub doc: &'static str,
    /// For optional keys without a default: an example value, printed commented out.
    pub example: Option<&'static str>,
}

/// A key with a default.
const fn k(key: &'static str, allowed: Allowed, doc: &'static str) -> KeySpec {
    KeySpec {
        key,
        allowed,
        doc,
        example: None,
    }
}

/// An optional key without a default, printed commented out with an example value.
const fn e(
    key: &'static str,
    allowed: Allowed,
    doc: &'static str,
    example: &'static str,
) -> KeySpec {
    KeySpec {
        key,
        allowed,
        doc,
        example: Some(example),
    }
}

use Allowed::{Bool, Choice, Range, Table};

/// Every key of the config, in the order `eyeglare config` prints them.
#[rustfmt::skip]
pub const KEYS: &[KeySpec] = &[
    // key                              allowed values                         unit and meaning
    k("run.seed",                       Range(0.0, 9.223_372_036_854_775e18),  "seed of every random stream"),
    k("run.fps",                        Range(1.0, 1000.0),                    "frames per second (fixed dt = 1/fps)"),
    k("run.substeps",                   Range(0.0, 1000.0),                    "integrator substeps per frame; 0 = enough for <= 2 ms each"),
    k("eye.pupil_retina_mm",            Range(15.0, 30.0),                     "pupil-to-retina distance d, mm"),
    k("eye.refractive_error_d",         Range(-20.0, 20.0),                    "static defocus added to the lens fluctuation, diopters"),
    k("eye.age_years",                  Range(1.0, 100.0),                     "age of the eye for the CIE 180 glare spread function, years"),
    k("eye.pigmentation",               Range(0.0, 1.2),                       "iris pigmentation p of CIE 180: 0 very dark, 0.5 brown, 1 blue-green, 1.2 very light blue"),
    k("eye.particle_size_exponent",     Range(0.0, 5.0),                       "q of every particle population's size distribution n(a) ∝ a^-q"),
    k("adaptation.mode",                Choice(&["image", "fixed"]),           "what apply adapts the eye to: each frame's log-average luminance, or luminance_cd_m2 and steps"),
    k("adaptation.luminance_cd_m2",     Range(1e-6, 1e9),                      "field luminance at t = 0 (eye starts adapted), cd/m²"),
    k("adaptation.constrict_time_s",    Range(0.01, 60.0),                     "time constant towards a brighter field, s (95 % in 3x)"),
    k("adaptation.dilate_time_s",       Range(0.01, 60.0),                     "time constant towards a darker field, s (95 % in 3x)"),
    k("adaptation.latency_s",           Range(0.0, 2.0),                       "latency of the pupil light reflex, s"),
    e("adaptation.steps",               Table,                                 "luminance steps in time order: { time_s >= 0, luminance_cd_m2 1e-6..=1e9 }", "[{ time_s = 1.0, luminance_cd_m2 = 1000.0 }]"),
    k("pupil.model",                    Choice(&["moon-spencer", "frisvad-2019"]), "mean pupil diameter from luminance"),
    e("pupil.diameter_mm",              Range(1.5, 9.0),                       "fixed pupil diameter, mm; set = no adaptation, no hippus", "4.0"),
    k("pupil.hippus",                   Bool,                                  "pupil unrest (Ritschel et al. 2009, Eq. 1)"),
    k("pupil.hippus_amplitude_mm",      Range(0.0, 2.0),                       "SD of the hippus noise term, mm"),
    k("pupil.hippus_speed_mm_per_s",    Range(0.01, 100.0),                    "noise argument speed: noise(speed·t/p), mm/s"),
    k("pupil.max_constriction_mm_s",    Range(0.1, 100.0),                     "fastest constriction of the mean diameter, mm/s"),
    k("lens.enabled",                   Bool,                                  "lens fibres, particles and accommodation defocus"),
    k("lens.fibres",                    Range(0.0, 1e6),                       "radial fibres (lenticular halo gratings)"),
    k("lens.fibre_width_mm",            Range(0.001, 1.0),                     "fibre width, mm"),
    k("lens.fibre_opacity",             Range(0.0, 1.0),                       "fibre opacity at its centre line"),
    k("lens.fibre_inner_mm",            Range(0.0, 10.0),                      "radius where fibres start, mm"),
    k("lens.halo_pitch_mm",             Range(0.001, 0.1),                     "pitch of the fibre grating of the lenticular halo (ring at λ/pitch), mm"),
    k("lens.halo_efficiency",           Range(0.0, 0.5),                       "share of the light through the fibred zone diffracted into the halo"),
    k("lens.particles",                 Range(0.0, 1e6),                       "lens particles riding the spring grid (ciliary corona)"),
    k("lens.particle_radius_range_mm",  Range(0.0005, 1.0),                    "[smallest, largest] lens-particle radius, n(a) ∝ a^-q, mm"),
    k("lens.particle_transmittance",    Range(0.0, 1.0),                       "lens-particle transmittance"),
    k("lens.grid",                      Range(3.0, 129.0),                     "masses per side of the spring grid"),
    k("lens.half_width_mm",             Range(4.5, 10.0),                      "half-width of the spring grid, mm"),
    k("lens.natural_hz",                Range(0.1, 100.0),                     "natural frequency of a grid mass, Hz"),
    k("lens.damping_ratio",             Range(0.01, 10.0),                     "damping ratio of the grid"),
    k("lens.coupling",                  Range(0.0, 100.0),                     "neighbour-spring stiffness / anchor stiffness"),
    k("lens.strain_per_diopter",        Range(0.0, 0.2),                       "radial lens strain per diopter of accommodation"),
    k("lens.lf_amplitude_d",            Range(0.0, 5.0),                       "SD of the slow accommodation fluctuation, D"),
    k("lens.lf_cutoff_hz",              Range(0.05, 2.0),                      "upper frequency of the slow fluctuation, Hz"),
    k("lens.hf_amplitude_d",            Range(0.0, 5.0),                       "amplitude of the fast accommodation fluctuation, D"),
    k("lens.hf_band_hz",                Range(0.1, 10.0),                      "[low, high] band of the fast fluctuation, Hz"),
    k("cornea.enabled",                 Bool,                                  "cornea particles"),
    k("cornea.particles",               Range(0.0, 1e6),                       "number of cornea particles"),
    k("cornea.radius_range_mm",         Range(0.0005, 2.0),                    "[smallest, largest] particle radius, n(a) ∝ a^-q, mm"),
    k("cornea.transmittance",           Range(0.0, 1.0),                       "particle transmittance"),
    k("cornea.extent_mm",               Range(0.1, 10.0),                      "radius of the disc they are scattered over, mm"),
    k("vitreous.enabled",               Bool,                                  "vitreous particles on a damped body"),
    k("vitreous.particles",             Range(0.0, 1e6),                       "number of vitreous particles"),
    k("vitreous.radius_range_mm",       Range(0.0005, 2.0),                    "[smallest, largest] particle radius, n(a) ∝ a^-q, mm"),
    k("vitreous.transmittance",         Range(0.0, 1.0),                       "particle transmittance"),
    k("vitreous.centre_depth_mm",       Range(5.0, 25.0),                      "depth of the body's centre behind the pupil, mm"),
    k("vitreous.radius_body_mm",        Range(1.0, 15.0),                      "radius of the vitreous body, mm"),
    k("vitreous.saccade_rate_hz",       Range(0.0, 20.0),                      "mean saccade rate (Poisson), 1/s"),
    k("vitreous.impulse_rad_s",         Range(0.0, 10.0),                      "SD of a saccade's angular-velocity kick per axis, rad/s"),
    k("vitreous.natural_hz",            Range(0.01, 20.0),                     "natural frequency of the body, Hz"),
    k("vitreous.damping_ratio",         Range(1.0, 20.0),                      "damping ratio of the body (>= 1: overdamped)"),
    k("retina.enabled",                 Bool,                                  "retina particles"),
    k("retina.particles",               Range(0.0, 1e6),                       "number of retina particles"),
    k("retina.radius_range_mm",         Range(0.0005, 2.0),                    "[smallest, largest] particle radius, n(a) ∝ a^-q, mm"),
    k("retina.transmittance",           Range(0.0, 1.0),                       "particle transmittance"),
    k("retina.extent_mm",               Range(0.1, 10.0),                      "radius of the disc they are scattered over, mm"),
    k("lids.enabled",                   Bool,                                  "eyelids in the aperture and moving"),
    k("lids.open_upper_mm",             Range(-10.0, 10.0),                    "upper lid edge when open, mm above the pupil centre"),
    k("lids.open_lower_mm",             Range(-10.0, 10.0),                    "lower lid edge when open, mm"),
    k("lids.closed_mm",                 Range(-10.0, 10.0),                    "where the closed lids meet, mm"),
    k("lids.blink_rate_per_min",        Range(0.0, 120.0),                     "mean blink rate (Poisson), 1/min"),
    k("lids.blink_duration_s",          Range(0.05, 2.0),                      "[min, max] closing-and-opening time of a blink, s"),
    k("lids.blink_close_share",         Range(0.05, 0.95),                     "share of a blink spent closing"),
    k("lids.squint_rate_per_min",       Range(0.0, 60.0),                      "mean squint rate (Poisson), 1/min"),
    k("lids.squint_hold_s",             Range(0.05, 60.0),                     "[min, max] time a squint is held, s"),
    k("lids.squint_closure",            Range(0.0, 1.0),                       "closure of a squint (0 open, 1 closed)"),
    k("lids.squint_ramp_s",             Range(0.01, 5.0),                      "time into and out of a squint, s"),
    k("lids.flinch_threshold_decades",  Range(0.1, 12.0),                      "luminance jump between frames that makes a flinch, decades"),
    k("lids.flinch_closure",            Range(0.0, 1.0),                       "closure at a flinch's peak; 0 = no flinches"),
    k("lids.flinch_duration_s",         Range(0.05, 5.0),                      "duration of a flinch, s"),
    k("lashes.enabled",                 Bool,                                  "eyelashes"),
    k("lashes.upper",                   Range(0.0, 1e6),                       "lashes on the upper lid"),
    k("lashes.lower",                   Range(0.0, 1e6),                       "lashes on the lower lid"),
    k("lashes.length_mm",               Range(0.1, 20.0),                      "[min, max] visible lash length, mm"),
    k("lashes.width_mm",                Range(0.005, 1.0),                     "lash width, mm"),
    k("lashes.curvature_per_mm",        Range(-5.0, 5.0),                      "how fast a lash's direction turns along it, rad/mm"),
    k("lashes.spread_deg",              Range(0.0, 90.0),                      "spread of lash directions around the vertical, degrees"),
    k("lashes.half_span_mm",            Range(0.5, 15.0),                      "half-width of the lid margin carrying lashes, mm"),
    k("aperture.grid",                  Range(64.0, 4096.0),                   "samples per side N of the aperture grid, 2^a·3^b"),
    k("aperture.width_mm",              Range(9.5, 50.0),                      "physical width L of the aperture grid, mm"),
    e("aperture.image",                 Table,                                 "aperture image, PNG or EXR, grey = amplitude transmission over the whole grid", "\"dirt.png\""),
    k("aperture.image_mode",            Choice(&["multiply", "replace"]),      "how the image combines with the eye"),
    e("aperture.rim_phase_rad",         Range(-1000.0, 1000.0),                "NON-PHYSICAL defocus override: phase at the pupil rim, rad (phase = rim·(r/R)²)", "6.0"),
    k("optics.wavelengths",             Range(1.0, 400.0),                     "wavelengths spaced evenly over min_nm..=max_nm"),
    k("optics.min_nm",                  Range(360.0, 830.0),                   "shortest wavelength, nm"),
    k("optics.max_nm",                  Range(360.0, 830.0),                   "longest wavelength, nm"),
    k("optics.reference_nm",            Range(360.0, 830.0),                   "reference wavelength of the monochromatic FFT, nm"),
    k("optics.chromatic",               Choice(&["scaled", "exact"]),          "one rescaled FFT per wavelength band, or one transform per wavelength"),
    k("optics.spectrum",                Choice(&["equal-energy", "d65", "blackbody", "sodium", "csv"]), "spectrum of the light"),
    k("optics.blackbody_k",             Range(500.0, 50000.0),                 "blackbody temperature, K"),
    e("optics.spectrum_file",           Table,                                 "CSV with columns wavelength_nm, value (for spectrum = \"csv\")", "\"lamp.csv\""),
    k("optics.lca",                     Bool,                                  "longitudinal chromatic aberration of the eye (Thibos et al. 1992)"),
    k("optics.wide_scatter",            Bool,                                  "add the scatter beyond the grid's window (CIE 180 and small structures)"),
    k("optics.wide_field_deg",          Range(1.0, 120.0),                     "half-width of the wide PSF that psf writes (psf_wide_NNNN.exr), degrees"),
    k("glare.scale",                    Range(0.01, 100.0),                    "angular scale of the PSF; 1 = physical (others are for artists)"),
    k("glare.threshold_cd_m2",          Range(0.0, 1e12),                      "convolve only pixels brighter than this, cd/m²; 0 = all"),
    k("glare.max_margin_px",            Range(0.0, 4096.0),                    "largest margin rendered around the frame, pixels"),
    k("glare.write_glare_only",         Bool,                                  "also write glare_NNNN.exr (the glare alone)"),
    k("glare.write_psf",                Bool,                                  "write psf/psf_NNNN.exr (the PSF each frame was convolved with)"),
    k("glare.brightness",               Choice(&["retinal", "normalised"]),    "frame scales with the transmitted light (retinal) or never (normalised)"),
    k("tonemap.model",                  Choice(&["night-vision", "filmic", "gamma"]), "PNG display model: what the adapted eye sees (mesopic colour, brightness, acuity), or a filmic or gamma 2.2 curve"),
    k("tonemap.display_peak_cd_m2",     Range(1.0, 10000.0),                   "night-vision: the display's white luminance, cd/m²"),
    e("tonemap.exposure_ev",            Range(-40.0, 40.0),                    "filmic and gamma: fixed exposure, EV (scale 2^EV per cd/m²); unset = automatic from the adaptation luminance", "-3.0"),
];

/// What `allowed` allows, as errors and the default file say it.
pub(super) fn describe(allowed: Allowed) -> String {
    match allowed {
        Range(lo, hi) if hi > 1e18 => format!("{lo}..={}", "2^63-1"),
        Range(lo, hi) => format!("{lo}..={hi}"),
        Bool => "true or false".into(),
        Choice(c) => c
            .iter()
            .map(|s| format!("\"{s}\""))
            .collect::<Vec<_>>()
            .join(" or "),
        Table => "list of tables".into(),
    }
}

/// The value at a dotted key.
pub(super) fn lookup<'a>(value: &'a toml::Value, key: &str) -> Option<&'a toml::Value> {
    key.split('.').try_fold(value, |v, part| v.get(part))
}
