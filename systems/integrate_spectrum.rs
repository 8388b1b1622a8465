//! Reads `Psf::mono`, `Optics` and (exact mode) `ApertureGrid`; writes `Psf::rgb`, the colour PSF whose
//! luminance sums to 1.
//!
//! Scaled mode (default; Ritschel et al. 2009): RGB = M·Σᵢ wᵢ sᵢ² F₀(sᵢ x), sᵢ = λ₀/λᵢ (see `chromatic`).
//! Exact mode: for each wavelength the field is rebuilt with λᵢ in the defocus phase and transformed by the
//! centred scaled DFT with α = λ₀/λᵢ (see `czt`), which lands directly on the reference angular grid:
//! F_λ[K] = α²|Y[K]|²/(N² Σ|P|²), zero beyond the aperture's Nyquist angle (|K|·α > N/2).

use bevy_ecs::prelude::*;

use crate::aperture::{ApertureGrid, phase_coefficient, write_field};
use crate::config::{Chromatic, ImageMode};
use crate::psf::{Optics, Psf, PsfPlans, normalise_luminance};

/// The colour PSF of this frame.
pub fn integrate_spectrum(
    optics: Res<Optics>,
    grid: Res<ApertureGrid>,
    mut plans: ResMut<PsfPlans>,
    mut psf: ResMut<Psf>,
) {
    if optics.mono_only {
        return;
    }
    let Psf { mono, rgb, .. } = &mut *psf;
    match optics.chromatic {
        // Normalised inside (folded into the wavelength weights).
        Chromatic::Scaled => plans.scaled.integrate(mono, rgb),
        Chromatic::Exact => {
            exact(&optics, &grid, &mut plans, rgb);
            normalise_luminance(rgb, optics.xyz_to_rgb);
        }
    }
}

fn exact(optics: &Optics, grid: &ApertureGrid, plans: &mut PsfPlans, rgb: &mut [Vec<f32>; 3]) {
    let g = grid.geometry;
    let n = g.n;
    let c = (n / 2) as f64;
    let power: f64 = grid
        .transmission
        .iter()
        .map(|&t| f64::from(t) * f64::from(t))
        .sum();
    let PsfPlans {
        exact,
        work,
        phase_x,
        phase_y,
        xyz,
        ..
    } = plans;
    for plane in xyz.iter_mut() {
        plane.fill(0.0);
    }
    if power <= 0.0 {
        for plane in rgb.iter_mut() {
            plane.fill(0.0);
        }
        return;
    }
    let replace = optics.user_image.is_some() && optics.image_mode == ImageMode::Replace;
    let phase_radius = if replace {
        0.5 * g.width_mm
    } else {
        0.5 * grid.pupil_diameter_mm
    };
    for (sample, dft) in optics.samples.iter().zip(exact.iter_mut()) {
        // The field at this wavelength: λ in the defocus phase.
        let rim = optics
            .rim_phase_rad
            .map(|rim| (rim, optics.reference_nm, phase_radius));
        let a = phase_coefficient(grid.defocus_d, sample.nm, rim);
        work.fill(Default::default());
        write_field(&g, &grid.transmission, a, grid.bbox, phase_x, phase_y, work);
        dft.transform(work);
        let alpha = dft.alpha;
        let scale = (alpha * alpha / (n as f64 * n as f64 * power)) as f32;
        let band = |k: usize| (k as f64 - c).abs() * alpha <= c;
        let w = sample.xyz.as_vec3();
        for r in 0..n {
            if !band(r) {
                continue;
            }
            for col in 0..n {
                if band(col) {
                    let v = work[r * n + col].norm_sqr() * scale;
                    xyz[0][r * n + col] += w.x * v;
                    xyz[1][r * n + col] += w.y * v;
                    xyz[2][r * n + col] += w.z * v;
                }
            }
        }
    }
    let m = optics.xyz_to_rgb.as_mat3();
    for i in 0..n * n {
        let v = m * glam::Vec3::new(xyz[0][i], xyz[1][i], xyz[2][i]);
        rgb[0][i] = v.x;
        rgb[1][i] = v.y;
        rgb[2][i] = v.z;
    }
}
