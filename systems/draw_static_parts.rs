//! Reads `Optics`, `LensFibre` and `StaticParticle` (cornea, retina); writes `ApertureGrid::static_map`
//! once (the static parts never move, so they are drawn a single time and multiplied in every frame).
//!
//! Lens fibres are radial strips: a sample at polar (r, θ) sees fibre j (angle φⱼ, width w, radii
//! [r_in, r_out]) at distance r·|sin(θ − φⱼ)| from its centre line and r·cos(θ − φⱼ) along it; the
//! profile is `aperture::fibre_opacity`, the ends are anti-aliased ramps. Fibres are searched by angle
//! (sorted), so each sample checks only the fibres that can reach it.

use bevy_ecs::prelude::*;

use crate::aperture::{ApertureGrid, coverage, fibre_opacity, multiply_disc};
use crate::config::ImageMode;
use crate::eye::components::{LensFibre, StaticParticle};
use crate::psf::Optics;

/// Draws the static parts into the grid's static map, once.
pub fn draw_static_parts(
    optics: Res<Optics>,
    mut grid: ResMut<ApertureGrid>,
    fibres: Query<&LensFibre>,
    particles: Query<&StaticParticle>,
) {
    if grid.static_ready {
        return;
    }
    let ApertureGrid {
        geometry,
        static_map,
        static_ready,
        ..
    } = &mut *grid;
    let geometry = *geometry;
    let n = geometry.n;
    static_map.fill(1.0);
    if let Some(image) = &optics.user_image {
        static_map.copy_from_slice(image);
        if optics.image_mode == ImageMode::Replace {
            *static_ready = true;
            return;
        }
    }
    draw_fibres(
        &geometry,
        static_map,
        &fibres.iter().cloned().collect::<Vec<_>>(),
    );
    let full = [0, n, 0, n];
    for p in &particles {
        multiply_disc(
            &geometry,
            static_map,
            full,
            p.centre_mm,
            p.radius_mm,
            p.transmittance,
        );
    }
    *static_ready = true;
}

/// Multiplies the radial fibres into `t` over the whole grid.
pub fn draw_fibres(geometry: &crate::aperture::GridGeometry, t: &mut [f32], fibres: &[LensFibre]) {
    if fibres.is_empty() {
        return;
    }
    let tau = std::f64::consts::TAU;
    let mut sorted: Vec<LensFibre> = fibres.to_vec();
    for f in &mut sorted {
        f.angle_rad = f.angle_rad.rem_euclid(tau);
    }
    sorted.sort_by(|a, b| a.angle_rad.total_cmp(&b.angle_rad));
    let angles: Vec<f64> = sorted.iter().map(|f| f.angle_rad).collect();
    let dx = geometry.spacing_mm();
    let reach_mm = sorted
        .iter()
        .map(|f| f.width_mm.max(2.0 * dx))
        .fold(0.0, f64::max)
        / 2.0
        + dx;
    let r_min = sorted
        .iter()
        .map(|f| f.inner_mm)
        .fold(f64::INFINITY, f64::min)
        - dx;
    let r_max = sorted.iter().map(|f| f.outer_mm).fold(0.0, f64::max) + dx;
    let n = geometry.n;
    let count = sorted.len();
    for row in 0..n {
        for col in 0..n {
            let p = geometry.position_mm(row, col);
            let r = p.length();
            if r < r_min.max(1e-9) || r > r_max {
                continue;
            }
            let theta = p.y.atan2(p.x).rem_euclid(tau);
            // Fibres whose strip can reach this sample lie within this angle of θ.
            let limit = (reach_mm / r).min(1.0).asin();
            let start = angles.partition_point(|&a| a < theta);
            let mut keep = 1.0f64;
            for dir in [-1isize, 1] {
                let first = if dir < 0 {
                    start as isize - 1
                } else {
                    start as isize
                };
                for step in 0..count as isize {
                    let j = (first + dir * step).rem_euclid(count as isize) as usize;
                    let mut dtheta = theta - angles[j];
                    dtheta -= tau * (dtheta / tau).round();
                    if dtheta.abs() > limit {
                        break;
                    }
                    let f = &sorted[j];
                    let along = r * dtheta.cos();
                    let across = (r * dtheta.sin()).abs();
                    let ends =
                        coverage((along - f.inner_mm) / dx) * coverage((f.outer_mm - along) / dx);
                    keep *= 1.0 - ends * fibre_opacity(across / dx, f.width_mm / dx, f.opacity);
                }
            }
            t[row * n + col] *= keep as f32;
        }
    }
}
