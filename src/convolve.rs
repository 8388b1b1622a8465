//! Glare composition: the frame's PSF resampled to the image's angular grid, and a linear (not circular)
//! FFT convolution of the HDR image with it, with the slow direct convolution beside it as the oracle.
//!
//! Resampling is area-weighted and separable: PSF sample i (angular spacing Δ_psf, centre N/2) covers
//! [(i − N/2 − ½)q, (i − N/2 + ½)q] image pixels, q = Δ_psf·scale/Δ_image; it gives each kernel pixel
//! the share of its value that the overlap of the two intervals is of q. Energy is conserved exactly, and
//! the pattern keeps its angular size. Each channel of the kernel is then normalised to sum 1: the PSF
//! redistributes light and the image pixel carries its colour.
//!
//! Convolution: out = img ⊛ K with the kernel centred, computed as IFFT(FFT(img_pad)·FFT(K_pad)) on a
//! grid padded to at least (W + k − 1) × (H + k − 1), so nothing wraps around an edge; real-to-complex
//! transforms along rows (realfft), complex along columns (rustfft, on the transposed half spectrum).
//! Plans and buffers are made once per size. Channels run in parallel.

use std::sync::Arc;

use rayon::prelude::*;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex32;
use rustfft::{Fft, FftPlanner};

/// 1-D area-overlap weights: for each source sample (centred at n/2, width q in target pixels) the
/// target pixels (centred at r, width 1) it overlaps, as (first target, weights). Weights sum to 1 per
/// source sample.
pub fn overlap_weights(n: usize, q: f64, r: usize) -> Vec<(usize, Vec<f32>)> {
    let c = (n / 2) as f64;
    (0..n)
        .map(|i| {
            let (a, b) = (
                (i as f64 - c - 0.5) * q + r as f64,
                (i as f64 - c + 0.5) * q + r as f64,
            );
            // Target pixel j covers [j − ½, j + ½].
            let j0 = (a + 0.5).floor().max(0.0) as usize;
            let j1 = ((b + 0.5).ceil() as usize).min(2 * r + 1);
            let w: Vec<f32> = (j0..j1.max(j0))
                .map(|j| (((j as f64 + 0.5).min(b) - (j as f64 - 0.5).max(a)).max(0.0) / q) as f32)
                .collect();
            (j0, w)
        })
        .collect()
}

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

/// The oracle: direct linear convolution of a w × h plane with a centred k × k kernel (zero outside).
pub fn convolve_direct(image: &[f32], w: usize, h: usize, kernel: &[f32], k: usize) -> Vec<f64> {
    let r = (k / 2) as isize;
    let mut out = vec![0f64; w * h];
    for y in 0..h as isize {
        for x in 0..w as isize {
            let mut sum = 0f64;
            for ky in -r..=r {
                for kx in -r..=r {
                    let (sx, sy) = (x - kx, y - ky);
                    if sx >= 0 && sy >= 0 && sx < w as isize && sy < h as isize {
                        sum += f64::from(image[(sy as usize) * w + sx as usize])
                            * f64::from(kernel[((ky + r) as usize) * k + (kx + r) as usize]);
                    }
                }
            }
            out[(y as usize) * w + x as usize] = sum;
        }
    }
    out
}

/// The next size ≥ n whose prime factors are 2, 3 and 5 (fast FFT sizes).
pub fn smooth_size(n: usize) -> usize {
    (n.max(1)..)
        .find(|&m| {
            let mut x = m;
            for p in [2, 3, 5] {
                while x % p == 0 {
                    x /= p;
                }
            }
            x == 1
        })
        .expect("a 5-smooth number exists")
}

/// One channel's buffers: the row spectra (H_pad × (W_pad/2 + 1)), their transpose for the column pass,
/// and the kernel's transposed spectrum.
struct Channel {
    rows: Vec<Complex32>,
    columns: Vec<Complex32>,
    kernel_columns: Vec<Complex32>,
    real: Vec<f32>,
    scratch_r2c: Vec<Complex32>,
    scratch_c2r: Vec<Complex32>,
    scratch_col: Vec<Complex32>,
}

/// FFT convolution of w × h planes with centred kernels of side ≤ k, plans and buffers made once.
/// Rows are real-to-complex transforms; the column pass transposes the half spectrum so that all its
/// FFTs run as one batched, contiguous call.
pub struct FftConvolver {
    /// Image width.
    pub w: usize,
    /// Image height.
    pub h: usize,
    /// Largest kernel side.
    pub k: usize,
    /// Padded width and height.
    pub padded: (usize, usize),
    r2c: Arc<dyn RealToComplex<f32>>,
    c2r: Arc<dyn ComplexToReal<f32>>,
    col_fwd: Arc<dyn Fft<f32>>,
    col_inv: Arc<dyn Fft<f32>>,
    channels: Vec<Channel>,
}

