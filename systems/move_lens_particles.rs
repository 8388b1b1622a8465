//! Reads `LensGrid`; writes each `LensParticle`'s centre: the particles ride the deforming grid.
//!
//! Each particle keeps its cell (i, j) and bilinear coordinates (u, v) from spawn; its centre is the
//! bilinear blend of the cell's four current node positions, x = (1−u)(1−v)·x₀₀ + u(1−v)·x₀₁ + (1−u)v·x₁₀ + uv·x₁₁.

use bevy_ecs::prelude::*;
use glam::DVec2;

use crate::eye::components::{LensGrid, LensParticle};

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

/// Re-projects every lens particle from the grid.
pub fn move_lens_particles(grids: Query<&LensGrid>, mut particles: Query<&mut LensParticle>) {
    let Some(grid) = grids.iter().next() else {
        return;
    };
    for mut particle in &mut particles {
        let centre = bilinear_position_mm(grid, particle.cell, particle.uv);
        particle.centre_mm = centre;
    }
}
