//! The wide part of the composite kernel: its core at the image's resolution (added to the near
//! kernel) and the rest convolved on coarser levels of the frame.
//!
//! The wide part W_c(θ) (see [`crate::psf::wide`]) reaches the whole frame, so a full-resolution kernel
//! would be as large as the frame; but it is smooth on the scale of its angle from the source, so it is
//! split by a partition of unity into:
//! - a core, at the image's own resolution in the full kernel's square (the near kernel's, widened to
//!   at least [`CORE_MIN_DEG`] where that square cannot hold the core's ramp: [`core_plan`]), added to
//!   the near kernel;
//! - a middle part out to [`MID_DEG`], on the middle level, a factor f_m coarser than the image
//!   (pixels of at most [`MID_MAX_DEG`], finer at narrow fields where the core is the near kernel;
//!   none where that is the image itself);
//! - an inner part up to [`INNER_DEG`] (at least [`INNER_PX`] of its pixels), on level 1, a whole
//!   multiple f₁ ≥ 2 f_m of the middle level (pixels of at most about 0.3°, what the halo ring needs);
//! - an outer part over the whole frame, on level 2, [`OUTER_RATIO`] f₁ coarser.
//!
//! Each split is a cos² ramp. The core's runs from the end of the near field's taper (so the taper's
//! sharp hand-over to the structures' patterns stays at full resolution) to 0.9 of the square's
//! half-width; the middle part's from 0.6 of [`MID_DEG`] over at least [`RAMP_INNER_PX`] of level 1's
//! pixels; the inner part's from 0.6 of its radius over at least 0.3 of it and at least
//! [`RAMP_OUTER_PX`] pixels of level 2. A ramp must span several pixels of the coarser side, and that
//! side's pixels must be small against the angle: a part that a level does not resolve comes out of its
//! blocks and bilinear spread smeared, against the finer side's sharp edge. Measured (ring means of a
//! point light against the direct evaluation of the same kernel): level 2 across 2 of its pixels gave
//! a dip of 12 % at the ramp's outer end, 4 gave 5 %; the core handing over to level 1's 0.3° pixels
//! at 0.5°–0.76° (before the middle level) gave 0.67–0.88 × at 0.66°–0.85° and 1.06–1.10 × at 0.5° and
//! 1.0°–1.2°, at fields of 4°, 15° and 40°; with the middle level the rings from 0.3° to 6.5° are within
//! 5 %, but for the halo ring at a 15° field (0.94 / 1.09 × at 3.3° / 3.9°, level 1's 0.3° pixels
//! smearing it; 0.90 / 0.97 before), and `tests/wide.rs` holds 0.4°–1.6° to 5 %. With c, m, i the core's, the middle part's and the inner part's ramps, the
//! weights are c·m·i, (1 − c)·m·i, (1 − m)·i and 1 − i (c·i, (1 − c)·i and 1 − i without a middle
//! level), which sum to 1 at every angle. The core keeps the steep CIE fill at 0.04°–0.5° around a
//! light as sharp as the image. On each level the bright source is summed over f × f blocks (so a
//! coarse pixel holds the light of its block; each level is made of the blocks of the one before),
//! convolved with that level's kernel (each pixel the light W·Ω of its footprint), and spread back by
//! bilinear interpolation divided by f² (which keeps the sum away from the frame's edges): level 2 onto
//! level 1, level 1 and the middle level each straight onto the image (through the middle level it
//! would be interpolated twice). The near field stays at full resolution.
//!
//! Geometry: an image pixel at distance d pixels from the source sees the angle θ = atan(d·t) with
//! t = 2 tan(φ/2)/H (a rectilinear frame of vertical field φ), and subtends Ω = t² cos³θ sr: exact for a
//! source at the frame's centre, the shift-invariant approximation elsewhere. `glare.scale` s stretches
//! the pattern: W(θ/s)/s². Each kernel pixel is sampled on an s × s grid of points (96 × 96 at the centre),
//! each point's Ω shared between the two axis samples around its θ; the taps are made once, and each
//! frame's kernel is Σ taps · W, so a frame costs a few multiply-adds per kernel pixel.

use rayon::prelude::*;

