//! Reads `Psf` (this frame's RGB PSF) and `SourceFrame` (the HDR frame with its margin); writes
//! `Composite::output`, the frame with glare (cd/m², margin cropped).
//!
//! The PSF is resampled to the image's angular grid (area-weighted, see `convolve`), each channel
//! normalised to sum 1, and convolved (linear FFT convolution) with the pixels brighter than
//! `glare.threshold_cd_m2`; the others pass through unchanged. Energy is conserved: Σ output = Σ input up
//! to the light the PSF carries beyond the frame. A closed eye (a full blink: no light through the pupil)
//! sees a black frame.

use bevy_ecs::prelude::*;

use crate::composite::{Composite, SourceFrame};
use crate::convolve::resample_psf_into;
use crate::psf::Psf;
use crate::scene::luminance;

/// Composites this frame's glare.
pub fn convolve_glare(psf: Res<Psf>, source: Res<SourceFrame>, mut composite: ResMut<Composite>) {
    let Composite {
        size: (w, h),
        margin,
        weights,
        scratch,
        r,
        glare,
        convolver,
        kernels,
        bright,
        convolved,
        output,
        closed,
        ..
    } = &mut *composite;
    let (w, h, m, r) = (*w, *h, *margin, *r);
    let k = 2 * r + 1;
    let n = psf.n;
    // The kernel: the PSF on the image's grid, each channel summing to 1.
    *closed = psf.transmitted_mm2 <= 0.0;
    for (c, kernel) in kernels.iter_mut().enumerate() {
        resample_psf_into(&psf.rgb[c], n, weights, k, scratch, kernel);
        let sum: f64 = kernel.iter().map(|&v| f64::from(v)).sum();
        let inv = if sum > 0.0 { (1.0 / sum) as f32 } else { 0.0 };
        kernel.iter_mut().for_each(|v| *v *= inv);
    }
    let src = &source.image;
    let (fw, fh) = (src.width, src.height);
    assert!(
        fw == w + 2 * m && fh == h + 2 * m,
        "source {fw}x{fh} does not match frame {w}x{h} + margin {m}"
    );
    // Split: pixels above the threshold are convolved, the rest pass through.
    let threshold = glare.threshold_cd_m2 as f32;
    for (i, p) in src.rgb.iter().enumerate() {
        let convolve = luminance(glam::Vec3::from(*p)) > threshold || threshold <= 0.0;
        for c in 0..3 {
            bright[c][i] = if convolve { p[c] } else { 0.0 };
        }
    }
    let [b0, b1, b2] = bright;
    let [o0, o1, o2] = convolved;
    let [k0, k1, k2] = kernels;
    convolver.convolve([b0, b1, b2], [k0, k1, k2], k, [o0, o1, o2]);
    // Crop the margin; add back what passed through.
    for y in 0..h {
        for x in 0..w {
            let i = (y + m) * fw + x + m;
            let p = src.rgb[i];
            let pixel = &mut output.rgb[y * w + x];
            for c in 0..3 {
                let passed = p[c] - [&b0, &b1, &b2][c][i];
                pixel[c] = if *closed {
                    0.0
                } else {
                    [&o0, &o1, &o2][c][i] + passed
                };
            }
        }
    }
}
