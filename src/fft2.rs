//! The 2-D FFT of the aperture (rows, transpose, rows, transpose) with plans and scratch made once, and
//! the naive DFT that tests it.
//!
//! Convention: F[k, l] = Σₘ Σₙ P[m, n] exp(−2πi (k m + l n)/N), unnormalised, DC at [0, 0] (as rustfft).
//! Parseval: Σ |F|² = N² Σ |P|².

use std::sync::Arc;

use rustfft::num_complex::Complex32;
use rustfft::{Fft, FftPlanner};

/// A forward N × N complex FFT with its plan and buffers.
pub struct Fft2 {
    /// Side length N.
    pub n: usize,
    fft: Arc<dyn Fft<f32>>,
    scratch: Vec<Complex32>,
    transposed: Vec<Complex32>,
}

impl Fft2 {
    /// Plans the FFT of side `n` (any size; fastest for 2^a·3^b).
    pub fn new(n: usize) -> Self {
        let fft = FftPlanner::new().plan_fft_forward(n);
        let scratch = vec![Complex32::new(0.0, 0.0); fft.get_inplace_scratch_len()];
        Self {
            n,
            fft,
            scratch,
            transposed: vec![Complex32::new(0.0, 0.0); n * n],
        }
    }

    /// Transforms `data` (N × N, row-major) in place. Allocates nothing.
    pub fn forward(&mut self, data: &mut [Complex32]) {
        let n = self.n;
        assert_eq!(
            data.len(),
            n * n,
            "Fft2 of side {n} given {} samples",
            data.len()
        );
        // Rows, transpose, rows (the columns), transpose back.
        self.fft.process_with_scratch(data, &mut self.scratch);
        transpose::transpose(data, &mut self.transposed, n, n);
        self.fft
            .process_with_scratch(&mut self.transposed, &mut self.scratch);
        transpose::transpose(&self.transposed, data, n, n);
    }
}

/// The oracle: a naive 2-D DFT in f64, O(N⁴). For tests on small grids.
pub fn naive_dft2(data: &[Complex32], n: usize) -> Vec<rustfft::num_complex::Complex64> {
    use rustfft::num_complex::Complex64;
    let mut out = vec![Complex64::new(0.0, 0.0); n * n];
    for k in 0..n {
        for l in 0..n {
            let mut sum = Complex64::new(0.0, 0.0);
            for m in 0..n {
                for q in 0..n {
                    let phase = -std::f64::consts::TAU * (((k * m + l * q) % n) as f64) / n as f64;
                    let p = data[m * n + q];
                    sum += Complex64::new(f64::from(p.re), f64::from(p.im))
                        * Complex64::from_polar(1.0, phase);
                }
            }
            out[k * n + l] = sum;
        }
    }
    out
}
