//! The per-wavelength index tables of the scaled chromatic PSF, made once per plan, and the energies
//! that give each wavelength its gain: [`footprint_energy`] and [`sampled_energy`] are the one-at-a-time
//! oracles of the per-frame sums.

use glam::DVec3;
use rayon::prelude::*;

use crate::util::sums::{dot32, sum_f64};

/// Where output index k samples the source along one axis for one wavelength.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisMap {
    /// Scale s = λ₀/λ.
    pub scale: f64,
    /// XYZ weight times s², per channel.
    pub weight: [f32; 3],
    /// First output index with a valid source sample.
    pub lo: usize,
    /// One past the last valid output index.
    pub hi: usize,
    /// Lower source index per output index (valid in lo..hi).
    pub index: Vec<u32>,
    /// Fraction toward index + 1 per output index.
    pub frac: Vec<f32>,
    /// Total bilinear weight A(j) each source index receives over all outputs.
    pub received: Vec<f32>,
    /// The footprint [first, end) along this axis: the source samples whose positions map into the
    /// window [−½, N − ½] under x ↦ c + s(x − c).
    pub footprint: (usize, usize),
}

impl AxisMap {
    /// The map for a grid of side `n` and scale `s`.
    pub fn new(n: usize, scale: f64, xyz: DVec3) -> Self {
        let c = (n / 2) as f64;
        let mut index = vec![0u32; n];
        let mut frac = vec![0f32; n];
        let mut received = vec![0f32; n];
        let (mut lo, mut hi) = (n, 0);
        for k in 0..n {
            let x = c + scale * (k as f64 - c);
            if x < 0.0 || x > (n - 1) as f64 {
                continue;
            }
            let i = (x.floor() as usize).min(n - 2);
            let f = x - i as f64;
            index[k] = i as u32;
            frac[k] = f as f32;
            received[i] += (1.0 - f) as f32;
            received[i + 1] += f as f32;
            lo = lo.min(k);
            hi = hi.max(k + 1);
        }
        let edge_lo = (c + scale * (-0.5 - c)).max(-0.5);
        let edge_hi = (c + scale * ((n - 1) as f64 + 0.5 - c)).min(n as f64 - 0.5);
        let first = edge_lo.ceil().max(0.0) as usize;
        let end = (edge_hi.floor().max(0.0) as usize).min(n - 1) + 1;
        let footprint = (first.min(end), end);
        let s2 = scale * scale;
        let weight = [
            (xyz.x * s2) as f32,
            (xyz.y * s2) as f32,
            (xyz.z * s2) as f32,
        ];
        Self {
            scale,
            weight,
            lo: lo.min(hi),
            hi,
            index,
            frac,
            received,
            footprint,
        }
    }

    /// The source index range [first, last] this map reads (empty maps read nothing).
    pub fn source_range(&self) -> Option<(usize, usize)> {
        (self.lo < self.hi).then(|| {
            (
                self.index[self.lo] as usize,
                self.index[self.hi - 1] as usize + 1,
            )
        })
    }
}

/// The oracle of the footprint energy: Σ of `mono` over the map's footprint square, one sample at a time.
pub fn footprint_energy(map: &AxisMap, mono: &[f32], n: usize) -> f64 {
    let (a, b) = map.footprint;
    (a..b)
        .flat_map(|i| (a..b).map(move |j| f64::from(mono[i * n + j])))
        .sum()
}

/// Up to this many wavelengths, [`Footprints::energies`] sums each footprint's rows directly; beyond, it
/// takes the prefix sums at every edge (one band of the chromatic eye holds 1–4 wavelengths; all 32 of
/// the spectrum at once would read each row 32 times).
const DIRECT_MAPS: usize = 4;

/// Footprint energies of all wavelengths in one pass over the plane. The footprints are centred squares
/// [a, b)²; their edges, sorted, cut every row into segments whose sums (f64) are prefix-summed per row,
/// so a square's energy is Σ over its rows of one difference of prefixes. For a few wavelengths (up to
/// [`DIRECT_MAPS`]) each row's footprint sum is taken whole instead. Rows run in parallel; each value
/// comes from one fixed sequence of additions whatever the thread count.
#[derive(Clone, Debug)]
pub(crate) struct Footprints {
    /// The sorted distinct footprint edges.
    edges: Vec<usize>,
    /// Per map, the positions of its edges a and b in `edges`.
    at: Vec<(usize, usize)>,
    /// Per row, the prefix sums of its segments (N × edges.len()), or, for a few maps, each map's
    /// footprint sum over the row (N × maps, at most [`DIRECT_MAPS`]).
    row_sums: Vec<f64>,
}

