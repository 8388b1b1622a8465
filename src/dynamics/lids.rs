//! The eyelids: spontaneous blinks, squints and flinches as one closure of both lids.
//!
//! Motion model (rates and shapes are this crate's choices, all configurable; blink durations after the
//! literature's 100–400 ms):
//! - Spontaneous blinks are a Poisson process (`blink_rate_per_min`); each lasts a duration drawn
//!   uniformly in `blink_duration_s` (100–400 ms in the literature), closing for `blink_close_share` of it
//!   and reopening for the rest (closing is faster). Closure c(τ) is a smoothstep up, then down.
//! - Squints (Poisson, `squint_rate_per_min`): ramp to `squint_closure` in `squint_ramp_s`, hold for a time
//!   drawn in `squint_hold_s`, ramp back.
//! - Flinch: when the field luminance rises by more than `flinch_threshold_decades` between two frames, a
//!   fast partial closure to `flinch_closure` (closing in 30 % of `flinch_duration_s`).
//! - One action at a time; an event that falls due during another starts when that one ends (a flinch
//!   interrupts a squint). Lid edges: upper = open_upper + c·(closed − open_upper), lower = open_lower +
//!   c·(closed − open_lower): at c = 1 both edges meet at `closed_mm`.

use rand::RngExt;
use rand_distr::{Distribution, Exp};

use crate::config::LidsConfig;
use crate::eye::components::{LidAction, LidSide};
use crate::eye::resources::LidSchedule;

/// Smoothstep 3x² − 2x³ on x clamped to 0..=1.
pub fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// Closure of a close-then-open motion at normalised time τ (0..=1) that peaks at τ = `close_share`.
pub fn close_open_profile(tau: f64, close_share: f64) -> f64 {
    if tau < close_share {
        smoothstep(tau / close_share)
    } else {
        1.0 - smoothstep((tau - close_share) / (1.0 - close_share))
    }
}

/// A Poisson waiting time in s for a rate per minute (infinite for rate 0).
pub fn poisson_wait_s(rng: &mut impl rand::Rng, rate_per_min: f64) -> f64 {
    match Exp::new(rate_per_min / 60.0) {
        Ok(exp) if rate_per_min > 0.0 => exp.sample(rng),
        _ => f64::INFINITY,
    }
}

/// The closure of `action` at time `t_s`, or `None` when the action is over.
pub fn action_closure(action: LidAction, t_s: f64, lids: &LidsConfig) -> Option<f64> {
    match action {
        LidAction::Open => Some(0.0),
        LidAction::Blink {
            start_s,
            duration_s,
        } => {
            let tau = (t_s - start_s) / duration_s;
            (tau < 1.0).then(|| close_open_profile(tau, lids.blink_close_share))
        }
        LidAction::Squint {
            start_s,
            hold_s,
            closure,
        } => {
            let (ramp, t) = (lids.squint_ramp_s, t_s - start_s);
            if t >= 2.0 * ramp + hold_s {
                None
            } else if t < ramp {
                Some(closure * smoothstep(t / ramp))
            } else if t < ramp + hold_s {
                Some(closure)
            } else {
                Some(closure * (1.0 - smoothstep((t - ramp - hold_s) / ramp)))
            }
        }
        LidAction::Flinch { start_s, closure } => {
            let tau = (t_s - start_s) / lids.flinch_duration_s;
            (tau < 1.0).then(|| closure * close_open_profile(tau, 0.3))
        }
    }
}

/// Advances the lid schedule to time `t` in s (a frame of `step_s` seconds, with the field luminance going from
/// `previous_cd_m2` to `field_cd_m2`): flinches on a jump, ends a finished action, starts due events (drawn
/// from `rng`, the lid stream). Returns both lids' closure at `t`, 0 (open) to 1 (shut).
pub fn advance(
    schedule: &mut LidSchedule,
    rng: &mut impl rand::Rng,
    cfg: &LidsConfig,
    t: f64,
    step_s: f64,
    field_cd_m2: f64,
    previous_cd_m2: f64,
) -> f64 {
    // Flinch on a jump up in field luminance (interrupts anything but a blink or a flinch).
    let jump = (field_cd_m2 / previous_cd_m2).log10();
    let busy = matches!(
        schedule.action,
        LidAction::Blink { .. } | LidAction::Flinch { .. }
    );
    if cfg.flinch_closure > 0.0 && jump > cfg.flinch_threshold_decades && !busy {
        schedule.action = LidAction::Flinch {
            start_s: t,
            closure: cfg.flinch_closure,
        };
        schedule.flinches += 1;
    }
    // End a finished action.
    if action_closure(schedule.action, t, cfg).is_none() {
        schedule.action = LidAction::Open;
    }
    // Start due events when open: blinks before squints.
    if schedule.action == LidAction::Open && t >= schedule.next_blink_s {
        let start_s = schedule.next_blink_s.max(t - step_s).min(t);
        let [lo, hi] = cfg.blink_duration_s;
        let duration_s = if hi > lo {
            rng.random_range(lo..hi)
        } else {
            lo
        };
        schedule.action = LidAction::Blink {
            start_s,
            duration_s,
        };
        schedule.blinks += 1;
        schedule.next_blink_s += poisson_wait_s(rng, cfg.blink_rate_per_min);
    } else if schedule.action == LidAction::Open && t >= schedule.next_squint_s {
        let [lo, hi] = cfg.squint_hold_s;
        let hold_s = if hi > lo {
            rng.random_range(lo..hi)
        } else {
            lo
        };
        schedule.action = LidAction::Squint {
            start_s: t,
            hold_s,
            closure: cfg.squint_closure,
        };
        schedule.squints += 1;
        schedule.next_squint_s += poisson_wait_s(rng, cfg.squint_rate_per_min);
    }
    action_closure(schedule.action, t, cfg).unwrap_or(0.0)
}

/// The edge height in mm (above the pupil centre) of a lid of `side` at `closure`: the open edge moved toward
/// `closed_mm` by the closure.
pub fn edge_mm(side: LidSide, closure: f64, cfg: &LidsConfig) -> f64 {
    let (open, closed) = match side {
        LidSide::Upper => (cfg.open_upper_mm, cfg.closed_mm),
        LidSide::Lower => (cfg.open_lower_mm, cfg.closed_mm),
    };
    open + closure * (closed - open)
}
