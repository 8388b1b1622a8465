//! The chromatic PSF from one monochromatic PSF (Ritschel et al. 2009 §5; MODEL.md §4).
//!
//! The mono PSF F₀ is computed at λ₀ on an angular grid of spacing λ₀/L. At λ the pattern is
//!   F_λ(x) = s²·F₀(s·x),   s = λ₀/λ,
//! with x measured from the centre sample (N/2, N/2): longer wavelengths give larger patterns, and the s²
//! factor conserves energy. Samples with s·x outside the grid are zero (for λ < λ₀ that is the part of the
//! window beyond the aperture's Nyquist angle λ/(2Δ), which the exact transform also leaves out).
//! The colour PSF sums these with the spectral samples' XYZ weights and converts to linear RGB:
//!   RGB(x) = M · Σᵢ wᵢ gᵢ sᵢ² F₀(sᵢ x).
//!
//! Interpolation: bilinear point samples of F₀ (the same point-sampling convention as the exact chirp-z
//! transform), separable: each output row blends its two source rows once (contiguous, vectorisable), then
//! each output column gathers from that blended row. Point samples of a pattern whose core spans a few
//! samples do not sum to its energy (s² Σₖ F₀(s k) ≠ Σ F₀), which would tint white light; so each
//! wavelength gets the gain gᵢ = (energy of F₀ inside the footprint it maps into the window) / (sum of its
//! point samples). The sum of its samples is the separable quadratic form Σᵢⱼ F₀[i, j] A(i) A(j), with
//! A(j) the total bilinear weight each source index receives; the footprint energy is a box sum of F₀.
//! Then every wavelength's PSF carries exactly its share of energy, and white light stays white up to the
//! light that leaves the window. The index tables are made once. [`rescale_naive`] is the slow oracle (one
//! bilinear sample per pixel and wavelength, gains from a direct sum); [`sampled_energy`] and
//! [`footprint_energy`] are the one-at-a-time oracles of the per-frame sums.
//!
//! Normalisation: with the gains, wavelength i adds exactly wᵢ,Y·(footprint energy) of luminance, so the
//! weights are divided by the total before any pixel is written: the colour PSF's luminance sums to 1
//! without a pass over the planes.

use glam::{DMat3, DVec3};
use rayon::prelude::*;

use crate::spectral::spectrum::SpectralSample;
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

/// Footprint energies of all wavelengths in one pass over the plane. The footprints are centred squares
/// [a, b)²; their edges, sorted, cut every row into segments whose sums (f64) are prefix-summed per row,
/// so a square's energy is Σ over its rows of one difference of prefixes. Rows run in parallel; each
/// value comes from one fixed sequence of additions whatever the thread count.
#[derive(Clone, Debug)]
struct Footprints {
    /// The sorted distinct footprint edges.
    edges: Vec<usize>,
    /// Per map, the positions of its edges a and b in `edges`.
    at: Vec<(usize, usize)>,
    /// Per row, the prefix sums of its segments (N × edges.len()).
    prefix: Vec<f64>,
}

impl Footprints {
    fn new(n: usize, maps: &[AxisMap]) -> Self {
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
        let prefix = vec![0.0; n * edges.len()];
        Self { edges, at, prefix }
    }

    /// The footprint energy of each map of `maps` (in order) for this frame's `mono`, into `out`.
    fn energies(&mut self, mono: &[f32], n: usize, maps: &[AxisMap], out: &mut [f64]) {
        let edges = &self.edges;
        let e = edges.len();
        if e == 0 {
            out.fill(0.0);
            return;
        }
        self.prefix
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
        for ((energy, map), &(ea, eb)) in out.iter_mut().zip(maps).zip(&self.at) {
            let (a, b) = map.footprint;
            *energy = (a..b)
                .map(|i| self.prefix[i * e + eb] - self.prefix[i * e + ea])
                .sum();
        }
    }
}

/// The sum of one wavelength's point samples, Σᵢⱼ F₀[i, j] A(i) A(j) (without s²; 0 if it reads nothing):
/// the oracle of [`sampled_energies`], one wavelength at a time.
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

