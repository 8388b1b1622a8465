//! The crystalline lens: accommodation micro-fluctuations driving a mass–spring grid, and the particles
//! that ride it.
//!
//! Physics (Ritschel et al. 2009, *Temporal Glare*, §4.2):
//! - Accommodation micro-fluctuation (diopters): A(t) = a_lf·n(t·f_lf/1.25) + a_hf·sin(2π f_hf t + φ).
//!   n is a unit-SD 1-octave sparse convolution noise; one noise cell per 1.25/f_lf seconds puts ≈ 96 % of
//!   its power below f_lf (the kernel's spectrum holds 95 % below 1.215 cycles per cell). f_hf is drawn once
//!   per run, uniformly in the configured band (1.3–2.1 Hz by default), φ uniformly.
//! - Accommodating lenses get rounder: the drive asks for a radial strain ε(t) = −k_ε·A(t) (k_ε =
//!   `strain_per_diopter`), i.e. each node is tied by an anchor spring to its target ε·r_rest.
//! - The grid (per unit mass): ü = −ω²(u − ε r) + κω² Σₙ wₙ (uₙ − u) − 2ζω u̇, with ω = 2π·`natural_hz`,
//!   κ = `coupling`, neighbours n the 4 edge (w = 1) and 4 diagonal (w = ½) nodes. The neighbour springs are
//!   linearised (displacements are tens of µm on a 0.6 mm spacing). Rim nodes are pinned (u = 0).
//! - Integrator: semi-implicit (symplectic) Euler with the damping taken implicitly,
//!   v ← (v + h a)/(1 + 2ζω h), u ← u + h v; the substep h is chosen so that ω_max h ≤ 0.5 with
//!   ω_max² = ω²(1 + 12κ) (the stiffest mode), so the grid cannot blow up whatever the frame rate.
//! - Defocus exported to the optics: D = −ε̄/k_ε, with ε̄ the mean radial strain of the interior nodes
//!   inside 80 % of the half-width: the grid's response, not the drive.
//! - Lens particles keep their cell (i, j) and bilinear coordinates (u, v) from spawn; a centre is the
//!   bilinear blend of the cell's four current node positions.

use std::f64::consts::TAU;

use glam::DVec2;

use crate::eye::components::{Accommodation, LensGrid};
use crate::eye::params::LensParams;

/// The accommodation drive A(t) in diopters at time `t_s`.
pub fn accommodation_drive_d(params: &LensParams, acc: &Accommodation, t_s: f64) -> f64 {
    let lens = &params.lens;
    // Slow component: band-limited noise below lf_cutoff_hz.
    let slow = lens.lf_amplitude_d * params.slow_noise.sample(t_s * lens.lf_cutoff_hz / 1.25);
    // Fast component: a sinusoid in the 1.3–2.1 Hz band.
    let fast = lens.hf_amplitude_d * (TAU * acc.hf_frequency_hz * t_s + acc.hf_phase_rad).sin();
    slow + fast
}

/// Number of integrator substeps for one frame step so that ω_max·h ≤ 0.5.
pub fn lens_substeps(params: &LensParams, step_s: f64, clock_substeps: u32) -> u32 {
    let omega = TAU * params.lens.natural_hz;
    let omega_max = omega * (1.0 + 12.0 * params.lens.coupling).sqrt();
    let needed = (omega_max * step_s / 0.5).ceil() as u32;
    needed.max(clock_substeps).max(1)
}

/// Mean radial strain of the interior nodes within 80 % of the half-width.
pub fn mean_radial_strain(grid: &LensGrid) -> f64 {
    let (mut sum, mut count) = (0.0, 0usize);
    for i in 1..grid.n - 1 {
        for j in 1..grid.n - 1 {
            let rest = grid.rest_mm(i, j);
            let r = rest.length();
            if r > 1e-9 && r < 0.8 * grid.half_width_mm {
                sum += grid.displacement_mm[i * grid.n + j].dot(rest) / (r * r);
                count += 1;
            }
        }
    }
    if count == 0 { 0.0 } else { sum / count as f64 }
}

