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

pub mod direct;
pub mod resample;
pub mod tiled;
pub mod whole;

pub use direct::convolve_direct;
pub use resample::{
    KernelResampler, kernel_radius, overlap_weights, resample_psf, resample_psf_into,
};
pub use tiled::TiledConvolver;
pub use whole::{FftConvolver, smooth_size};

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