/// Row i's terms A(i) Σⱼ F₀[i, j] A(j) of every wavelength's sampled energy, into `terms` (one per map;
/// 0 where the map does not read row i). Each row of `mono` is read once for all wavelengths.
#[inline(always)]
fn sampled_row_terms(i: usize, row: &[f32], maps: &[AxisMap], terms: &mut [f64]) {
    for (term, map) in terms.iter_mut().zip(maps) {
        *term = match map.source_range() {
            Some((first, last)) if (first..=last).contains(&i) && map.received[i] != 0.0 => {
                f64::from(map.received[i])
                    * f64::from(dot32(&row[first..=last], &map.received[first..=last]))
            }
            _ => 0.0,
        };
    }
}

/// Every wavelength's sampled energy Σᵢⱼ F₀[i, j] A(i) A(j): rows in parallel (each row of `mono` read
/// once for all wavelengths, its terms into `terms`, N × maps), then per wavelength the terms added in
/// row order, so the bits do not depend on the thread count and equal [`sampled_energy`]'s.
pub fn sampled_energies(
    mono: &[f32],
    n: usize,
    maps: &[AxisMap],
    terms: &mut [f64],
    out: &mut [f64],
) {
    let l = maps.len();
    if l == 0 {
        return;
    }
    terms
        .par_chunks_mut(l)
        .zip(mono.par_chunks(n))
        .enumerate()
        .for_each(|(i, (terms, row))| row_terms(i, row, maps, terms));
    for (k, energy) in out.iter_mut().enumerate() {
        *energy = terms.chunks_exact(l).map(|t| t[k]).sum();
    }
}

/// [`sampled_row_terms`] in the widest build this CPU runs (the same bits in every build).
fn row_terms(i: usize, row: &[f32], maps: &[AxisMap], terms: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if let Some(avx512) = simd::Avx512::detect() {
            return avx512.sampled_row_terms(i, row, maps, terms);
        }
        if let Some(avx2) = simd::Avx2::detect() {
            return avx2.sampled_row_terms(i, row, maps, terms);
        }
    }
    sampled_row_terms(i, row, maps, terms)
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

/// Samples past the end of each blended row, so that a 32-wide window starting at any index stays inside
/// it (the AVX-512 build loads such windows; the lanes past the row are never selected).
const BLEND_PAD: usize = 32;

/// The scaled chromatic integrator: per-wavelength maps and the XYZ → RGB matrix, made once.
#[derive(Clone, Debug)]
pub struct ScaledChromatic {
    /// Grid side N.
    pub n: usize,
    /// One map per spectral sample.
    pub maps: Vec<AxisMap>,
    /// XYZ → linear RGB.
    pub xyz_to_rgb: [[f32; 3]; 3],
    /// This frame's per-wavelength XYZ weights including the energy gain and the normalisation.
    gains: Vec<[f32; 3]>,
    /// Per wavelength, this frame's sum of point samples Σ F₀ A A.
    sampled: Vec<f64>,
    /// Per wavelength, this frame's footprint energy.
    footprints: Vec<f64>,
    /// Per row and wavelength, the terms of the sampled energies (N × wavelengths).
    terms: Vec<f64>,
    /// The footprint sums' tables.
    boxes: Footprints,
    /// Per output row a blended source row, padded by [`BLEND_PAD`] ((N + 32) × N), so rows run in
    /// parallel without allocating.
    blend: Vec<f32>,
}

impl ScaledChromatic {
    /// Builds the maps for `samples` at reference wavelength `reference_nm`.
    pub fn new(n: usize, reference_nm: f64, samples: &[SpectralSample], xyz_to_rgb: DMat3) -> Self {
        let maps: Vec<AxisMap> = samples
            .iter()
            .map(|s| AxisMap::new(n, reference_nm / s.nm, s.xyz))
            .collect();
        let m = xyz_to_rgb.transpose().to_cols_array_2d();
        let xyz_to_rgb = m.map(|row| row.map(|v| v as f32));
        let gains = vec![[0.0; 3]; maps.len()];
        let boxes = Footprints::new(n, &maps);
        Self {
            n,
            sampled: vec![0.0; maps.len()],
            footprints: vec![0.0; maps.len()],
            terms: vec![0.0; n * maps.len()],
            boxes,
            maps,
            xyz_to_rgb,
            gains,
            blend: vec![0.0; (n + BLEND_PAD) * n],
        }
    }