/// One substep of length `h` (s) of the grid toward the target strain `strain`.
pub fn integrate_grid(grid: &mut LensGrid, params: &LensParams, strain: f64, h: f64) {
    let n = grid.n;
    let omega = TAU * params.lens.natural_hz;
    let k_anchor = omega * omega;
    let k_coupling = params.lens.coupling * k_anchor;
    let damping = 2.0 * params.lens.damping_ratio * omega;
    const NEIGHBOURS: [(isize, isize, f64); 8] = [
        (-1, 0, 1.0),
        (1, 0, 1.0),
        (0, -1, 1.0),
        (0, 1, 1.0),
        (-1, -1, 0.5),
        (-1, 1, 0.5),
        (1, -1, 0.5),
        (1, 1, 0.5),
    ];
    // Velocities first (from the old displacements), then positions: symplectic Euler.
    for i in 1..n - 1 {
        for j in 1..n - 1 {
            let idx = i * n + j;
            let u = grid.displacement_mm[idx];
            // Anchor spring toward the accommodation target ε·r_rest.
            let mut acc = -k_anchor * (u - strain * grid.rest_mm(i, j));
            // Linearised neighbour springs (rim neighbours are pinned at zero).
            for (di, dj, w) in NEIGHBOURS {
                let m = (i as isize + di) as usize * n + (j as isize + dj) as usize;
                acc += k_coupling * w * (grid.displacement_mm[m] - u);
            }
            // Implicit damping: unconditionally stable for any damping ratio.
            grid.velocity_mm_s[idx] = (grid.velocity_mm_s[idx] + h * acc) / (1.0 + damping * h);
        }
    }
    for i in 1..n - 1 {
        for j in 1..n - 1 {
            let idx = i * n + j;
            let v = grid.velocity_mm_s[idx];
            grid.displacement_mm[idx] += h * v;
        }
    }
}

/// Potential energy per unit mass of the grid relative to a target strain, mm²/s².
pub fn potential_energy(grid: &LensGrid, params: &LensParams, strain: f64) -> f64 {
    let n = grid.n;
    let omega = TAU * params.lens.natural_hz;
    let k_anchor = omega * omega;
    let k_coupling = params.lens.coupling * k_anchor;
    let mut e = 0.0;
    for i in 0..n {
        for j in 0..n {
            let u = grid.displacement_mm[i * n + j];
            if !grid.is_rim(i, j) {
                e += 0.5 * k_anchor * (u - strain * grid.rest_mm(i, j)).length_squared();
            }
            // Each spring once: right, up, and the two upward diagonals.
            for (di, dj, w) in [(0, 1, 1.0), (1, 0, 1.0), (1, 1, 0.5), (1, -1, 0.5)] {
                let (a, b) = (i as isize + di, j as isize + dj);
                if a >= 0 && b >= 0 && (a as usize) < n && (b as usize) < n {
                    let d: DVec2 = grid.displacement_mm[a as usize * n + b as usize] - u;
                    e += 0.5 * k_coupling * w * d.length_squared();
                }
            }
        }
    }
    e
}

/// The position in mm of bilinear coordinates `uv` in cell `(i, j)` of the grid.
pub fn bilinear_position_mm(grid: &LensGrid, (i, j): (usize, usize), uv: DVec2) -> DVec2 {
    let p00 = grid.position_mm(i, j);
    let p01 = grid.position_mm(i, j + 1);
    let p10 = grid.position_mm(i + 1, j);
    let p11 = grid.position_mm(i + 1, j + 1);
    p00 * (1.0 - uv.x) * (1.0 - uv.y)
        + p01 * uv.x * (1.0 - uv.y)
        + p10 * (1.0 - uv.x) * uv.y
        + p11 * uv.x * uv.y
}

/// Steps one lens over a frame ending at `t_s`: with `settle` (frame 0) the grid settles for 2 s under the
/// drive at `t_s`; otherwise it follows the drive over the frame's `step_s` seconds. Then the drive and
/// the exported defocus are updated.
pub fn step(
    grid: &mut LensGrid,
    acc: &mut Accommodation,
    params: &LensParams,
    settle: bool,
    t_s: f64,
    step_s: f64,
    clock_substeps: u32,
) {
    let t0 = t_s - step_s;
    if settle {
        // Frame 0: settle the grid under the drive at t = 0 (2 s held constant), so runs start without
        // a switch-on transient.
        let strain = -params.lens.strain_per_diopter * accommodation_drive_d(params, acc, t_s);
        let h = 0.5 / lens_substeps(params, 1.0, 1) as f64;
        for _ in 0..(2.0 / h).ceil() as u32 {
            integrate_grid(grid, params, strain, h);
        }
    } else if step_s > 0.0 {
        let substeps = lens_substeps(params, step_s, clock_substeps);
        let h = step_s / f64::from(substeps);
        for s in 1..=substeps {
            // Target strain at the end of the substep (accommodation contracts the lens).
            let drive = accommodation_drive_d(params, acc, t0 + h * f64::from(s));
            integrate_grid(grid, params, -params.lens.strain_per_diopter * drive, h);
        }
    }
    acc.drive_d = accommodation_drive_d(params, acc, t_s);
    acc.defocus_d = if params.lens.strain_per_diopter > 0.0 {
        -mean_radial_strain(grid) / params.lens.strain_per_diopter
    } else {
        acc.drive_d
    };
}