use crate::glare::blocks::{bilinear_at, blend_rows, downsample, split_downsample, upsample_add};
use crate::glare::convolve::{Convolver, FftConvolver};
use crate::psf::radial::{LogAxis, taper};

/// Smallest radius of level 1's kernel in its own pixels.
pub const INNER_PX: usize = 24;
/// Smallest angle level 1 reaches, degrees (physical, before `glare.scale`): the halo ring (about 4°) and
/// its spectral spread stay on level 1, whose pixels resolve it.
pub const INNER_DEG: f64 = 8.0;
/// Level 2 is this much coarser than level 1.
pub const OUTER_RATIO: usize = 4;
/// The inner part's ramp into level 2 spans at least this many of level 2's pixels.
pub const RAMP_OUTER_PX: f64 = 8.0;
/// The middle level's pixel at most, degrees (before `glare.scale`).
pub const MID_MAX_DEG: f64 = 0.16;
/// How far the middle level reaches, degrees (before `glare.scale`): its ramp into level 1 starts at
/// 0.6 of this, where level 1's pixels (at most 0.32°) are a sixth of the angle.
pub const MID_DEG: f64 = 3.0;
/// The core reaches at least this far, degrees (before `glare.scale`), unless the near kernel's square
/// holds its ramp into a finer middle level ([`core_plan`]): its ramp, from the end of the near field's
/// taper (0.53° on the default grid) to 0.9 of this, then spans four of the middle level's pixels.
pub const CORE_MIN_DEG: f64 = 1.35;
/// The middle level's ramp into level 1 spans at least this many of level 1's pixels.
pub const RAMP_INNER_PX: f64 = 4.0;
/// The core's ramp into the middle level spans at least this many of the middle level's pixels where
/// the near kernel's square holds it ([`core_plan`]; measured on a 600², 9° frame, worst ring of R, G,
/// B against the direct kernel: −1.0 % with 6, −4.8 % with 4).
pub const RAMP_CORE_PX: f64 = 6.0;

/// The levels' factors and the core's half-width (image pixels) for an image of `deg_per_px` degrees a
/// pixel at `glare.scale` `scale`, a near kernel of half-width `r_near` and the near field's taper
/// ending `taper_end_px` from the centre. The core's ramp runs from the taper's end to 0.9 of the core
/// and must span several of the middle level's pixels. Where the near kernel's own square holds
/// [`RAMP_CORE_PX`] of them with a middle level at least twice the image (narrow fields: pixels of
/// (0.9 r_near − taper end)/6, finer than [`MID_MAX_DEG`]), the core is the near kernel and the middle
/// level is that fine; else the middle level's pixels are [`MID_MAX_DEG`] ([`level_factors`]) and the
/// core reaches [`CORE_MIN_DEG`] (whose ramp spans about four of them). At the default 40° field
/// (0.074° a pixel at 540 lines, 0.037° at 1080) and at 15° on 600 lines the near square holds less
/// than two image pixels of such a ramp, so nothing changes there; at 9° on 600 lines the core is the
/// near kernel's 57 pixels instead of 1.35°'s 90, with a middle level of 2 image pixels (0.03°), and at
/// 3° on 720 lines 204 instead of 324 (a 409² full kernel instead of 649²), its middle level 9 image
/// pixels (0.0375°).
pub fn core_plan(
    geometry: FrameGeometry,
    deg_per_px: f64,
    level1_max_deg: f64,
    r_near: usize,
    taper_end_px: f64,
) -> ((Option<usize>, usize), usize) {
    let scale = geometry.scale;
    let (mid, f1) = level_factors(deg_per_px, scale, level1_max_deg);
    let fit = ((0.9 * r_near as f64 - taper_end_px) / RAMP_CORE_PX).floor();
    match mid {
        Some(mid) if fit >= 2.0 && (fit as usize) < mid => {
            let fine = fit as usize;
            let ratio =
                ((level1_max_deg * scale / (fine as f64 * deg_per_px)).floor() as usize).max(2);
            ((Some(fine), fine * ratio), r_near)
        }
        _ => (
            (mid, f1),
            r_near.max(geometry.pixels(CORE_MIN_DEG).ceil() as usize),
        ),
    }
}