    /// Sums the rescaled `mono` PSF into `rgb` (three N × N planes, overwritten), normalised so that its
    /// luminance sums to 1 (all zero if `mono` is). Rows run in parallel.
    ///
    /// The normalisation is folded into the weights: with the gains, wavelength i adds exactly
    /// Yᵢ = wᵢ,Y gᵢ sᵢ² Σ F₀ A A of luminance (the Y row of RGB → XYZ undoes M), so the weights are divided
    /// by Σᵢ Yᵢ before any pixel is touched.
    pub fn integrate(&mut self, mono: &[f32], rgb: &mut [Vec<f32>; 3]) {
        let n = self.n;
        // Per-wavelength energy gains (the quadratic forms in parallel over wavelengths; deterministic:
        // each is one fixed sum).
        self.boxes
            .energies(mono, n, &self.maps, &mut self.footprints);
        sampled_energies(mono, n, &self.maps, &mut self.terms, &mut self.sampled);
        let mut luminance = 0.0f64;
        for (((g, map), &sampled), &footprint) in self
            .gains
            .iter_mut()
            .zip(&self.maps)
            .zip(&self.sampled)
            .zip(&self.footprints)
        {
            let gain = energy_gain(map, sampled, footprint);
            *g = map.weight.map(|w| (f64::from(w) * gain) as f32);
            luminance += f64::from(g[1]) * sampled;
        }
        if luminance > 0.0 {
            for g in &mut self.gains {
                *g = g.map(|w| (f64::from(w) / luminance) as f32);
            }
        }
        let (maps, weights, m) = (&self.maps, &self.gains, &self.xyz_to_rgb);
        let [r_out, g_out, b_out] = rgb;
        // R, G and B rows accumulate X, Y and Z, converted in place at the end of each row.
        r_out
            .par_chunks_mut(n)
            .zip(g_out.par_chunks_mut(n))
            .zip(b_out.par_chunks_mut(n))
            .zip(self.blend.par_chunks_mut(n + BLEND_PAD))
            .enumerate()
            .for_each(|(row, (((x, y), z), scratch))| {
                integrate_row(row, n, mono, maps, weights, m, [x, y, z], scratch);
            });
    }
}

/// One output row of [`ScaledChromatic::integrate`]: every wavelength's bilinear sample of `mono`
/// accumulated as XYZ into `xyz` (three rows of N), then converted to RGB in place. `scratch` (N +
/// [`BLEND_PAD`]) holds the vertically blended source row. Dispatches to the widest build this CPU runs:
/// AVX-512 (sixteen samples per step, picked from a 32-sample window by a two-source permute), AVX2 (eight
/// per step by a memory gather) or portable Rust; all do the same operations in the same order, so they
/// give the same bits (Rust never fuses a multiply and an add on its own; tested).
#[allow(clippy::too_many_arguments)]
fn integrate_row(
    row: usize,
    n: usize,
    mono: &[f32],
    maps: &[AxisMap],
    weights: &[[f32; 3]],
    m: &[[f32; 3]; 3],
    xyz: [&mut [f32]; 3],
    scratch: &mut [f32],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if let Some(avx512) = simd::Avx512::detect() {
            avx512.integrate_row(row, n, mono, maps, weights, m, xyz, scratch);
            return;
        }
        if let Some(avx2) = simd::Avx2::detect() {
            avx2.integrate_row(row, n, mono, maps, weights, m, xyz, scratch);
            return;
        }
    }
    integrate_row_body(Portable, row, n, mono, maps, weights, m, xyz, scratch);
}

/// The horizontal half of one wavelength's row: for each output k, the blended row's bilinear sample
/// v = b[j] + f·(b[j + 1] − b[j]) (j = `index[k]`, f = `frac[k]`) added to X, Y, Z with weights `w`.
pub(crate) trait RowGather: Copy {
    /// Accumulates; `index`, `frac` and the three rows have one length and every j + 1 < `blend.len()`.
    fn gather_accumulate(
        self,
        blend: &[f32],
        index: &[u32],
        frac: &[f32],
        w: [f32; 3],
        xyz: [&mut [f32]; 3],
    );
}

