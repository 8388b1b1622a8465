//! The pupil: adaptation to the field luminance, the mean diameter it sets, and hippus.
//!
//! Physics (Ritschel et al. 2009, *Temporal Glare*, Computer Graphics Forum 28(2)):
//! - Adaptation: the adapted luminance follows the field luminance in log₁₀ space with a first-order lag,
//!   a = log₁₀ L_a, da/dt = (log₁₀ L − a)/τ, τ = `constrict_time_s` when the field is brighter than the
//!   adapted state (the pupil constricts) and `dilate_time_s` when darker; integrated exactly over each
//!   frame (constant input within a frame), so a step is 95 % done after 3τ.
//! - Mean diameter, Moon & Spencer 1944 (Ritschel et al. Eq. 2): p = 4.9 − 3 tanh(0.4 (log₁₀ L_a + 1)) mm;
//!   or Frisvad's 2019 refit p = 9 − 2.5 (1 + tanh(0.4 (ln(L_a π/10) + 0.5))) mm.
//! - Hippus (Ritschel et al. Eq. 1): h = p + A·n(x)·(p_max/p)·√(1 − p/p_max), p_max = 9 mm, n the unit-SD
//!   3-octave sparse convolution noise and A = `hippus_amplitude_mm`. The paper writes n(t/p); this crate
//!   integrates the argument, dx/dt = s/p (s = `hippus_speed_mm_per_s`), which equals s·t/p for a constant
//!   p but does not jump when p changes during adaptation (s·t/p would race through the noise at large t).
//! - Latency: the reflex acts on the field luminance of `latency_s` ago (a pure delay before the lag). Most
//!   studies put the light reflex's latency at 0.2–0.3 s (the review of Feinberg & Podolak 1965, "Latency
//!   of pupillary reflex to light stimulation and its relationship to aging"); the default is 0.25 s. The
//!   same delay is used for dilation.
//! - Bounded constriction: the mean diameter shrinks at most `max_constriction_mm_s` per second. A young
//!   eye's primary contraction to a flash runs at 5.48 mm/s (Gradle & Eisendraht 1923, filmed at constant
//!   speed), the default bound 5.5 mm/s.
//! - The diameter is clamped to 1.5..=9 mm.

use crate::config::PupilModel;
use crate::eye::components::Pupil;
use crate::eye::params::PupilParams;

/// Largest pupil diameter in mm (p_max of Eq. 1).
pub const PUPIL_MAX_MM: f64 = 9.0;
/// Smallest pupil diameter in mm.
pub const PUPIL_MIN_MM: f64 = 1.5;

/// Moon & Spencer's mean pupil diameter in mm for an adaptation luminance in cd/m² (Ritschel et al. Eq. 2).
pub fn moon_spencer_mm(luminance_cd_m2: f64) -> f64 {
    4.9 - 3.0 * (0.4 * (luminance_cd_m2.log10() + 1.0)).tanh()
}

/// Frisvad's 2019 refit of the mean pupil diameter in mm for a luminance in cd/m².
pub fn frisvad_2019_mm(luminance_cd_m2: f64) -> f64 {
    PUPIL_MAX_MM
        - 2.5 * (1.0 + (0.4 * ((luminance_cd_m2 * std::f64::consts::PI * 0.1).ln() + 0.5)).tanh())
}

/// The mean pupil diameter in mm for a model and luminance, clamped to 1.5..=9.
pub fn mean_diameter_mm(model: PupilModel, luminance_cd_m2: f64) -> f64 {
    let p = match model {
        PupilModel::MoonSpencer => moon_spencer_mm(luminance_cd_m2),
        PupilModel::Frisvad2019 => frisvad_2019_mm(luminance_cd_m2),
    };
    p.clamp(PUPIL_MIN_MM, PUPIL_MAX_MM)
}

/// The hippus gain (p_max/p)·√(1 − p/p_max) of Eq. 1 for a mean diameter p in mm.
pub fn hippus_gain(p_mm: f64) -> f64 {
    (PUPIL_MAX_MM / p_mm) * (1.0 - p_mm / PUPIL_MAX_MM).max(0.0).sqrt()
}

/// Steps one pupil's adaptation and diameter over `step_s` seconds of constant field luminance.
pub fn step(pupil: &mut Pupil, params: &PupilParams, field_cd_m2: f64, step_s: f64) {
    if let Some(fixed) = params.pupil.diameter_mm {
        // Fixed pupil for measurements: no adaptation effect, no hippus.
        pupil.diameter_mm = fixed;
        pupil.mean_diameter_mm = fixed;
        return;
    }
    // Latency: the reflex sees the field of one latency ago. Each step's field enters the delay line at
    // the end of the step and leaves it once it is `latency_s` old.
    pupil.elapsed_s += step_s;
    pupil
        .pending
        .push_back((pupil.elapsed_s, field_cd_m2.log10()));
    while let Some(&(seen_s, log10)) = pupil.pending.front() {
        if seen_s > pupil.elapsed_s - params.latency_s + 1e-9 {
            break;
        }
        pupil.reflex_log10_cd_m2 = log10;
        pupil.pending.pop_front();
    }
    // Adaptation: first-order lag in log luminance, exact over the frame.
    let target = pupil.reflex_log10_cd_m2;
    let tau = if target > pupil.adapted_log10_cd_m2 {
        params.constrict_time_s
    } else {
        params.dilate_time_s
    };
    let keep = (-step_s / tau).exp();
    pupil.adapted_log10_cd_m2 = target + (pupil.adapted_log10_cd_m2 - target) * keep;
    // Mean diameter from the adapted luminance (Eq. 2), constricting no faster than the bound.
    let p = mean_diameter_mm(params.pupil.model, 10f64.powf(pupil.adapted_log10_cd_m2))
        .max(pupil.mean_diameter_mm - params.pupil.max_constriction_mm_s * step_s);
    pupil.mean_diameter_mm = p;
    // Hippus (Eq. 1): the noise argument advances at speed / p cells per second.
    pupil.hippus_phase += params.pupil.hippus_speed_mm_per_s * step_s / p;
    let unrest = if params.pupil.hippus {
        params.pupil.hippus_amplitude_mm * params.noise.sample(pupil.hippus_phase) * hippus_gain(p)
    } else {
        0.0
    };
    pupil.diameter_mm = (p + unrest).clamp(PUPIL_MIN_MM, PUPIL_MAX_MM);
}
