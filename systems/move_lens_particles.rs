//! Reads `LensGrid`; writes each `LensParticle`'s centre: the particles ride the deforming grid.
//!
//! The model is [`crate::dynamics::lens::bilinear_position_mm`].

use bevy_ecs::prelude::*;

use crate::dynamics::lens::bilinear_position_mm;
use crate::eye::components::{LensGrid, LensParticle};

/// Re-projects every lens particle from the grid.
pub fn move_lens_particles(
    grid: Option<Single<&LensGrid>>,
    mut particles: Query<&mut LensParticle>,
) {
    let Some(grid) = grid else {
        return;
    };
    let grid: &LensGrid = &grid;
    for mut particle in &mut particles {
        let centre = bilinear_position_mm(grid, particle.cell, particle.uv);
        particle.centre_mm = centre;
    }
}