/// Plain Rust, one sample at a time.
#[derive(Clone, Copy)]
pub(crate) struct Portable;

impl RowGather for Portable {
    #[inline(always)]
    fn gather_accumulate(
        self,
        blend: &[f32],
        index: &[u32],
        frac: &[f32],
        [wx, wy, wz]: [f32; 3],
        [xs, ys, zs]: [&mut [f32]; 3],
    ) {
        for ((((x, y), z), &j), &f) in xs
            .iter_mut()
            .zip(ys.iter_mut())
            .zip(zs.iter_mut())
            .zip(index)
            .zip(frac)
        {
            let j = j as usize;
            let (b0, b1) = (blend[j], blend[j + 1]);
            let v = b0 + f * (b1 - b0);
            *x += wx * v;
            *y += wy * v;
            *z += wz * v;
        }
    }
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn integrate_row_body<G: RowGather>(
    gather: G,
    row: usize,
    n: usize,
    mono: &[f32],
    maps: &[AxisMap],
    weights: &[[f32; 3]],
    m: &[[f32; 3]; 3],
    xyz: [&mut [f32]; 3],
    scratch: &mut [f32],
) {
    let [xs, ys, zs] = xyz;
    xs.fill(0.0);
    ys.fill(0.0);
    zs.fill(0.0);
    let blend = &mut scratch[..n + BLEND_PAD];
    for (map, &w) in maps.iter().zip(weights) {
        if row < map.lo || row >= map.hi {
            continue;
        }
        // Vertical: blend the two source rows over the columns this wavelength reads.
        let i0 = map.index[row] as usize;
        let fy = map.frac[row];
        let (j_lo, j_hi) = (
            map.index[map.lo] as usize,
            map.index[map.hi - 1] as usize + 2,
        );
        let top = &mono[i0 * n + j_lo..i0 * n + j_hi];
        let bottom = &mono[(i0 + 1) * n + j_lo..(i0 + 1) * n + j_hi];
        for ((out, &a), &b) in blend[j_lo..j_hi].iter_mut().zip(top).zip(bottom) {
            *out = a + fy * (b - a);
        }
        // Horizontal: gather along the blended row and accumulate X, Y, Z.
        let (lo, hi) = (map.lo, map.hi);
        gather.gather_accumulate(
            blend,
            &map.index[lo..hi],
            &map.frac[lo..hi],
            w,
            [&mut xs[lo..hi], &mut ys[lo..hi], &mut zs[lo..hi]],
        );
    }
    for ((r, g), b) in xs.iter_mut().zip(ys.iter_mut()).zip(zs.iter_mut()) {
        let (x, y, z) = (*r, *g, *b);
        *r = m[0][0] * x + m[0][1] * y + m[0][2] * z;
        *g = m[1][0] * x + m[1][1] * y + m[1][2] * z;
        *b = m[2][0] * x + m[2][1] * y + m[2][2] * z;
    }
}

/// The AVX-512 and AVX2 builds of the row loops: the only unsafe code of the crate but for `main`'s
/// signal set-up.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod simd {
    use std::arch::x86_64::*;

    use super::{AxisMap, Portable, RowGather, integrate_row_body};

