//! Overlap-save FFT convolution in M × M tiles, two tiles of a channel as one complex plane.

use std::sync::Arc;

use rayon::prelude::*;
use rustfft::num_complex::Complex32;
use rustfft::{Fft, FftPlanner};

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
