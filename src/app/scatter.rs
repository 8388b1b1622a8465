//! The scatter budget: how much of the light scattered out of the diffraction core each part causes.
//!
//! For each part (eyelashes with their lids, cornea, lens, vitreous, retina) the eye is built with only that
//! part, at the frame-0 pupil diameter and in focus (no refractive error, no accommodation fluctuation), and
//! its monochromatic PSF at λ₀ is computed. E_part is the PSF's energy outside the diffraction core — a
//! disc of 3 × the clear pupil's first dark ring, 3 · 1.22 λ/D radians, i.e. 3.66 L/D samples — less the
//! clear pupil's own energy there. Shares are E_part / Σ E. Ritschel et al. 2009 (Table 1, after Vos 1984)
//! give cornea 25–30 %, lens 40 %, vitreous 10 %, retina 20 %; eyelashes vary.

use crate::config::Config;
use crate::dynamics::pupil::mean_diameter_mm;
use crate::error::Error;
use crate::psf::{Psf, insert_optics};
use crate::schedule::Simulation;

/// The parts of the budget, in print order.
pub const PARTS: [&str; 5] = ["eyelashes", "cornea", "lens", "vitreous", "retina"];

/// One row of the budget.
#[derive(Clone, Debug, PartialEq)]
pub struct BudgetRow {
    /// Part name.
    pub part: &'static str,
    /// Energy outside the core with only this part, less the clear pupil's (fraction of the PSF).
    pub scattered: f64,
    /// Share of the sum over parts, 0..=1.
    pub share: f64,
}

/// The config with only `part` present (None: the clear pupil), fixed pupil, in focus.
pub fn part_config(base: &Config, part: Option<&str>) -> Config {
    let mut c = base.clone();
    let diameter = base
        .pupil
        .diameter_mm
        .unwrap_or_else(|| mean_diameter_mm(base.pupil.model, base.adaptation.luminance_cd_m2));
    c.pupil.diameter_mm = Some(diameter);
    c.eye.refractive_error_d = 0.0;
    c.lens.lf_amplitude_d = 0.0;
    c.lens.hf_amplitude_d = 0.0;
    c.lids.enabled = part == Some("eyelashes") && base.lids.enabled;
    c.lashes.enabled = part == Some("eyelashes") && base.lashes.enabled;
    c.cornea.enabled = part == Some("cornea") && base.cornea.enabled;
    c.lens.enabled = part == Some("lens") && base.lens.enabled;
    c.vitreous.enabled = part == Some("vitreous") && base.vitreous.enabled;
    c.retina.enabled = part == Some("retina") && base.retina.enabled;
    c
}

/// Energy of the frame-0 mono PSF outside the core radius `core_px` (samples) for `config`.
pub fn energy_outside(config: &Config, core_px: f64) -> Result<f64, Error> {
    let mut sim = Simulation::new(config);
    insert_optics(&mut sim.world, config, true)?;
    sim.step();
    let psf = sim.world.resource::<Psf>();
    let n = psf.n;
    let c = (n / 2) as f64;
    let mut outside = 0.0;
    for r in 0..n {
        for k in 0..n {
            let d2 = (r as f64 - c).powi(2) + (k as f64 - c).powi(2);
            if d2 > core_px * core_px {
                outside += f64::from(psf.mono[r * n + k]);
            }
        }
    }
    Ok(outside)
}

/// The budget for `base`: one row per part and the core radius in samples.
pub fn scatter_budget(base: &Config) -> Result<(Vec<BudgetRow>, f64), Error> {
    let clear = part_config(base, None);
    let d = clear
        .pupil
        .diameter_mm
        .expect("part_config fixes the pupil");
    let core_px = 3.0 * 1.22 * base.aperture.width_mm / d;
    let e_clear = energy_outside(&clear, core_px)?;
    let mut rows = Vec::new();
    for part in PARTS {
        let e = energy_outside(&part_config(base, Some(part)), core_px)?;
        rows.push(BudgetRow {
            part,
            scattered: (e - e_clear).max(0.0),
            share: 0.0,
        });
    }
    let total: f64 = rows.iter().map(|r| r.scattered).sum();
    for r in &mut rows {
        r.share = if total > 0.0 {
            r.scattered / total
        } else {
            0.0
        };
    }
    Ok((rows, core_px))
}