    /// A token type `$name` that only `detect` makes (proof that the CPU has `$feature`), and the
    /// crate's generic hot loops compiled with that feature enabled.
    macro_rules! simd_build {
        ($name:ident, $feature:tt, $what:literal) => {
            #[doc = concat!("Proof that this CPU has ", $what, ": only `detect` makes one.")]
            #[derive(Clone, Copy)]
            pub(crate) struct $name(());

            impl $name {
                #[doc = concat!("`Some` where the CPU has ", $what, ".")]
                #[inline]
                pub(crate) fn detect() -> Option<Self> {
                    std::arch::is_x86_feature_detected!($feature).then_some(Self(()))
                }

                #[doc = concat!("[`super::sampled_row_terms`] compiled for ", $what, ".")]
                #[inline]
                pub(crate) fn sampled_row_terms(
                    self,
                    i: usize,
                    row: &[f32],
                    maps: &[AxisMap],
                    terms: &mut [f64],
                ) {
                    #[target_feature(enable = $feature)]
                    fn build(i: usize, row: &[f32], maps: &[AxisMap], terms: &mut [f64]) {
                        super::sampled_row_terms(i, row, maps, terms)
                    }
                    // SAFETY: the token exists only where the CPU has the feature.
                    unsafe { build(i, row, maps, terms) }
                }

                #[doc = concat!("[`super::integrate_row`] compiled for ", $what, ".")]
                #[allow(clippy::too_many_arguments)]
                #[inline]
                pub(crate) fn integrate_row(
                    self,
                    row: usize,
                    n: usize,
                    mono: &[f32],
                    maps: &[AxisMap],
                    weights: &[[f32; 3]],
                    m: &[[f32; 3]; 3],
                    xyz: [&mut [f32]; 3],
                    scratch: &mut [f32],
                ) {
                    #[target_feature(enable = $feature)]
                    #[allow(clippy::too_many_arguments)]
                    fn build(
                        token: $name,
                        row: usize,
                        n: usize,
                        mono: &[f32],
                        maps: &[AxisMap],
                        weights: &[[f32; 3]],
                        m: &[[f32; 3]; 3],
                        xyz: [&mut [f32]; 3],
                        scratch: &mut [f32],
                    ) {
                        integrate_row_body(token, row, n, mono, maps, weights, m, xyz, scratch);
                    }
                    // SAFETY: the token exists only where the CPU has the feature.
                    unsafe { build(self, row, n, mono, maps, weights, m, xyz, scratch) }
                }
            }
        };
    }

    simd_build!(Avx2, "avx2", "AVX2");
    simd_build!(Avx512, "avx512f", "AVX-512 F");

    /// The one length of a row's index, fraction and X, Y, Z slices (panics if they differ: the SIMD
    /// loops below index all five by it).
    #[inline(always)]
    fn common_length(index: &[u32], frac: &[f32], [xs, ys, zs]: [&[f32]; 3]) -> usize {
        let len = index.len();
        assert!(
            frac.len() == len && xs.len() == len && ys.len() == len && zs.len() == len,
            "row lengths differ"
        );
        len
    }

    /// The portable loop over outputs `span` of a row (the SIMD loops' tails and fallbacks).
    #[inline(always)]
    fn portable_span(
        blend: &[f32],
        index: &[u32],
        frac: &[f32],
        w: [f32; 3],
        [xs, ys, zs]: [&mut [f32]; 3],
        span: std::ops::Range<usize>,
    ) {
        Portable.gather_accumulate(
            blend,
            &index[span.clone()],
            &frac[span.clone()],
            w,
            [&mut xs[span.clone()], &mut ys[span.clone()], &mut zs[span]],
        );
    }

