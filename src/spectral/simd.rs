//! The AVX-512 and AVX2 builds of the chromatic row loops: the only unsafe code of the crate but for
//! `main`'s signal set-up. Each build is a token type that only its `detect` makes (proof that the CPU has
//! the feature); [`crate::spectral::backend::RowBackend`] picks one per plan.

#![allow(unsafe_code)]

use std::arch::x86_64::*;

use crate::spectral::maps::AxisMap;
use crate::spectral::rows::{Portable, RowGather, integrate_row_body};

/// A token type `$name` that only `detect` makes (proof that the CPU has `$feature`), and the
/// crate's generic hot loops compiled with that feature enabled.
macro_rules! simd_build {
    ($name:ident, $feature:tt, $what:literal) => {
        #[doc = concat!("Proof that this CPU has ", $what, ": only `detect` makes one.")]
        #[derive(Clone, Copy, Debug)]
        pub struct $name(());

        impl $name {
            #[doc = concat!("`Some` where the CPU has ", $what, ".")]
            #[inline]
            pub(crate) fn detect() -> Option<Self> {
                std::arch::is_x86_feature_detected!($feature).then_some(Self(()))
            }

            #[doc = concat!("[`crate::spectral::rows::sampled_row_terms`] compiled for ", $what, ".")]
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
                    crate::spectral::rows::sampled_row_terms(i, row, maps, terms)
                }
                // SAFETY: the token exists only where the CPU has the feature.
                unsafe { build(i, row, maps, terms) }
            }

            #[doc = concat!("[`crate::spectral::rows::integrate_row_body`] compiled for ", $what, ".")]
            #[allow(clippy::too_many_arguments)]
            #[inline]
            pub(crate) fn integrate_row(
                self,
                row: usize,
                n: usize,
                mono: &[f32],
                maps: &[AxisMap],
                weights: &[[f32; 3]],
                m: Option<&[[f32; 3]; 3]>,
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
                    m: Option<&[[f32; 3]; 3]>,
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
                    _mm512_storeu_ps(p, _mm512_add_ps(_mm512_loadu_ps(p), _mm512_mul_ps(wc, v)));
                }
            }
        }
        portable_span(blend, index, frac, w, [xs, ys, zs], body..len);
    }
}

/// Eight outputs at a time. Where the sources of eight consecutive outputs lie in a window of 16
/// samples from the first one's index (scales up to 15/7 ≈ 2, every visible wavelength against any
/// visible reference), two 8-wide loads, two in-register permutes per source and a blend pick them: on
/// the AMD Zen cores of this project's machines a memory gather costs several times that. Other blocks
/// take the gathers. Both pick the same samples, so the bits are the portable loop's.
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
        // each slice; the window loads read blend[base .. base + 16], checked against blend.len(), and
        // the permutes only select lanes of the loaded windows; the gathers read blend[j] and
        // blend[j + 1] with j + 1 < blend.len() (checked).
        unsafe {
            let (wx, wy, wz) = (
                _mm256_set1_ps(w[0]),
                _mm256_set1_ps(w[1]),
                _mm256_set1_ps(w[2]),
            );
            let b = blend.as_ptr();
            let (one, seven) = (_mm256_set1_epi32(1), _mm256_set1_epi32(7));
            for o in (0..body).step_by(8) {
                let j = _mm256_loadu_si256(index.as_ptr().add(o).cast());
                let (base, last) = (index[o] as usize, index[o + 7] as usize);
                let (b0, b1) = if last >= base && last + 1 - base <= 15 && base + 16 <= blend.len()
                {
                    let low = _mm256_loadu_ps(b.add(base));
                    let high = _mm256_loadu_ps(b.add(base + 8));
                    let pick = |rel: __m256i| {
                        // Lanes 0–7 of the window from `low`, 8–15 from `high` (the permute reads
                        // the index's low three bits).
                        let upper = _mm256_castsi256_ps(_mm256_cmpgt_epi32(rel, seven));
                        _mm256_blendv_ps(
                            _mm256_permutevar8x32_ps(low, rel),
                            _mm256_permutevar8x32_ps(high, rel),
                            upper,
                        )
                    };
                    let rel = _mm256_sub_epi32(j, _mm256_set1_epi32(base as i32));
                    (pick(rel), pick(_mm256_add_epi32(rel, one)))
                } else {
                    (
                        _mm256_i32gather_ps::<4>(b, j),
                        _mm256_i32gather_ps::<4>(b.add(1), j),
                    )
                };
                let f = _mm256_loadu_ps(frac.as_ptr().add(o));
                let v = _mm256_add_ps(b0, _mm256_mul_ps(f, _mm256_sub_ps(b1, b0)));
                for (row, wc) in [(&mut *xs, wx), (&mut *ys, wy), (&mut *zs, wz)] {
                    let p = row.as_mut_ptr().add(o);
                    _mm256_storeu_ps(p, _mm256_add_ps(_mm256_loadu_ps(p), _mm256_mul_ps(wc, v)));
                }
            }
        }
        portable_span(blend, index, frac, w, [xs, ys, zs], body..len);
    }
}
