//! Reads `Eyelid`; writes each `Eyelash`'s root: lashes ride their lid's edge.

use bevy_ecs::prelude::*;
use glam::DVec2;

use crate::eye::components::{Eyelash, Eyelid, LidSide};

/// Moves each lash's root to its lid edge plus its offset (away from the pupil).
pub fn attach_eyelashes(lids: Query<&Eyelid>, mut lashes: Query<&mut Eyelash>) {
    let edge = |side: LidSide| lids.iter().find(|l| l.side == side).map(|l| l.edge_mm);
    let (upper, lower) = (edge(LidSide::Upper), edge(LidSide::Lower));
    for mut lash in &mut lashes {
        let (Some(edge), away) = (match lash.side {
            LidSide::Upper => (upper, 1.0),
            LidSide::Lower => (lower, -1.0),
        }) else {
            continue;
        };
        let root = DVec2::new(lash.root_x_mm, edge + away * lash.root_offset_mm);
        lash.root_mm = root;
    }
}