/// The factors of the levels for an image of `deg_per_px` degrees a pixel at `glare.scale` `scale`:
/// the middle level's (None where it would be the image itself) and level 1's. Level 1 is a whole
/// multiple of the middle level, at least twice it, within `level1_max_deg` (or at most 2 ×
/// [`MID_MAX_DEG`]); without a middle level it is the coarsest factor within `level1_max_deg`.
pub fn level_factors(deg_per_px: f64, scale: f64, level1_max_deg: f64) -> (Option<usize>, usize) {
    let mid = (MID_MAX_DEG * scale / deg_per_px).floor() as usize;
    if mid >= 2 {
        let ratio = ((level1_max_deg * scale / (mid as f64 * deg_per_px)).floor() as usize).max(2);
        (Some(mid), mid * ratio)
    } else {
        (
            None,
            ((level1_max_deg * scale / deg_per_px).floor() as usize).max(1),
        )
    }
}

/// Which part of W a kernel carries (c, m, i the core's, the middle part's and the inner part's ramps).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Part {
    /// The core, at the image's resolution in the full kernel's square: c·m·i (c·i without a middle
    /// level).
    Core,
    /// The middle part (the middle level): (1 − c)·m·i.
    Mid,
    /// The inner part (level 1): (1 − m)·i ((1 − c)·i without a middle level).
    Inner,
    /// The outer part (level 2): 1 − i.
    Outer,
}

/// The partition of unity over the distance from the source, in image pixels: cos² ramps between
/// each pair of distances.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Partition {
    /// Where the core's ramp starts and ends, image pixels; None for no core.
    core_ramp: Option<(f64, f64)>,
    /// Where the middle part's ramp starts and ends; None for no middle level.
    mid_ramp: Option<(f64, f64)>,
    /// Where the inner part's ramp starts and ends.
    inner_ramp: (f64, f64),
}

impl Partition {
    /// The weight of `part` at `d` image pixels from the source.
    fn weight(&self, part: Part, d: f64) -> f64 {
        let c = self.core_ramp.map_or(0.0, |r| taper(d, r));
        let i = taper(d, self.inner_ramp);
        match (part, self.mid_ramp) {
            (Part::Core, Some(r)) => c * taper(d, r) * i,
            (Part::Core, None) => c * i,
            (Part::Mid, Some(r)) => (1.0 - c) * taper(d, r) * i,
            (Part::Mid, None) => 0.0,
            (Part::Inner, Some(r)) => (1.0 - taper(d, r)) * i,
            (Part::Inner, None) => (1.0 - c) * i,
            (Part::Outer, _) => 1.0 - i,
        }
    }
}

/// Per kernel pixel, the axis samples and weights (sr) that make its value from W.
#[derive(Clone, Debug, Default)]
struct Taps {
    /// Per kernel pixel, the start of its taps (len = pixels + 1).
    starts: Vec<u32>,
    /// (axis index, weight in sr).
    taps: Vec<(u32, f32)>,
}

/// The angle geometry of the frame: tangent per image pixel and the pattern's scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameGeometry {
    /// tan of one image pixel's angle at the centre.
    pub tan_per_px: f64,
    /// `glare.scale`.
    pub scale: f64,
}

impl FrameGeometry {
    /// The distance in image pixels from the centre at which the pattern's angle `deg` (physical,
    /// before `glare.scale`) lies: tan(deg·s)/t, the angle capped at 80°.
    pub fn pixels(&self, deg: f64) -> f64 {
        (deg * self.scale).min(80.0).to_radians().tan() / self.tan_per_px
    }
}

