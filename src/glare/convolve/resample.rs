//! The PSF resampled to the image's angular grid: separable area-overlap weights, energy kept exactly,
//! each channel then normalised to 1. [`resample_psf_into`] is the serial definition that the parallel
//! [`KernelResampler`] matches bit for bit.

use rayon::prelude::*;

pub use crate::spectral::binned::overlap_weights;

/// The half-width r (kernel side 2r + 1) a PSF of side `n` reaches at `q` image pixels per PSF sample.
pub fn kernel_radius(n: usize, q: f64) -> usize {
    ((n as f64 / 2.0 + 0.5) * q + 0.5).ceil() as usize
}

/// Resamples an N × N centred PSF plane to a (2r + 1)² centred kernel at `q` image pixels per PSF sample,
/// area-weighted (energy-conserving). Not normalised. Allocates; see [`resample_psf_into`].
pub fn resample_psf(psf: &[f32], n: usize, q: f64, r: usize) -> Vec<f32> {
    let k = 2 * r + 1;
    let (mut tmp, mut kernel) = (vec![0f32; n * k], vec![0f32; k * k]);
    resample_psf_into(psf, n, &overlap_weights(n, q, r), k, &mut tmp, &mut kernel);
    kernel
}

/// [`resample_psf`] with its weights ([`overlap_weights`]) and buffers (N·k and k²) given: no allocation.
pub fn resample_psf_into(
    psf: &[f32],
    n: usize,
    weights: &[(usize, Vec<f32>)],
    k: usize,
    tmp: &mut [f32],
    kernel: &mut [f32],
) {
    tmp.fill(0.0);
    kernel.fill(0.0);
    // Along rows: PSF columns → kernel columns.
    for i in 0..n {
        let row = &psf[i * n..(i + 1) * n];
        let out = &mut tmp[i * k..(i + 1) * k];
        for (s, (j0, w)) in row.iter().zip(weights) {
            for (t, &wt) in w.iter().enumerate() {
                out[j0 + t] += s * wt;
            }
        }
    }
    // Along columns: PSF rows → kernel rows.
    for (i, (j0, w)) in weights.iter().enumerate() {
        let src = &tmp[i * k..(i + 1) * k];
        for (t, &wt) in w.iter().enumerate() {
            let dst = &mut kernel[(j0 + t) * k..(j0 + t + 1) * k];
            for (d, &s) in dst.iter_mut().zip(src) {
                *d += wt * s;
            }
        }
    }
}

/// [`resample_psf_into`] for the three channels at once, in parallel, with the tables made once: PSF rows
/// in parallel along rows, then kernel rows in parallel along columns, each kernel column (row) gathering
/// its PSF columns (rows) through the inverted weights in the same (increasing) order the serial pass adds them, so the bits
/// are those of [`resample_psf_into`] whatever the thread count. Allocates nothing.
pub struct KernelResampler {
    /// PSF side N.
    pub n: usize,
    /// Kernel side k = 2r + 1.
    pub k: usize,
    /// Per kernel index, the PSF indices that cover it with their weights, in increasing PSF index.
    inverse: Vec<Vec<(u32, f32)>>,
    /// Per channel, the row pass's N × k result.
    tmp: [Vec<f32>; 3],
}

impl KernelResampler {
    /// Tables for PSFs of side `n` at `q` image pixels per PSF sample into kernels of half-width `r`.
    pub fn new(n: usize, q: f64, r: usize) -> Self {
        let k = 2 * r + 1;
        let weights = overlap_weights(n, q, r);
        let mut inverse = vec![Vec::new(); k];
        for (i, (j0, w)) in weights.iter().enumerate() {
            for (t, &wt) in w.iter().enumerate() {
                inverse[j0 + t].push((i as u32, wt));
            }
        }
        let plane = || vec![0f32; n * k];
        Self {
            n,
            k,
            inverse,
            tmp: [plane(), plane(), plane()],
        }
    }

    /// The three PSF planes (N × N) into the three kernels (k × k), not normalised.
    pub fn resample(&mut self, psf: [&[f32]; 3], kernels: [&mut [f32]; 3]) {
        let (n, k) = (self.n, self.k);
        let inverse = &self.inverse;
        self.tmp
            .par_iter_mut()
            .zip(psf)
            .zip(kernels)
            .for_each(|((tmp, psf), kernel)| {
                // Along rows: PSF columns → kernel columns, each kernel column summing its PSF
                // columns through the inverted weights, in the serial pass's increasing order (so the
                // same bits), as one short contiguous run instead of a scatter from every PSF sample.
                tmp.par_chunks_mut(k)
                    .zip(psf.par_chunks(n))
                    .for_each(|(out, row)| {
                        for (o, sources) in out.iter_mut().zip(inverse) {
                            let mut acc = 0.0f32;
                            for &(i, wt) in sources {
                                acc += row[i as usize] * wt;
                            }
                            *o = acc;
                        }
                    });
                // Along columns: PSF rows → kernel rows.
                let tmp = &*tmp;
                kernel
                    .par_chunks_mut(k)
                    .zip(inverse)
                    .for_each(|(dst, sources)| {
                        dst.fill(0.0);
                        for &(i, wt) in sources {
                            let src = &tmp[i as usize * k..(i as usize + 1) * k];
                            for (d, &s) in dst.iter_mut().zip(src) {
                                *d += wt * s;
                            }
                        }
                    });
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parallel_resampling_has_the_bits_of_the_serial_pass() {
        let n = 64;
        for (q, r) in [
            (0.17, kernel_radius(64, 0.17)),
            (0.61, 9),
            (1.7, kernel_radius(64, 1.7)),
        ] {
            let k = 2 * r + 1;
            let planes: Vec<Vec<f32>> = (0..3)
                .map(|c| {
                    (0..n * n)
                        .map(|i| ((i * (7 + c)) % 97) as f32 / 97.0)
                        .collect()
                })
                .collect();
            let mut fast = vec![vec![0f32; k * k]; 3];
            let mut resampler = KernelResampler::new(n, q, r);
            {
                let [a, b, c] = &mut fast[..] else {
                    unreachable!()
                };
                resampler.resample([&planes[0], &planes[1], &planes[2]], [a, b, c]);
            }
            let weights = overlap_weights(n, q, r);
            for (c, plane) in planes.iter().enumerate() {
                let (mut tmp, mut serial) = (vec![0f32; n * k], vec![0f32; k * k]);
                resample_psf_into(plane, n, &weights, k, &mut tmp, &mut serial);
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&fast[c]), bits(&serial), "q {q}, channel {c}");
                assert!(serial.iter().sum::<f32>() > 0.0);
            }
        }
    }
}
