//! Linear FFT convolution over one padded plane: real-to-complex rows (realfft), the half spectrum
//! transposed and its columns transformed as one batched call (rustfft).

use std::sync::Arc;

use rayon::prelude::*;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex32;
use rustfft::{Fft, FftPlanner};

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

/// The 1-D plans of a real 2-D transform of pw × ph: rows real-to-complex and back (realfft), columns
/// complex forward and inverse (rustfft), for [`FftConvolver`].
struct Plans2d {
    r2c: Arc<dyn RealToComplex<f32>>,
    c2r: Arc<dyn ComplexToReal<f32>>,
    col_fwd: Arc<dyn Fft<f32>>,
    col_inv: Arc<dyn Fft<f32>>,
}

impl Plans2d {
    fn new(pw: usize, ph: usize) -> Self {
        let mut real_planner = RealFftPlanner::<f32>::new();
        let mut planner = FftPlanner::<f32>::new();
        Self {
            r2c: real_planner.plan_fft_forward(pw),
            c2r: real_planner.plan_fft_inverse(pw),
            col_fwd: planner.plan_fft_forward(ph),
            col_inv: planner.plan_fft_inverse(ph),
        }
    }

    /// Scratch for in-place column transforms either way.
    fn column_scratch(&self) -> Vec<Complex32> {
        let len = self
            .col_fwd
            .get_inplace_scratch_len()
            .max(self.col_inv.get_inplace_scratch_len());
        vec![Complex32::new(0.0, 0.0); len]
    }
}

/// One row's half spectrum back to real samples. The DC and Nyquist bins of a real signal's spectrum
/// have no imaginary part; rounding leaves a little there, which the inverse would refuse, so it is
/// cleared first.
fn inverse_row(
    c2r: &dyn ComplexToReal<f32>,
    row: &mut [Complex32],
    real: &mut [f32],
    scratch: &mut [Complex32],
) {
    let half = row.len();
    row[0].im = 0.0;
    if real.len().is_multiple_of(2) {
        row[half - 1].im = 0.0;
    }
    c2r.process_with_scratch(row, real, scratch)
        .expect("sizes fixed at planning");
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
    plans: Plans2d,
    channels: Vec<Channel>,
}

impl FftConvolver {
    /// Plans for `channels` planes of w × h and kernels up to k × k.
    pub fn new(w: usize, h: usize, k: usize, channels: usize) -> Self {
        Self::new_rect(w, h, (k, k), channels)
    }

    /// Plans for `channels` planes of w × h and kernels up to kw × kh (`kernel` = (kw, kh)).
    pub fn new_rect(w: usize, h: usize, kernel: (usize, usize), channels: usize) -> Self {
        let (kw, kh) = kernel;
        let k = kw.max(kh);
        let (pw, ph) = (smooth_size(w + kw - 1), smooth_size(h + kh - 1));
        let plans = Plans2d::new(pw, ph);
        let half = pw / 2 + 1;
        let zero = Complex32::new(0.0, 0.0);
        let make = || Channel {
            rows: vec![zero; half * ph],
            columns: vec![zero; half * ph],
            kernel_columns: vec![zero; half * ph],
            real: vec![0.0; pw],
            scratch_r2c: plans.r2c.make_scratch_vec(),
            scratch_c2r: plans.c2r.make_scratch_vec(),
            scratch_col: plans.column_scratch(),
        };
        let channels = (0..channels).map(|_| make()).collect();
        Self {
            w,
            h,
            k,
            padded: (pw, ph),
            plans,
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
        self.convolve_rect(images, kernels, (k, k), out);
    }

    /// As [`FftConvolver::convolve`] with kernels of kw × kh (`kernel`; both odd, centred, row-major),
    /// which the padded plane must hold.
    pub fn convolve_rect(
        &mut self,
        images: [&[f32]; 3],
        kernels: [&[f32]; 3],
        kernel: (usize, usize),
        out: [&mut [f32]; 3],
    ) {
        let (kw, kh) = kernel;
        let (w, h, (pw, ph)) = (self.w, self.h, self.padded);
        assert!(
            kw % 2 == 1 && kh % 2 == 1 && w + kw - 1 <= pw && h + kh - 1 <= ph,
            "kernel {kw}x{kh} must be odd and fit the padded {pw}x{ph}"
        );
        let Plans2d {
            r2c,
            c2r,
            col_fwd,
            col_inv,
        } = &self.plans;
        let (rx, ry) = (kw / 2, kh / 2);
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
                forward(ch, kernel, kw, kh, true);
                for (s, kk) in ch.columns.iter_mut().zip(&ch.kernel_columns) {
                    *s *= kk;
                }
                // Inverse: the batched column pass, transpose back, then rows back to real; the kernel centre
                // (rx, ry) shifts the result.
                col_inv.process_with_scratch(&mut ch.columns, &mut ch.scratch_col);
                transpose::transpose(&ch.columns, &mut ch.rows, ph, half);
                let norm = 1.0 / (pw * ph) as f32;
                for y in 0..h {
                    let row = &mut ch.rows[(y + ry) * half..(y + ry + 1) * half];
                    inverse_row(c2r.as_ref(), row, &mut ch.real, &mut ch.scratch_c2r);
                    for (o, v) in out[y * w..(y + 1) * w].iter_mut().zip(&ch.real[rx..rx + w]) {
                        *o = v * norm;
                    }
                }
            });
    }
}