impl Taps {
    /// Taps of a kw × kh kernel of a level `factor` times coarser than the image.
    fn new(
        axis: &LogAxis,
        geometry: FrameGeometry,
        factor: usize,
        (kw, kh): (usize, usize),
        part: Part,
        partition: Partition,
    ) -> Self {
        let (rx, ry) = ((kw / 2) as f64, (kh / 2) as f64);
        let f = factor as f64;
        let pixels: Vec<Vec<(u32, f32)>> = (0..kw * kh)
            .into_par_iter()
            .map(|p| {
                let (dx, dy) = ((p % kw) as f64 - rx, (p / kw) as f64 - ry);
                let r = (dx * dx + dy * dy).sqrt();
                // The fill ramps in over 0.037°–0.1°, often inside the central pixels, where the
                // profile is steepest: those are sampled finely.
                let s = if r < 2.0 {
                    96
                } else if r < 6.0 {
                    8
                } else if r < 16.0 {
                    4
                } else {
                    2
                };
                let mut taps: Vec<(u32, f64)> = Vec::with_capacity(2 * s * s);
                for a in 0..s {
                    for b in 0..s {
                        let sx = dx + (b as f64 + 0.5) / s as f64 - 0.5;
                        let sy = dy + (a as f64 + 0.5) / s as f64 - 0.5;
                        let d = f * (sx * sx + sy * sy).sqrt();
                        let w_part = partition.weight(part, d);
                        if w_part <= 0.0 {
                            continue;
                        }
                        let theta_img = (d * geometry.tan_per_px).atan();
                        let cos = theta_img.cos();
                        let omega = (f * geometry.tan_per_px / s as f64).powi(2) * cos * cos * cos
                            / (geometry.scale * geometry.scale);
                        let theta = theta_img.to_degrees() / geometry.scale;
                        let x = (theta.max(1e-300).ln() - axis.ln_lo) / axis.step;
                        if x < 0.0 || x > (axis.n - 1) as f64 {
                            continue;
                        }
                        let j = (x.floor() as usize).min(axis.n - 2);
                        let fr = x - j as f64;
                        taps.push((j as u32, w_part * omega * (1.0 - fr)));
                        taps.push((j as u32 + 1, w_part * omega * fr));
                    }
                }
                taps.sort_by_key(|t| t.0);
                let mut merged: Vec<(u32, f32)> = Vec::new();
                for (j, w) in taps {
                    match merged.last_mut() {
                        Some(last) if last.0 == j => last.1 += w as f32,
                        _ => merged.push((j, w as f32)),
                    }
                }
                merged
            })
            .collect();
        let mut starts = Vec::with_capacity(pixels.len() + 1);
        let mut taps = Vec::new();
        starts.push(0);
        for p in pixels {
            taps.extend(p);
            starts.push(taps.len() as u32);
        }
        Self { starts, taps }
    }

    /// The three channels' kernels from W (their densities on the axis), in one parallel pass.
    fn kernels(&self, density: [&[f64]; 3], out: &mut [Vec<f32>; 3]) {
        let [k0, k1, k2] = out;
        k0.par_iter_mut()
            .zip(k1.par_iter_mut())
            .zip(k2.par_iter_mut())
            .enumerate()
            .for_each(|(p, ((o0, o1), o2))| {
                let (a, b) = (self.starts[p] as usize, self.starts[p + 1] as usize);
                let mut v = [0f32; 3];
                for &(j, w) in &self.taps[a..b] {
                    for (v, d) in v.iter_mut().zip(density) {
                        *v += d[j as usize] as f32 * w;
                    }
                }
                (*o0, *o1, *o2) = (v[0], v[1], v[2]);
            });
    }
}

/// One coarse level: its factor, size, kernel and buffers.
pub struct WideLevel {
    /// Image pixels per coarse pixel.
    pub factor: usize,
    /// Coarse width and height.
    pub size: (usize, usize),
    /// Kernel width and height.
    pub kernel_size: (usize, usize),
    taps: Taps,
    convolver: LevelConvolver,
    kernels: [Vec<f32>; 3],
    image: [Vec<f32>; 3],
    out: [Vec<f32>; 3],
    /// Per channel, per coarse row, the sum of its image rows (ch × the finer grid's width).
    rows: [Vec<f32>; 3],
    /// Per image column, its two coarse columns and the weight of the second (for [`upsample_add`]).
    columns: Vec<(usize, usize, f32)>,
}

enum LevelConvolver {
    Square(Convolver),
    Rect(FftConvolver),
}

impl WideLevel {
    /// This level's kernels for the frame's wide densities (R, G, B on the axis).
    pub fn kernels(&mut self, density: [&[f64]; 3]) {
        self.taps.kernels(density, &mut self.kernels);
    }
}

/// The wide part's core: its light within the near kernel's square, at the image's resolution (the
/// composite adds it to the near kernel).
pub struct WideCore {
    /// Kernel side, the near kernel's 2r + 1.
    pub side: usize,
    taps: Taps,
    /// This frame's core kernels (R, G, B), side², each pixel W·Ω over its footprint times c·i.
    pub kernels: [Vec<f32>; 3],
}