    /// Sixteen outputs at a time without a memory gather: the sources of sixteen consecutive outputs lie
    /// in a window of 32 samples starting at the first one's index (for scales below 31/15 ≈ 2, which
    /// covers every visible wavelength against any visible reference), so two 16-wide loads and a
    /// two-source permute pick them. Blocks whose sources spread wider take the portable loop.
    impl RowGather for Avx512 {
        #[inline(always)]
        fn gather_accumulate(
            self,
            blend: &[f32],
            index: &[u32],
            frac: &[f32],
            w: [f32; 3],
            [xs, ys, zs]: [&mut [f32]; 3],
        ) {
            let len = common_length(index, frac, [xs, ys, zs]);
            let body = len / 16 * 16;
            // SAFETY: AVX-512 F is present (`self` exists); index, frac and row loads and stores stay below
            // `body` ≤ len of each slice; the window loads read blend[base .. base + 32], checked below
            // against blend.len(); the permute only selects lanes of the loaded windows.
            unsafe {
                let (wx, wy, wz) = (
                    _mm512_set1_ps(w[0]),
                    _mm512_set1_ps(w[1]),
                    _mm512_set1_ps(w[2]),
                );
                let one = _mm512_set1_epi32(1);
                for o in (0..body).step_by(16) {
                    let (base, last) = (index[o] as usize, index[o + 15] as usize);
                    if last < base || last + 1 - base > 31 || base + 32 > blend.len() {
                        portable_span(blend, index, frac, w, [xs, ys, zs], o..o + 16);
                        continue;
                    }
                    let low = _mm512_loadu_ps(blend.as_ptr().add(base));
                    let high = _mm512_loadu_ps(blend.as_ptr().add(base + 16));
                    let j = _mm512_loadu_si512(index.as_ptr().add(o).cast());
                    let rel = _mm512_sub_epi32(j, _mm512_set1_epi32(base as i32));
                    let b0 = _mm512_permutex2var_ps(low, rel, high);
                    let b1 = _mm512_permutex2var_ps(low, _mm512_add_epi32(rel, one), high);
                    let f = _mm512_loadu_ps(frac.as_ptr().add(o));
                    let v = _mm512_add_ps(b0, _mm512_mul_ps(f, _mm512_sub_ps(b1, b0)));
                    for (row, wc) in [(&mut *xs, wx), (&mut *ys, wy), (&mut *zs, wz)] {
                        let p = row.as_mut_ptr().add(o);
                        _mm512_storeu_ps(
                            p,
                            _mm512_add_ps(_mm512_loadu_ps(p), _mm512_mul_ps(wc, v)),
                        );
                    }
                }
            }
            portable_span(blend, index, frac, w, [xs, ys, zs], body..len);
        }
    }

    impl RowGather for Avx2 {
        #[inline(always)]
        fn gather_accumulate(
            self,
            blend: &[f32],
            index: &[u32],
            frac: &[f32],
            w: [f32; 3],
            [xs, ys, zs]: [&mut [f32]; 3],
        ) {
            let len = common_length(index, frac, [xs, ys, zs]);
            // Every gathered index j and j + 1 must lie in `blend` (and fit an i32).
            let top = index.iter().copied().max().unwrap_or(0) as usize;
            assert!(
                top + 1 < blend.len() && blend.len() <= i32::MAX as usize,
                "index {top} outside a blended row of {}",
                blend.len()
            );
            let body = len / 8 * 8;
            // SAFETY: AVX2 is present (`self` exists); the loads and stores stay below `body` ≤ len of
            // each slice, and the gathers read blend[j] and blend[j + 1] with j + 1 < blend.len() (checked).
            unsafe {
                let (wx, wy, wz) = (
                    _mm256_set1_ps(w[0]),
                    _mm256_set1_ps(w[1]),
                    _mm256_set1_ps(w[2]),
                );
                let b = blend.as_ptr();
                for o in (0..body).step_by(8) {
                    let j = _mm256_loadu_si256(index.as_ptr().add(o).cast());
                    let b0 = _mm256_i32gather_ps::<4>(b, j);
                    let b1 = _mm256_i32gather_ps::<4>(b.add(1), j);
                    let f = _mm256_loadu_ps(frac.as_ptr().add(o));
                    let v = _mm256_add_ps(b0, _mm256_mul_ps(f, _mm256_sub_ps(b1, b0)));
                    for (row, wc) in [(&mut *xs, wx), (&mut *ys, wy), (&mut *zs, wz)] {
                        let p = row.as_mut_ptr().add(o);
                        _mm256_storeu_ps(
                            p,
                            _mm256_add_ps(_mm256_loadu_ps(p), _mm256_mul_ps(wc, v)),
                        );
                    }
                }
            }
            portable_span(blend, index, frac, w, [xs, ys, zs], body..len);
        }
    }
}

