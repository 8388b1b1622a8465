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
//! For kernels small against the frame, overlap-save tiles ([`TiledConvolver`]) do the same per tile, two
//! tiles at a time as one complex plane. Plans and buffers are made once per size. Channels run in
//! parallel.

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

/// [`resample_psf_into`] for the three channels at once, in parallel, with the tables made once: PSF rows
/// in parallel along rows, then kernel rows in parallel along columns, each kernel row gathering its PSF
/// rows through the inverted weights in the same (increasing) order the serial pass adds them, so the bits
/// are those of [`resample_psf_into`] whatever the thread count. Allocates nothing.
pub struct KernelResampler {
    /// PSF side N.
    pub n: usize,
    /// Kernel side k = 2r + 1.
    pub k: usize,
    /// Per PSF index, the first kernel index it covers and its weights ([`overlap_weights`]).
    weights: Vec<(usize, Vec<f32>)>,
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
            weights,
            inverse,
            tmp: [plane(), plane(), plane()],
        }
    }

    /// The three PSF planes (N × N) into the three kernels (k × k), not normalised.
    pub fn resample(&mut self, psf: [&[f32]; 3], kernels: [&mut [f32]; 3]) {
        let (n, k) = (self.n, self.k);
        let (weights, inverse) = (&self.weights, &self.inverse);
        self.tmp
            .par_iter_mut()
            .zip(psf)
            .zip(kernels)
            .for_each(|((tmp, psf), kernel)| {
                // Along rows: PSF columns → kernel columns.
                tmp.par_chunks_mut(k)
                    .zip(psf.par_chunks(n))
                    .for_each(|(out, row)| {
                        out.fill(0.0);
                        for (s, (j0, w)) in row.iter().zip(weights) {
                            for (t, &wt) in w.iter().enumerate() {
                                out[j0 + t] += s * wt;
                            }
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
        let (pw, ph) = (smooth_size(w + k - 1), smooth_size(h + k - 1));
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
        assert!(
            k <= self.k && k % 2 == 1,
            "kernel side {k} must be odd and at most {}",
            self.k
        );
        let (w, h, (pw, ph)) = (self.w, self.h, self.padded);
        let Plans2d {
            r2c,
            c2r,
            col_fwd,
            col_inv,
        } = &self.plans;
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
                    inverse_row(c2r.as_ref(), row, &mut ch.real, &mut ch.scratch_c2r);
                    for (o, v) in out[y * w..(y + 1) * w].iter_mut().zip(&ch.real[r..r + w]) {
                        *o = v * norm;
                    }
                }
            });
    }
}

/// One worker's buffers for [`TiledConvolver`]: a pair of tiles packed as one complex M × M plane, its
/// transpose, and the FFT scratch.
struct TileScratch {
    rows: Vec<Complex32>,
    trans: Vec<Complex32>,
    scratch: Vec<Complex32>,
}

/// Overlap-save FFT convolution in M × M tiles, for kernels much smaller than the image (the usual case:
/// a 512² PSF spanning 1.7° covers about 47 pixels of a 40°, 1080-line frame).
///
/// Each tile yields B = M − k + 1 output pixels per side: the input patch starting r = k/2 pixels before
/// the block (zero outside the image) is transformed, multiplied by the kernel's M × M spectrum and
/// transformed back; outputs (i, j) with i, j ≥ 2r are free of circular wrap-around (the linear result at
/// block pixel (i − 2r, j − 2r)).
///
/// Two tiles of one channel, one above the other, travel as one complex plane z = a + i·b: the kernel is
/// real, so IFFT(FFT(z)·K) = a ⊛ k + i·(b ⊛ k) and the pair costs one complex transform each way, with no
/// real-to-complex packing step (which, measured, cost as much as a fifth of the real transforms). Rows
/// that are zero in both tiles are not transformed, and only the rows that hold output are transformed
/// back. A pair's buffers fit in cache, and channels × pairs of tile rows run in parallel, one
/// preallocated scratch set each, so nothing is allocated per frame and every output pixel comes from one
/// fixed sequence of operations whatever the thread count.
pub struct TiledConvolver {
    /// Image width.
    pub w: usize,
    /// Image height.
    pub h: usize,
    /// Largest kernel side.
    pub k: usize,
    /// Tile side M.
    pub m: usize,
    /// Output block side B = M − k + 1.
    pub block: usize,
    fwd: Arc<dyn Fft<f32>>,
    inv: Arc<dyn Fft<f32>>,
    /// Per channel: the kernel's spectrum, transposed (M × M).
    kernel_spectra: Vec<Vec<Complex32>>,
    /// One scratch set per channel and pair of tile rows (channel-major).
    units: Vec<TileScratch>,
}

impl TiledConvolver {
    /// Plans M × M tiles for `channels` planes of w × h and kernels up to k × k (needs M ≥ k).
    pub fn new(w: usize, h: usize, k: usize, m: usize, channels: usize) -> Self {
        assert!(
            m >= k && k % 2 == 1,
            "tile side {m} must be at least the odd kernel side {k}"
        );
        let block = m - k + 1;
        let mut planner = FftPlanner::<f32>::new();
        let (fwd, inv) = (planner.plan_fft_forward(m), planner.plan_fft_inverse(m));
        let zero = Complex32::new(0.0, 0.0);
        let len = fwd
            .get_inplace_scratch_len()
            .max(inv.get_inplace_scratch_len());
        let scratch = || TileScratch {
            rows: vec![zero; m * m],
            trans: vec![zero; m * m],
            scratch: vec![zero; len],
        };
        let pairs = Self::pairs(h, block);
        let units = (0..pairs * channels).map(|_| scratch()).collect();
        Self {
            w,
            h,
            k,
            m,
            block,
            fwd,
            inv,
            kernel_spectra: vec![vec![zero; m * m]; channels],
            units,
        }
    }

    /// Pairs of tile rows for height `h` and block `block`.
    fn pairs(h: usize, block: usize) -> usize {
        h.div_ceil(block).div_ceil(2).max(1)
    }

    /// Relative cost (FFT butterflies per channel, in real M × M transforms of M² log₂ M² each) of tiles of
    /// side `m` for this frame and kernel: each pair of tiles is one complex M × M transform (two real
    /// ones) each way, an unpaired last row costing a pair, plus the kernel's. Sides with a factor 3 or 5
    /// count 1.4× per butterfly: rustfft's power-of-two AVX kernels are that much faster (measured, one
    /// thread, 1080p, k = 47: tiles of 256 took 49.8 ms where the butterfly count alone made 320, at
    /// 53.2 ms, 1.32× cheaper).
    pub fn cost(w: usize, h: usize, k: usize, m: usize) -> f64 {
        let block = (m + 1).saturating_sub(k).max(1);
        let pairs = (w.div_ceil(block) * Self::pairs(h, block)) as f64;
        let per_fft = (m * m) as f64 * ((m * m) as f64).log2();
        let radix = if m.is_power_of_two() { 1.0 } else { 1.4 };
        (4.0 * pairs + 2.0) * per_fft * radix
    }

    /// The forward 2-D transform of the M × M patches of `src` (sw × sh, zero outside) with corners
    /// (x0, ya) (real part) and (x0, yb) (imaginary part, if any), into `s.trans` (transposed).
    #[allow(clippy::too_many_arguments)]
    fn forward(
        &self,
        s: &mut TileScratch,
        src: &[f32],
        sw: usize,
        sh: usize,
        x0: isize,
        ya: isize,
        yb: Option<isize>,
    ) {
        let m = self.m;
        let zero = Complex32::new(0.0, 0.0);
        // The patch's columns that lie inside the plane.
        let xa = x0.max(0) as usize;
        let xb = ((x0 + m as isize).min(sw as isize)).max(xa as isize) as usize;
        let at = (xa as isize - x0) as usize;
        let inside = |y: isize| (y >= 0 && y < sh as isize && xa < xb).then_some(y as usize);
        let len = xb - xa;
        for (i, row) in s.rows.chunks_exact_mut(m).enumerate() {
            let line = |y: Option<usize>| y.map(|y| &src[y * sw + xa..y * sw + xb]);
            let a = line(inside(ya + i as isize));
            let b = line(yb.and_then(|yb| inside(yb + i as isize)));
            if a.is_none() && b.is_none() {
                row.fill(zero);
                continue;
            }
            // One pass: zeros around the patch's columns, (a, b) pairs inside.
            row[..at].fill(zero);
            row[at + len..].fill(zero);
            let patch = &mut row[at..at + len];
            match (a, b) {
                (Some(a), Some(b)) => {
                    for ((z, &re), &im) in patch.iter_mut().zip(a).zip(b) {
                        *z = Complex32::new(re, im);
                    }
                }
                (Some(a), None) => {
                    for (z, &re) in patch.iter_mut().zip(a) {
                        *z = Complex32::new(re, 0.0);
                    }
                }
                (None, Some(b)) => {
                    for (z, &im) in patch.iter_mut().zip(b) {
                        *z = Complex32::new(0.0, im);
                    }
                }
                (None, None) => unreachable!("handled above"),
            }
            self.fwd.process_with_scratch(row, &mut s.scratch);
        }
        transpose::transpose(&s.rows, &mut s.trans, m, m);
        self.fwd.process_with_scratch(&mut s.trans, &mut s.scratch);
    }

    /// Convolves plane c of `images` with kernel c of `kernels` (side `k`, centred), writing w × h results
    /// into `out`. Channels × pairs of tile rows in parallel; allocates nothing.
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
        let (w, h, m, block) = (self.w, self.h, self.m, self.block);
        let r = k / 2;
        // The kernels' spectra in parallel, each in its channel's first scratch set.
        let mut spectra = std::mem::take(&mut self.kernel_spectra);
        let mut units = std::mem::take(&mut self.units);
        let pairs = Self::pairs(h, block);
        let this = &*self;
        spectra
            .par_iter_mut()
            .zip(units.par_chunks_mut(pairs))
            .zip(kernels)
            .for_each(|((spectrum, scratches), kernel)| {
                let s = &mut scratches[0];
                this.forward(s, kernel, k, k, 0, 0, None);
                spectrum.copy_from_slice(&s.trans);
            });
        let norm = 1.0 / (m * m) as f32;
        let spectra_ref = &spectra;
        let chunk = 2 * block * w;
        // Channels × pairs of tile rows in parallel (9 units for 1080p in tiles of 256).
        units
            .par_chunks_mut(pairs)
            .zip(out.into_par_iter())
            .enumerate()
            .for_each(|(c, (scratches, out))| {
                scratches
                    .par_iter_mut()
                    .zip(out.par_chunks_mut(chunk))
                    .enumerate()
                    .for_each(|(p, (s, out))| {
                        let oy = 2 * p * block;
                        let rows_a = block.min(h - oy);
                        let rows_b = block.min(h.saturating_sub(oy + block));
                        let yb = (rows_b > 0).then_some((oy + block) as isize - r as isize);
                        for ox in (0..w).step_by(block) {
                            let cols_here = block.min(w - ox);
                            this.forward(
                                s,
                                images[c],
                                w,
                                h,
                                ox as isize - r as isize,
                                oy as isize - r as isize,
                                yb,
                            );
                            for (v, kk) in s.trans.iter_mut().zip(&spectra_ref[c]) {
                                *v *= kk;
                            }
                            this.inv.process_with_scratch(&mut s.trans, &mut s.scratch);
                            transpose::transpose(&s.trans, &mut s.rows, m, m);
                            for i in 0..rows_a.max(rows_b) {
                                let row = &mut s.rows[(i + 2 * r) * m..(i + 2 * r + 1) * m];
                                this.inv.process_with_scratch(row, &mut s.scratch);
                                let row = &row[2 * r..2 * r + cols_here];
                                if i < rows_a {
                                    let dst = &mut out[i * w + ox..i * w + ox + cols_here];
                                    for (o, v) in dst.iter_mut().zip(row) {
                                        *o = v.re * norm;
                                    }
                                }
                                if i < rows_b {
                                    let at = (block + i) * w + ox;
                                    for (o, v) in out[at..at + cols_here].iter_mut().zip(row) {
                                        *o = v.im * norm;
                                    }
                                }
                            }
                        }
                    });
            });
        self.kernel_spectra = spectra;
        self.units = units;
    }
}