/// The wide part for frames of fw × fh (margin included): its core and its coarse levels.
pub struct WideLevels {
    /// The coarse levels, finest first: the middle level (where there is one), level 1 (inner) and
    /// level 2 (outer). Each is a whole factor coarser than the one before.
    pub levels: Vec<WideLevel>,
    /// The core (None when the full kernel is a single pixel).
    pub core: Option<WideCore>,
}

/// What [`WideLevels::new`] plans: the levels' factors and the core.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelPlan {
    /// The middle level's factor (None: no middle level) and level 1's, a whole multiple of it; see
    /// [`level_factors`].
    pub factors: (Option<usize>, usize),
    /// The full kernel's half-width, image pixels: the core's square.
    pub core_px: usize,
    /// Where the core's ramp starts, image pixels (it ends at 0.9 of `core_px`).
    pub core_ramp_start_px: f64,
}

impl WideLevels {
    /// Plans the core within the full kernel's half-width and the levels: the middle level (if any) out
    /// to [`MID_DEG`], level 1 out to [`INNER_DEG`], level 2 [`OUTER_RATIO`] times coarser than level 1
    /// over the whole frame.
    pub fn new(
        fw: usize,
        fh: usize,
        axis: &LogAxis,
        geometry: FrameGeometry,
        plan: LevelPlan,
    ) -> Self {
        let (fm, f1) = plan.factors;
        let f1 = f1.max(1);
        let f2 = f1 * OUTER_RATIO;
        let px = |deg: f64| geometry.pixels(deg);
        let inner_fine_px = (INNER_PX.max((px(INNER_DEG) / f1 as f64).ceil() as usize) * f1) as f64;
        let ramp_start = 0.6 * inner_fine_px;
        let ramp_end = (0.9 * inner_fine_px).max(ramp_start + RAMP_OUTER_PX * f2 as f64);
        // Level 1's kernel reaches the ramp's end.
        let inner_px = (ramp_end / f1 as f64).ceil() as usize;
        let core_px = plan.core_px;
        let core_ramp = (core_px > 0).then(|| {
            let end = 0.9 * core_px as f64;
            (plan.core_ramp_start_px.min(0.8 * end), end)
        });
        // The middle level's ramp into level 1, beyond the core's and before level 1's into level 2.
        let mid_ramp = fm
            .filter(|&m| m >= 2 && m < f1 && f1 % m == 0)
            .map(|_| {
                let start = 0.6 * px(MID_DEG);
                (
                    start,
                    (0.9 * px(MID_DEG)).max(start + RAMP_INNER_PX * f1 as f64),
                )
            })
            .filter(|&(start, end)| start > core_ramp.map_or(0.0, |r| r.1) && end < ramp_start);
        let partition = Partition {
            core_ramp,
            mid_ramp,
            inner_ramp: (ramp_start, ramp_end),
        };
        let core = (core_px > 0).then(|| {
            let side = 2 * core_px + 1;
            WideCore {
                side,
                taps: Taps::new(axis, geometry, 1, (side, side), Part::Core, partition),
                kernels: [
                    vec![0f32; side * side],
                    vec![0f32; side * side],
                    vec![0f32; side * side],
                ],
            }
        });
        // (factor, part, kernel radius in the level's pixels; None: the whole frame).
        let mut chain: Vec<(usize, Part, Option<usize>)> = Vec::new();
        if let (Some(m), Some((_, end))) = (fm, mid_ramp) {
            chain.push((m, Part::Mid, Some((end / m as f64).ceil() as usize)));
        }
        chain.push((f1, Part::Inner, Some(inner_px)));
        chain.push((f2, Part::Outer, None));
        let mut levels: Vec<WideLevel> = Vec::new();
        // The finer grid each level is made from and spread back onto: the image, then the level before.
        let (mut finer_w, mut finer_h, mut finer_factor) = (fw, fh, 1usize);
        for (factor, part, radius) in chain {
            let ratio = factor / finer_factor;
            let size = (finer_w.div_ceil(ratio), finer_h.div_ceil(ratio));
            let kernel_size = match radius {
                Some(r) => (2 * r + 1, 2 * r + 1),
                None => (2 * size.0 - 1, 2 * size.1 - 1),
            };
            let taps = Taps::new(axis, geometry, factor, kernel_size, part, partition);
            let convolver = match radius {
                Some(_) => LevelConvolver::Square(Convolver::new(size.0, size.1, kernel_size.0)),
                None => {
                    LevelConvolver::Rect(FftConvolver::new_rect(size.0, size.1, kernel_size, 3))
                }
            };
            let plane = |len: usize| [vec![0f32; len], vec![0f32; len], vec![0f32; len]];
            levels.push(WideLevel {
                factor,
                size,
                kernel_size,
                taps,
                convolver,
                kernels: plane(kernel_size.0 * kernel_size.1),
                image: plane(size.0 * size.1),
                out: plane(size.0 * size.1),
                rows: plane(size.1 * finer_w),
                // Level 2 spreads onto level 1, the others onto the image.
                columns: match part {
                    Part::Outer => (0..finer_w)
                        .map(|x| bilinear_at(x, size.0, ratio))
                        .collect(),
                    _ => (0..fw).map(|x| bilinear_at(x, size.0, factor)).collect(),
                },
            });
            (finer_w, finer_h, finer_factor) = (size.0, size.1, factor);
        }
        Self { levels, core }
    }

