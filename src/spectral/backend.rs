//! Which build runs the chromatic row loops, picked once per plan (as RustFFT's planner picks its
//! AVX, SSE or scalar algorithms when a plan is made): AVX-512 (sixteen samples per step, picked from a
//! 32-sample window by a two-source permute), AVX2 (eight per step, picked from a
//! 16-sample window by two permutes, or by memory gathers where the window is too narrow) or portable Rust.
//! All give the same bits.

use rayon::prelude::*;

use crate::spectral::maps::AxisMap;
use crate::spectral::rows::{Portable, integrate_row_body, sampled_row_terms};
#[cfg(target_arch = "x86_64")]
use crate::spectral::simd::{Avx2, Avx512};

/// The build of the row loops that a plan uses.
#[derive(Clone, Copy, Debug)]
pub enum RowBackend {
    /// Plain Rust, one sample at a time.
    Portable,
    /// AVX2 window permutes and gathers (x86-64 CPUs with AVX2).
    #[cfg(target_arch = "x86_64")]
    Avx2(Avx2),
    /// AVX-512 F permutes (x86-64 CPUs with AVX-512 F).
    #[cfg(target_arch = "x86_64")]
    Avx512(Avx512),
}

impl RowBackend {
    /// The widest build this CPU runs.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if let Some(token) = Avx512::detect() {
                return RowBackend::Avx512(token);
            }
            if let Some(token) = Avx2::detect() {
                return RowBackend::Avx2(token);
            }
        }
        RowBackend::Portable
    }

    /// The build's name: `avx512`, `avx2` or `portable`.
    pub fn name(self) -> &'static str {
        match self {
            RowBackend::Portable => "portable",
            #[cfg(target_arch = "x86_64")]
            RowBackend::Avx2(_) => "avx2",
            #[cfg(target_arch = "x86_64")]
            RowBackend::Avx512(_) => "avx512",
        }
    }

    /// [`sampled_row_terms`] in this build.
    #[inline]
    pub(crate) fn sampled_row_terms(
        self,
        i: usize,
        row: &[f32],
        maps: &[AxisMap],
        terms: &mut [f64],
    ) {
        match self {
            RowBackend::Portable => sampled_row_terms(i, row, maps, terms),
            #[cfg(target_arch = "x86_64")]
            RowBackend::Avx2(token) => token.sampled_row_terms(i, row, maps, terms),
            #[cfg(target_arch = "x86_64")]
            RowBackend::Avx512(token) => token.sampled_row_terms(i, row, maps, terms),
        }
    }

    /// [`integrate_row_body`] in this build.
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
        match self {
            RowBackend::Portable => {
                integrate_row_body(Portable, row, n, mono, maps, weights, m, xyz, scratch)
            }
            #[cfg(target_arch = "x86_64")]
            RowBackend::Avx2(token) => {
                token.integrate_row(row, n, mono, maps, weights, m, xyz, scratch)
            }
            #[cfg(target_arch = "x86_64")]
            RowBackend::Avx512(token) => {
                token.integrate_row(row, n, mono, maps, weights, m, xyz, scratch)
            }
        }
    }
}

/// Every wavelength's sampled energy Σᵢⱼ F₀[i, j] A(i) A(j): rows in parallel (each row of `mono` read
/// once for all wavelengths, its terms into `terms`, N × maps), then per wavelength the terms added in
/// row order, so the bits do not depend on the thread count and equal [`crate::spectral::maps::sampled_energy`]'s; `backend` runs
/// the rows.
pub fn sampled_energies(
    backend: RowBackend,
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
        .for_each(|(i, (terms, row))| backend.sampled_row_terms(i, row, maps, terms));
    for (k, energy) in out.iter_mut().enumerate() {
        *energy = terms.chunks_exact(l).map(|t| t[k]).sum();
    }
}
