//! The scatter budget: how much of the light scattered out of the diffraction core each part causes.
//!
//! For each part (eyelashes with their lids, cornea, lens, vitreous, retina) the eye is built with only that
//! part, at the frame-0 pupil diameter and in focus (no refractive error, no accommodation fluctuation), and
//! its monochromatic PSF at λ₀ is computed. E_part is the PSF's energy outside the diffraction core — a
//! disc of 3 × the clear pupil's first dark ring, 3 · 1.22 λ/D radians, i.e. 3.66 L/D samples — less the
//! clear pupil's own energy there; with the wide part on, the near field is tapered and weighted by its
//! share and each part's own diffraction beyond the grid's window is added (the CIE fill is left out: it
//! is no part's). Shares are E_part / Σ E. Ritschel et al. 2009 (Table 1, after Vos 1984)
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

/// Energy of the frame-0 mono PSF outside the core radius `core_px` (samples) for `config`. With the
/// wide part on, the near field is tapered and weighted by its share and the structures' wide part (their
/// own diffraction beyond the grid's window, not the CIE fill) is added: the light each part scatters
/// at any angle.
pub fn energy_outside(config: &Config, core_px: f64) -> Result<f64, Error> {
    let mut sim = Simulation::new(config);
    insert_optics(&mut sim.world, config, true)?;
    sim.step();
    let psf = sim.world.resource::<Psf>();
    let wide = sim.world.resource::<crate::psf::WidePsf>();
    let n = psf.n;
    let (near, weight, structures) = match wide.model.as_ref() {
        Some(model) => (
            crate::psf::radial::tapered(&psf.mono, n, psf.degrees_per_pixel, model.taper_deg),
            // The near field's share without the CIE fill (no part's light).
            (1.0 - wide.frame.structures[3]).max(0.0),
            wide.frame.structures[3],
        ),
        None => (psf.mono.clone(), 1.0, 0.0),
    };
    let c = (n / 2) as f64;
    let mut outside = 0.0;
    for r in 0..n {
        for k in 0..n {
            let d2 = (r as f64 - c).powi(2) + (k as f64 - c).powi(2);
            if d2 > core_px * core_px {
                outside += f64::from(near[r * n + k]);
            }
        }
    }
    Ok(weight * outside + structures)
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

/// The default eye's composite PSF against the CIE 180 function: the luminance profile averaged over
/// frames, on the wide model's axis.
#[derive(Clone, Debug)]
pub struct Calibration {
    /// The radial axis, degrees.
    pub axis: crate::psf::radial::LogAxis,
    /// The composite's mean azimuthal luminance profile, sr⁻¹.
    pub profile: Vec<f64>,
    /// The normalised CIE 180 GSF on the axis, sr⁻¹.
    pub cie: Vec<f64>,
    /// The CIE fill F on the axis, sr⁻¹ (what the modelled parts do not scatter).
    pub fill: Vec<f64>,
    /// The wide model (for its integrals).
    pub model: crate::psf::wide::WideModel,
    /// Frames averaged.
    pub frames: usize,
}

impl Calibration {
    /// The composite's energy fraction beyond `theta_deg`.
    pub fn energy_beyond(&self, theta_deg: f64) -> f64 {
        self.beyond(&self.profile, theta_deg)
    }

    /// The CIE function's energy fraction beyond `theta_deg` on the same axis.
    pub fn cie_beyond(&self, theta_deg: f64) -> f64 {
        self.beyond(&self.cie, theta_deg)
    }

    fn beyond(&self, f: &[f64], theta_deg: f64) -> f64 {
        let masked: Vec<f64> = f
            .iter()
            .enumerate()
            .map(|(j, &v)| {
                if self.axis.value(j) >= theta_deg {
                    v
                } else {
                    0.0
                }
            })
            .collect();
        self.model.integrate(&masked)
    }

    /// The share of the composite's density at `theta_deg` that is the CIE fill (the rest is modelled).
    pub fn fill_share(&self, theta_deg: f64) -> f64 {
        self.axis.interpolate(&self.fill, theta_deg) / self.at(theta_deg).max(f64::MIN_POSITIVE)
    }

    /// The composite's density at `theta_deg`, sr⁻¹ (interpolated).
    pub fn at(&self, theta_deg: f64) -> f64 {
        self.axis.interpolate(&self.profile, theta_deg)
    }
}

/// Runs `config` for `seconds` and averages the composite PSF's azimuthal luminance profile.
pub fn calibrate(config: &Config, seconds: f64) -> Result<Calibration, Error> {
    let mut config = config.clone();
    config.optics.wide_scatter = true;
    let mut sim = Simulation::new(&config);
    insert_optics(&mut sim.world, &config, false)?;
    let frames = (seconds * config.run.fps).round().max(1.0) as usize;
    let mut sum: Option<Vec<f64>> = None;
    for _ in 0..frames {
        sim.step();
        let psf = sim.world.resource::<Psf>();
        let wide = sim.world.resource::<crate::psf::WidePsf>();
        let model = wide.model.as_ref().expect("wide scatter is on");
        let xyz_to_rgb = sim.world.resource::<crate::psf::Optics>().xyz_to_rgb;
        let luminance = crate::psf::luminance_plane(&psf.rgb, xyz_to_rgb);
        let profile = crate::psf::wide_maps::composite_profile(
            model,
            &wide.frame,
            3,
            &luminance,
            psf.n,
            psf.degrees_per_pixel,
        );
        match &mut sum {
            Some(s) => s.iter_mut().zip(&profile).for_each(|(a, b)| *a += b),
            None => sum = Some(profile),
        }
    }
    let wide = sim.world.resource::<crate::psf::WidePsf>();
    let model = wide.model.clone().expect("wide scatter is on");
    let profile: Vec<f64> = sum
        .unwrap_or_default()
        .iter()
        .map(|v| v / frames as f64)
        .collect();
    let cie = (0..model.axis.n)
        .map(|j| model.gsf.density_sr(model.axis.value(j)))
        .collect();
    let fill = wide
        .fill
        .as_ref()
        .map_or_else(|| vec![0.0; model.axis.n], |f| f.density.clone());
    Ok(Calibration {
        axis: model.axis.clone(),
        profile,
        cie,
        fill,
        model,
        frames,
    })
}