    /// This frame's core kernels for the frame's densities (R, G, B on the axis), if there is a core.
    pub fn core_kernels(&mut self, density: [&[f64]; 3]) -> Option<&[Vec<f32>; 3]> {
        let core = self.core.as_mut()?;
        core.taps.kernels(density, &mut core.kernels);
        Some(&core.kernels)
    }

    /// Splits the AoS frame `src` (fw wide) into the planes `bright` (a pixel where `keep(pixel)`, else
    /// 0) and fills level 1's image with their blocks in the same pass
    /// ([`crate::glare::blocks::split_downsample`]: the rows are summed while they are in cache, so the
    /// full-resolution planes are not read again). Call before [`WideLevels::convolve`].
    pub fn split(
        &mut self,
        src: &[[f32; 3]],
        fw: usize,
        keep: impl Fn(&[f32; 3]) -> bool + Sync,
        bright: [&mut [f32]; 3],
    ) {
        let inner = &mut self.levels[0];
        split_downsample(
            src,
            fw,
            inner.factor,
            keep,
            bright,
            &mut inner.image,
            inner.size.0,
            &mut inner.rows,
        );
    }

    /// The wide part's convolution, for the frame's densities (R, G, B on the axis), of the bright
    /// planes whose blocks [`WideLevels::split`] put on the finest level, left on that level's grid (read
    /// it with [`WideLevels::with_row`]). Each coarser level's image is the blocks of the one before; each
    /// level's result is spread onto the one before, from the coarsest, and the composite spreads the
    /// sum onto the image as it writes its output, so the full-resolution planes are read once and
    /// written once.
    pub fn convolve(&mut self, density: [&[f64]; 3]) {
        for i in 1..self.levels.len() {
            let (finer, coarser) = self.levels.split_at_mut(i);
            let (finer, coarser) = (&finer[i - 1], &mut coarser[0]);
            let [a, b, c] = &finer.image;
            downsample(
                [a, b, c],
                finer.size.0,
                coarser.factor / finer.factor,
                &mut coarser.image,
                coarser.size,
                &mut coarser.rows,
            );
        }
        for level in self.levels.iter_mut() {
            level.kernels(density);
            let [i0, i1, i2] = &level.image;
            let [k0, k1, k2] = &level.kernels;
            let [o0, o1, o2] = &mut level.out;
            match &mut level.convolver {
                LevelConvolver::Square(c) => c.convolve(
                    [i0, i1, i2],
                    [k0, k1, k2],
                    level.kernel_size.0,
                    [o0, o1, o2],
                ),
                LevelConvolver::Rect(c) => {
                    c.convolve_rect([i0, i1, i2], [k0, k1, k2], level.kernel_size, [o0, o1, o2])
                }
            }
        }
        // Level 2's result spread onto level 1's; the middle level and level 1 are each spread onto
        // the image by [`WideLevels::with_row`] (spreading level 1 through the middle level would
        // interpolate it twice, which widened the halo ring's spread).
        let n = self.levels.len();
        let (finer, coarser) = self.levels.split_at_mut(n - 1);
        let (inner, outer) = (&mut finer[n - 2], &coarser[0]);
        let iw = inner.size.0;
        let [a, b, c] = &mut inner.out;
        upsample_add(
            &outer.out,
            outer.size,
            outer.factor / inner.factor,
            &outer.columns,
            [a, b, c],
            iw,
        );
    }