/// The oracle: one bilinear sample of the mono PSF per output pixel and wavelength, in f64, each wavelength
/// scaled so its samples sum to the mono PSF's energy inside its footprint; returns XYZ.
pub fn rescale_naive(
    mono: &[f32],
    n: usize,
    reference_nm: f64,
    samples: &[SpectralSample],
) -> [Vec<f64>; 3] {
    let c = (n / 2) as f64;
    let mut xyz = [vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n * n]];
    let at = |r: usize, k: usize| f64::from(mono[r * n + k]);
    for s in samples {
        let scale = reference_nm / s.nm;
        let mut plane = vec![0.0; n * n];
        for row in 0..n {
            for col in 0..n {
                let (y, x) = (c + scale * (row as f64 - c), c + scale * (col as f64 - c));
                if x < 0.0 || y < 0.0 || x > (n - 1) as f64 || y > (n - 1) as f64 {
                    continue;
                }
                let (i, j) = (
                    (y.floor() as usize).min(n - 2),
                    (x.floor() as usize).min(n - 2),
                );
                let (fy, fx) = (y - i as f64, x - j as f64);
                plane[row * n + col] = scale
                    * scale
                    * ((1.0 - fy) * ((1.0 - fx) * at(i, j) + fx * at(i, j + 1))
                        + fy * ((1.0 - fx) * at(i + 1, j) + fx * at(i + 1, j + 1)));
            }
        }
        // Footprint: source samples whose position lies inside the window mapped back by 1/s.
        let inside = |k: usize| {
            let out = c + (k as f64 - c) / scale;
            (-0.5..=n as f64 - 0.5).contains(&out)
        };
        let mut footprint = 0.0;
        for i in (0..n).filter(|&i| inside(i)) {
            for j in (0..n).filter(|&j| inside(j)) {
                footprint += at(i, j);
            }
        }
        let sampled: f64 = plane.iter().sum();
        let gain = if sampled > 0.0 {
            footprint / sampled
        } else {
            1.0
        };
        for (i, v) in plane.iter().enumerate() {
            xyz[0][i] += s.xyz.x * gain * v;
            xyz[1][i] += s.xyz.y * gain * v;
            xyz[2][i] += s.xyz.z * gain * v;
        }
    }
    xyz
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One row through `integrate_row_body` with the given gather.
    fn row_with<G: RowGather>(
        g: G,
        row: usize,
        n: usize,
        mono: &[f32],
        maps: &[AxisMap],
    ) -> Vec<u32> {
        let weights: Vec<[f32; 3]> = (0..maps.len())
            .map(|i| [0.1 * i as f32, 0.2, 0.05])
            .collect();
        let m = [[3.2, -1.5, -0.5], [-0.97, 1.88, 0.04], [0.06, -0.2, 1.06]];
        let mut out = vec![vec![0f32; n]; 3];
        let mut scratch = vec![0f32; n + BLEND_PAD];
        let [a, b, c] = &mut out[..] else {
            unreachable!()
        };
        integrate_row_body(g, row, n, mono, maps, &weights, &m, [a, b, c], &mut scratch);
        out.concat().iter().map(|v| v.to_bits()).collect()
    }

    #[test]
    fn every_simd_row_has_the_bits_of_the_portable_row() {
        let n = 96;
        let mono: Vec<f32> = (0..n * n)
            .map(|i| ((i * 7919 % 1013) as f32 / 1013.0).powi(3))
            .collect();
        // Visible scales 0.7 … 1.3, and 2.2 … 2.5, whose sources spread past a 32-sample window (the
        // AVX-512 build's portable fallback).
        let maps: Vec<AxisMap> = (0..16)
            .map(|i| 0.7 + 0.04 * i as f64)
            .chain([2.2, 2.5])
            .map(|s| AxisMap::new(n, s, DVec3::new(0.3, 0.5, 0.2)))
            .collect();
        let mut tried = vec!["portable"];
        for row in [0, 13, 48, 95] {
            let portable = row_with(Portable, row, n, &mono, &maps);
            #[cfg(target_arch = "x86_64")]
            {
                if let Some(g) = simd::Avx2::detect() {
                    assert_eq!(
                        portable,
                        row_with(g, row, n, &mono, &maps),
                        "AVX2, row {row}"
                    );
                    tried.push("avx2");
                }
                if let Some(g) = simd::Avx512::detect() {
                    assert_eq!(
                        portable,
                        row_with(g, row, n, &mono, &maps),
                        "AVX-512, row {row}"
                    );
                    tried.push("avx512");
                }
            }
            assert!(portable.iter().any(|&b| b != 0), "row {row} is empty");
        }
        tried.sort();
        tried.dedup();
        eprintln!("builds compared with the portable row: {tried:?}");
    }

    #[test]
    fn gains_make_each_wavelength_keep_its_energy() {
        // A narrow Gaussian core (1.2 samples): point samples alone miss its energy by a few per cent.
        let n = 64;
        let c = 32.0;
        let mut mono: Vec<f32> = (0..n * n)
            .map(|i| {
                let (r, k) = ((i / n) as f64 - c, (i % n) as f64 - c);
                (-(r * r + k * k) / (2.0 * 1.2 * 1.2)).exp() as f32
            })
            .collect();
        let total: f32 = mono.iter().sum();
        mono.iter_mut().for_each(|v| *v /= total);
        for s in [0.75, 0.9, 1.1, 1.5] {
            let map = AxisMap::new(n, s, DVec3::new(0.0, 1.0, 0.0));
            let gain = energy_gain(
                &map,
                sampled_energy(&map, &mono, n),
                footprint_energy(&map, &mono, n),
            );
            let mut sum = 0.0f64;
            for row in map.lo..map.hi {
                for k in map.lo..map.hi {
                    let (i, j) = (map.index[row] as usize, map.index[k] as usize);
                    let (fy, fx) = (f64::from(map.frac[row]), f64::from(map.frac[k]));
                    let at = |a: usize, b: usize| f64::from(mono[a * n + b]);
                    sum += (1.0 - fy) * ((1.0 - fx) * at(i, j) + fx * at(i, j + 1))
                        + fy * ((1.0 - fx) * at(i + 1, j) + fx * at(i + 1, j + 1));
                }
            }
            let energy = sum * s * s * gain;
            assert!(
                (energy - 1.0).abs() < 1e-4,
                "s {s}: energy {energy} (gain {gain})"
            );
        }
    }

    #[test]
    fn footprint_sums_match_the_direct_sums() {
        // Lopsided content, so that a wrong row or edge shows; scales on both sides of 1 and repeated ones.
        let n = 80;
        let mono: Vec<f32> = (0..n * n)
            .map(|i| ((i * 2654435761usize) % 9973) as f32 / 9973.0 * (1.0 + (i % n) as f32))
            .collect();
        let maps: Vec<AxisMap> = [0.62, 0.75, 0.75, 0.98, 1.0, 1.07, 1.33, 1.9]
            .iter()
            .map(|&s| AxisMap::new(n, s, DVec3::ONE))
            .collect();
        let mut boxes = Footprints::new(n, &maps);
        let mut fast = vec![0.0; maps.len()];
        boxes.energies(&mono, n, &maps, &mut fast);
        for (map, &fast) in maps.iter().zip(&fast) {
            let direct = footprint_energy(map, &mono, n);
            assert!(
                (fast - direct).abs() <= 1e-12 * direct,
                "s {}: {fast} against {direct}",
                map.scale
            );
        }
        assert!(maps[0].footprint.1 - maps[0].footprint.0 < n && maps[7].footprint == (0, n));
    }

    #[test]
    fn sampled_energies_have_the_bits_of_the_one_at_a_time_oracle() {
        let n = 72;
        let mono: Vec<f32> = (0..n * n)
            .map(|i| ((i * 7919 % 1013) as f32 / 1013.0).powi(2))
            .collect();
        let maps: Vec<AxisMap> = [0.66, 0.8, 0.93, 1.0, 1.12, 1.41]
            .iter()
            .map(|&s| AxisMap::new(n, s, DVec3::ONE))
            .collect();
        let mut terms = vec![0.0; n * maps.len()];
        let mut fast = vec![0.0; maps.len()];
        sampled_energies(&mono, n, &maps, &mut terms, &mut fast);
        for (map, &fast) in maps.iter().zip(&fast) {
            assert_eq!(
                fast.to_bits(),
                sampled_energy(map, &mono, n).to_bits(),
                "s {}",
                map.scale
            );
        }
        // Each build's row terms against the portable build's.
        for i in [0, 5, 36, 71] {
            let row = &mono[i * n..(i + 1) * n];
            let mut portable = vec![0.0; maps.len()];
            sampled_row_terms(i, row, &maps, &mut portable);
            let mut dispatched = vec![0.0; maps.len()];
            row_terms(i, row, &maps, &mut dispatched);
            assert_eq!(portable, dispatched, "row {i}");
        }
    }
}