impl FftConvolver {
    /// Plans for `channels` planes of w × h and kernels up to k × k.
    pub fn new(w: usize, h: usize, k: usize, channels: usize) -> Self {
        let (pw, ph) = (smooth_size(w + k - 1), smooth_size(h + k - 1));
        let mut real_planner = RealFftPlanner::<f32>::new();
        let r2c = real_planner.plan_fft_forward(pw);
        let c2r = real_planner.plan_fft_inverse(pw);
        let mut planner = FftPlanner::<f32>::new();
        let col_fwd = planner.plan_fft_forward(ph);
        let col_inv = planner.plan_fft_inverse(ph);
        let half = pw / 2 + 1;
        let zero = Complex32::new(0.0, 0.0);
        let make = || Channel {
            rows: vec![zero; half * ph],
            columns: vec![zero; half * ph],
            kernel_columns: vec![zero; half * ph],
            real: vec![0.0; pw],
            scratch_r2c: r2c.make_scratch_vec(),
            scratch_c2r: c2r.make_scratch_vec(),
            scratch_col: vec![
                zero;
                col_fwd
                    .get_inplace_scratch_len()
                    .max(col_inv.get_inplace_scratch_len())
            ],
        };
        let channels = (0..channels).map(|_| make()).collect();
        Self {
            w,
            h,
            k,
            padded: (pw, ph),
            r2c,
            c2r,
            col_fwd,
            col_inv,
            channels,
        }
    }

    /// Convolves plane c of `images` with kernel c of `kernels` (side `k`, centred), writing w × h results
    /// into `out` (same pixel grid as the input). Channels in parallel; allocates nothing.
    pub fn convolve(
        &mut self,
        images: [&[f32]; 3],
        kernels: [&[f32]; 3],
        k: usize,
        out: [&mut [f32]; 3],
    ) {
        assert!(
            k <= self.k && k % 2 == 1,
            "kernel side {k} must be odd and at most {}",
            self.k
        );
        let (w, h, (pw, ph)) = (self.w, self.h, self.padded);
        let (r2c, c2r, col_fwd, col_inv) = (&self.r2c, &self.c2r, &self.col_fwd, &self.col_inv);
        let r = k / 2;
        let half = pw / 2 + 1;
        // 2-D forward transform of a zero-padded sw × sh plane into `columns` (transposed: half × ph).
        let forward = |ch: &mut Channel, src: &[f32], sw: usize, sh: usize, kernel: bool| {
            let zero = Complex32::new(0.0, 0.0);
            for y in 0..ph {
                let row = &mut ch.rows[y * half..(y + 1) * half];
                if y < sh {
                    ch.real.fill(0.0);
                    ch.real[..sw].copy_from_slice(&src[y * sw..(y + 1) * sw]);
                    r2c.process_with_scratch(&mut ch.real, row, &mut ch.scratch_r2c)
                        .expect("sizes fixed at planning");
                } else {
                    row.fill(zero);
                }
            }
            let target = if kernel {
                &mut ch.kernel_columns
            } else {
                &mut ch.columns
            };
            transpose::transpose(&ch.rows, target, half, ph);
            col_fwd.process_with_scratch(target, &mut ch.scratch_col);
        };
        self.channels
            .par_iter_mut()
            .zip(images)
            .zip(kernels)
            .zip(out)
            .for_each(|(((ch, image), kernel), out)| {
                forward(ch, image, w, h, false);
                forward(ch, kernel, k, k, true);
                for (s, kk) in ch.columns.iter_mut().zip(&ch.kernel_columns) {
                    *s *= kk;
                }
                // Inverse: the batched column pass, transpose back, then rows back to real; the kernel centre
                // (r, r) shifts the result.
                col_inv.process_with_scratch(&mut ch.columns, &mut ch.scratch_col);
                transpose::transpose(&ch.columns, &mut ch.rows, ph, half);
                let norm = 1.0 / (pw * ph) as f32;
                for y in 0..h {
                    let row = &mut ch.rows[(y + r) * half..(y + r + 1) * half];
                    // The DC and Nyquist bins of a real signal's spectrum have no imaginary part.
                    row[0].im = 0.0;
                    if pw % 2 == 0 {
                        row[half - 1].im = 0.0;
                    }
                    c2r.process_with_scratch(row, &mut ch.real, &mut ch.scratch_c2r)
                        .expect("sizes fixed at planning");
                    for (o, v) in out[y * w..(y + 1) * w].iter_mut().zip(&ch.real[r..r + w]) {
                        *o = v * norm;
                    }
                }
            });
    }
}