/// The convolver a frame uses: overlap-save tiles when the kernel is small against the frame (the
/// usual case), one whole padded plane otherwise. [`Convolver::new`] picks the tile side with the fewest
/// FFT butterflies, counting the whole plane's as 1.5× for its cache misses (its spectra do not fit in
/// cache; measured: 1080p with a 47-pixel kernel, tiles of 192 take less than half the time).
pub enum Convolver {
    /// [`FftConvolver`] over the whole padded frame.
    Whole(FftConvolver),
    /// [`TiledConvolver`].
    Tiled(TiledConvolver),
}

/// Tile sides [`Convolver::new`] considers (5-smooth).
pub const TILE_SIDES: [usize; 10] = [64, 96, 128, 160, 192, 256, 320, 384, 480, 512];

impl Convolver {
    /// The cheaper convolver for three planes of w × h and kernels up to k × k.
    pub fn new(w: usize, h: usize, k: usize) -> Self {
        let (pw, ph) = (smooth_size(w + k - 1), smooth_size(h + k - 1));
        let whole = 1.5 * 3.0 * (pw * ph) as f64 * ((pw * ph) as f64).log2();
        let best = TILE_SIDES
            .iter()
            .filter(|&&m| m + 1 >= 2 * k)
            .map(|&m| (TiledConvolver::cost(w, h, k, m), m))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        match best {
            Some((cost, m)) if cost < whole => Convolver::Tiled(TiledConvolver::new(w, h, k, m, 3)),
            _ => Convolver::Whole(FftConvolver::new(w, h, k, 3)),
        }
    }

    /// Convolves plane c of `images` with kernel c of `kernels`; see [`FftConvolver::convolve`].
    pub fn convolve(
        &mut self,
        images: [&[f32]; 3],
        kernels: [&[f32]; 3],
        k: usize,
        out: [&mut [f32]; 3],
    ) {
        match self {
            Convolver::Whole(c) => c.convolve(images, kernels, k, out),
            Convolver::Tiled(c) => c.convolve(images, kernels, k, out),
        }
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