impl Footprints {
    pub(crate) fn new(n: usize, maps: &[AxisMap]) -> Self {
        let mut edges: Vec<usize> = maps
            .iter()
            .flat_map(|m| [m.footprint.0, m.footprint.1])
            .collect();
        edges.sort_unstable();
        edges.dedup();
        let at = maps
            .iter()
            .map(|m| {
                let find = |e: usize| edges.binary_search(&e).expect("every edge is listed");
                (find(m.footprint.0), find(m.footprint.1))
            })
            .collect();
        let row_sums = vec![0.0; n * edges.len().max(DIRECT_MAPS)];
        Self {
            edges,
            at,
            row_sums,
        }
    }

    /// The footprint energy of each map of `maps[range]` (in order) for this frame's `mono`, into `out`
    /// (`maps` is the list the tables were made for).
    pub(crate) fn energies(
        &mut self,
        mono: &[f32],
        n: usize,
        maps: &[AxisMap],
        range: std::ops::Range<usize>,
        out: &mut [f64],
    ) {
        let edges = &self.edges;
        let e = edges.len();
        if e == 0 {
            out.fill(0.0);
            return;
        }
        if range.is_empty() {
            return;
        }
        if range.len() <= DIRECT_MAPS {
            // A few maps (one band of wavelengths): each row's sum over each footprint's columns, then
            // the rows in order, instead of the prefix sums at every edge (dozens of short segments).
            let (l, maps) = (range.len(), &maps[range]);
            let terms = &mut self.row_sums[..n * l];
            terms
                .par_chunks_mut(l)
                .zip(mono.par_chunks(n))
                .enumerate()
                .for_each(|(i, (terms, row))| {
                    for (t, map) in terms.iter_mut().zip(maps) {
                        let (a, b) = map.footprint;
                        *t = if (a..b).contains(&i) {
                            sum_f64(&row[a..b])
                        } else {
                            0.0
                        };
                    }
                });
            for (k, energy) in out.iter_mut().enumerate() {
                *energy = terms.chunks_exact(l).map(|t| t[k]).sum();
            }
            return;
        }
        self.row_sums
            .par_chunks_mut(e)
            .zip(mono.par_chunks(n))
            .for_each(|(prefix, row)| {
                let mut run = 0.0;
                prefix[0] = 0.0;
                for (k, pair) in edges.windows(2).enumerate() {
                    run += sum_f64(&row[pair[0]..pair[1]]);
                    prefix[k + 1] = run;
                }
            });
        for ((energy, map), &(ea, eb)) in out
            .iter_mut()
            .zip(&maps[range.clone()])
            .zip(&self.at[range])
        {
            let (a, b) = map.footprint;
            *energy = (a..b)
                .map(|i| self.row_sums[i * e + eb] - self.row_sums[i * e + ea])
                .sum();
        }
    }
}

/// The sum of one wavelength's point samples, Σᵢⱼ F₀[i, j] A(i) A(j) (without s²; 0 if it reads nothing):
/// the oracle of [`crate::spectral::backend::sampled_energies`], one wavelength at a time.
pub fn sampled_energy(map: &AxisMap, mono: &[f32], n: usize) -> f64 {
    let Some((first, last)) = map.source_range() else {
        return 0.0;
    };
    let received = &map.received[first..=last];
    (first..=last)
        .map(|i| {
            f64::from(map.received[i])
                * f64::from(dot32(&mono[i * n + first..=i * n + last], received))
        })
        .sum()
}

/// The energy gain of one wavelength: footprint energy over the sum of its point samples times s²
/// (1 if it samples nothing).
pub fn energy_gain(map: &AxisMap, sampled: f64, footprint: f64) -> f64 {
    let sampled = sampled * map.scale * map.scale;
    if sampled > 0.0 {
        footprint / sampled
    } else {
        1.0
    }
}
