//! Reads the `Pupil`, the `Eyelid`s and every particle (`StaticParticle`, `LensParticle`,
//! `VitreousParticle`); writes `WidePsf`.
//!
//! The model is [`crate::psf::wide`]: every particle inside the open pupil (inside the pupil disc and not
//! under a lid) adds its own Airy pattern beyond the near field's taper, the pupil its rim's and the lens
//! fibres the halo. [`make_wide_fill`] makes the fill up to the CIE 180 function once, on frame 0, in
//! both the frame and the skip schedule (so a resumed run makes the same fill).

use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemParam;

use crate::aperture::open_area_mm2;
use crate::eye::components::{Eyelid, LensParticle, Pupil, StaticParticle, VitreousParticle};
use crate::psf::WidePsf;
use crate::psf::scatterers::{RadiusBins, Scatterer, SortedDiscs};

/// The parts that scatter into the wide part: the one pupil, the lids and every particle.
#[derive(SystemParam)]
pub struct ScatteringParts<'w, 's> {
    pupil: Option<Single<'w, 's, &'static Pupil>>,
    lids: Query<'w, 's, &'static Eyelid>,
    statics: Query<'w, 's, &'static StaticParticle>,
    lens: Query<'w, 's, &'static LensParticle>,
    vitreous: Query<'w, 's, &'static VitreousParticle>,
}

impl ScatteringParts<'_, '_> {
    /// Every particle inside the open pupil, summed into radius bins and listed one per bin in `out`;
    /// returns the pupil radius and the pupil's area open between the lids, mm and mm². The static
    /// particles are read from `statics`, made from them the first time (they never move) and again if
    /// their count changes.
    fn collect(
        &self,
        statics: &mut SortedDiscs,
        bins: &mut RadiusBins,
        out: &mut Vec<Scatterer>,
    ) -> (f64, f64) {
        let radius = self.pupil.as_ref().map_or(0.0, |p| 0.5 * p.diameter_mm);
        let (upper, lower) = Eyelid::edges(self.lids.iter());
        let (top, bottom) = (
            upper.unwrap_or(f64::INFINITY),
            lower.unwrap_or(f64::NEG_INFINITY),
        );
        let open = |c: glam::DVec2| c.length() < radius && c.y < top && c.y > bottom;
        if statics.made_from != Some(self.statics.iter().len()) {
            *statics = SortedDiscs::new(
                self.statics
                    .iter()
                    .map(|p| (p.centre_mm, p.radius_mm, p.transmittance)),
            );
        }
        statics.add_open(bins, radius, top, bottom);
        let lens = self
            .lens
            .iter()
            .filter(|p| open(p.centre_mm))
            .map(|p| Scatterer::disc(p.radius_mm, p.transmittance));
        let vitreous = self
            .vitreous
            .iter()
            .filter(|p| open(p.centre_mm))
            .map(|p| Scatterer::disc(p.projected_radius_mm, p.transmittance));
        lens.chain(vitreous).for_each(|s| bins.add(s));
        bins.drain_into(out);
        (radius, open_area_mm2(radius, upper, lower))
    }
}

/// Makes the CIE fill from the eye's parts, once (the first frame it runs).
pub fn make_wide_fill(mut wide: ResMut<WidePsf>, parts: ScatteringParts) {
    let WidePsf {
        model,
        fill,
        bins,
        scatterers,
        statics,
        ..
    } = &mut *wide;
    let Some(model) = model.as_ref() else {
        return;
    };
    if fill.is_some() {
        return;
    }
    // From the parts alone (the aperture is not drawn in a skipped frame).
    let (radius, open_mm2) = parts.collect(statics, bins, scatterers);
    let mut modelled = vec![0.0; model.axis.n];
    model.structures(3, scatterers, radius, open_mm2, true, &mut modelled);
    *fill = Some(model.fill(&modelled));
}

/// Sums this frame's wide part.
pub fn sum_wide_scatter(mut wide: ResMut<WidePsf>, parts: ScatteringParts) {
    let WidePsf {
        model,
        fill,
        frame,
        bins,
        scatterers,
        statics,
    } = &mut *wide;
    let (Some(model), Some(fill)) = (model.as_ref(), fill.as_ref()) else {
        return;
    };
    let (radius, open_mm2) = parts.collect(statics, bins, scatterers);
    model.frame(scatterers, radius, open_mm2, fill, frame);
}
