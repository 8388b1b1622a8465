//! The lids and lashes in the config. Allowed values are stated once, in [`super::KEYS`].

use serde::{Deserialize, Serialize};

/// Eyelids: positions of their edges and their motions.
///
/// Lid edges are heights in the pupil plane in mm, + up, 0 at the pupil centre.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LidsConfig {
    /// Lids on or off (off: never in the aperture, never move). Default true.
    pub enabled: bool,
    /// Upper lid edge when open, in mm. Default 4.6.
    pub open_upper_mm: f64,
    /// Lower lid edge when open, in mm. Default -5.2.
    pub open_lower_mm: f64,
    /// Height where the closed lids meet, in mm, between the open edges; at or below -4.5 the closed upper
    /// lid covers any pupil (the lower lid rises only from `open_lower_mm` to here). Default -4.8.
    pub closed_mm: f64,
    /// Mean spontaneous blink rate (Poisson) per minute (*choose*). Default 15.
    pub blink_rate_per_min: f64,
    /// Range of a blink's closing-and-opening time in s [min, max]. Default [0.15, 0.35].
    pub blink_duration_s: [f64; 2],
    /// Share of a blink spent closing (closing is faster than opening). Default 0.35.
    pub blink_close_share: f64,
    /// Mean squint rate (Poisson) per minute (*choose*). Default 0.5.
    pub squint_rate_per_min: f64,
    /// Range of how long a squint is held, in s [min, max]. Default [1, 4].
    pub squint_hold_s: [f64; 2],
    /// Closure of a squint (0 open, 1 closed). Default 0.45.
    pub squint_closure: f64,
    /// Time to go into and out of a squint, in s. Default 0.3.
    pub squint_ramp_s: f64,
    /// Flinch when the field luminance jumps up by more than this many decades between frames. Default 1.
    pub flinch_threshold_decades: f64,
    /// Closure at a flinch's peak; 0 disables flinches. Default 0.6.
    pub flinch_closure: f64,
    /// Duration of a flinch (fast close, slower reopen) in s. Default 0.3.
    pub flinch_duration_s: f64,
}

impl Default for LidsConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            open_upper_mm: 4.6,
            open_lower_mm: -5.2,
            closed_mm: -4.8,
            blink_rate_per_min: 15.0,
            blink_duration_s: [0.15, 0.35],
            blink_close_share: 0.35,
            squint_rate_per_min: 0.5,
            squint_hold_s: [1.0, 4.0],
            squint_closure: 0.45,
            squint_ramp_s: 0.3,
            flinch_threshold_decades: 1.0,
            flinch_closure: 0.6,
            flinch_duration_s: 0.3,
        }
    }
}

/// Eyelashes on both lids.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LashesConfig {
    /// Lashes on or off. Default true.
    pub enabled: bool,
    /// Lashes on the upper lid. Default 40.
    pub upper: u32,
    /// Lashes on the lower lid. Default 15.
    pub lower: u32,
    /// Range of the visible length of a lash in mm [min, max]. Default [1.5, 3].
    pub length_mm: [f64; 2],
    /// Lash width in mm. Default 0.08.
    pub width_mm: f64,
    /// Curvature of a lash in 1/mm (how fast its direction turns along it). Default 0.15.
    pub curvature_per_mm: f64,
    /// Spread of lash directions around the vertical in degrees. Default 25.
    pub spread_deg: f64,
    /// Half-width of the lid margin that carries lashes, in mm. Default 6.
    pub half_span_mm: f64,
}

impl Default for LashesConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            upper: 40,
            lower: 15,
            length_mm: [1.5, 3.0],
            width_mm: 0.08,
            curvature_per_mm: 0.15,
            spread_deg: 25.0,
            half_span_mm: 6.0,
        }
    }
}
