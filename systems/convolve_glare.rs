//! Reads `Psf` (this frame's RGB PSF) and `SourceFrame` (the HDR frame with its margin); writes
//! `Composite::output`, the frame with glare (cd/m², margin cropped).
//!
//! The PSF is resampled to the image's angular grid (area-weighted, see `convolve`), each channel
//! normalised to sum 1, and convolved (linear FFT convolution) with the pixels brighter than
//! `glare.threshold_cd_m2`; the others pass through unchanged. Energy is conserved: Σ output = Σ input up
//! to the light the PSF carries beyond the frame. A closed eye (a full blink: no light through the pupil)
//! sees a black frame.

use bevy_ecs::prelude::*;

use crate::glare::composite::{
    Composite, SourceFrame, crop_and_restore, normalise_kernels, split_bright,
};
use crate::psf::Psf;

/// Composites this frame's glare.
pub fn convolve_glare(psf: Res<Psf>, source: Res<SourceFrame>, mut composite: ResMut<Composite>) {
    let Composite {
        size: (w, h),
        margin,
        resampler,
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
    // The kernel: the PSF on the image's grid, each channel summing to 1.
    *closed = psf.transmitted_mm2 <= 0.0;
    {
        let [k0, k1, k2] = kernels;
        let [p0, p1, p2] = &psf.rgb;
        resampler.resample([p0, p1, p2], [k0, k1, k2]);
    }
    normalise_kernels(kernels);
    let src = &source.image;
    let (fw, fh) = (src.width, src.height);
    assert!(
        fw == w + 2 * m && fh == h + 2 * m,
        "source {fw}x{fh} does not match frame {w}x{h} + margin {m}"
    );
    // Split: pixels above the threshold are convolved, the rest pass through.
    split_bright(src, glare.threshold_cd_m2 as f32, bright);
    let [b0, b1, b2] = bright;
    let [o0, o1, o2] = convolved;
    let [k0, k1, k2] = kernels;
    convolver.convolve([b0, b1, b2], [k0, k1, k2], k, [o0, o1, o2]);
    // Crop the margin; add back what passed through (the source minus its bright part).
    if *closed {
        output.rgb.fill([0.0; 3]);
        return;
    }
    crop_and_restore(src, [b0, b1, b2], [o0, o1, o2], m, output);
}