    /// Calls `f` with image row `y`'s (of the frame with margin) bilinear sampler on the levels that
    /// spread onto the image (the middle level and level 1, which holds level 2's): see
    /// [`WideRow::at`]. Each level's two rows around `y` are blended once here (per channel, into a
    /// row of the level's width, on this function's stack), so that a pixel costs one horizontal
    /// blend per level.
    pub fn with_row<R>(&self, y: usize, f: impl FnOnce(&WideRow<'_>) -> R) -> R {
        let onto_image = &self.levels[..self.levels.len() - 1];
        let total: usize = onto_image.iter().map(|l| 3 * l.size.0).sum();
        let mut blended: smallvec::SmallVec<[f32; 4096]> = smallvec::smallvec![0.0; total];
        let mut views: smallvec::SmallVec<[LevelView<'_>; 2]> = smallvec::SmallVec::new();
        let mut offset = 0;
        for level in onto_image {
            let (cw, ch) = level.size;
            let rows = bilinear_at(y, ch, level.factor);
            let inv = 1.0 / (level.factor * level.factor) as f32;
            for (c, out) in blended[offset..offset + 3 * cw]
                .chunks_exact_mut(cw)
                .enumerate()
            {
                blend_rows(&level.out[c], cw, rows, inv, out);
            }
            views.push((offset, cw, &level.columns));
            offset += 3 * cw;
        }
        f(&WideRow {
            blended: &blended,
            views,
        })
    }
}

/// A level's place in a [`WideRow`]: its offset in the blended rows, its width and its image columns'
/// samples (from [`bilinear_at`]).
type LevelView<'a> = (usize, usize, &'a [(usize, usize, f32)]);

/// One image row's view of the wide part's result on the levels that spread onto the image: each
/// one's two rows blended.
pub struct WideRow<'a> {
    /// Per level, three channels of its width, blended vertically and divided by f².
    blended: &'a [f32],
    /// Per level: its offset in `blended`, its width and its image columns' samples.
    views: smallvec::SmallVec<[LevelView<'a>; 2]>,
}

impl WideRow<'_> {
    /// [`WideRow::at`] for the columns `x0 ..` of `out` (zeroed first), level after level: each pixel
    /// adds the levels in the same order as `at`, so the bits are its, without a loop over the levels
    /// and their slicing per pixel (at 1080p the output pass took 9.6 ms with `at`).
    pub fn fill(&self, x0: usize, out: &mut [[f32; 3]]) {
        out.fill([0.0; 3]);
        let len = out.len();
        for &(offset, cw, columns) in &self.views {
            let b = &self.blended[offset..offset + 3 * cw];
            let (r, g, bl) = (&b[..cw], &b[cw..2 * cw], &b[2 * cw..3 * cw]);
            for (o, &(j0, j1, fx)) in out.iter_mut().zip(&columns[x0..x0 + len]) {
                o[0] += r[j0] + (r[j1] - r[j0]) * fx;
                o[1] += g[j0] + (g[j1] - g[j0]) * fx;
                o[2] += bl[j0] + (bl[j1] - bl[j0]) * fx;
            }
        }
    }

    /// The wide part's light at image column `x` (of the frame with margin), per channel: the sum over
    /// the levels of the bilinear interpolation of each one's result divided by its f².
    #[inline]
    pub fn at(&self, x: usize) -> [f32; 3] {
        let mut v = [0f32; 3];
        for &(offset, cw, columns) in &self.views {
            let (j0, j1, fx) = columns[x];
            let b = &self.blended[offset..offset + 3 * cw];
            let lerp = |r: &[f32]| r[j0] + (r[j1] - r[j0]) * fx;
            v[0] += lerp(&b[..cw]);
            v[1] += lerp(&b[cw..2 * cw]);
            v[2] += lerp(&b[2 * cw..3 * cw]);
        }
        v
    }
}
