//! Reads `Psf` (this frame's RGB PSF) and `SourceFrame` (the HDR frame with its margin); writes
//! `Composite::output`, the frame with glare (cd/m², margin cropped).
//!
//! The PSF is resampled to the image's angular grid (area-weighted, see `convolve`), each channel
//! normalised to sum 1, and convolved (linear FFT convolution) with the pixels brighter than
//! `glare.threshold_cd_m2`; the others pass through unchanged. Energy is conserved: Σ output = Σ input up
//! to the light the PSF carries beyond the frame. A closed eye (a full blink: no light through the pupil)
//! sees a black frame.

use bevy_ecs::prelude::*;
use rayon::prelude::*;

use crate::glare::composite::{Composite, SourceFrame};
use crate::psf::Psf;
use crate::util::colour::luminance;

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
    for kernel in kernels.iter_mut() {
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
    // Split: pixels above the threshold are convolved, the rest pass through (rows in parallel).
    let threshold = glare.threshold_cd_m2 as f32;
    let [b0, b1, b2] = bright;
    src.rgb
        .par_chunks(fw)
        .zip(b0.par_chunks_mut(fw))
        .zip(b1.par_chunks_mut(fw))
        .zip(b2.par_chunks_mut(fw))
        .for_each(|(((src, b0), b1), b2)| {
            for (((p, r), g), b) in src
                .iter()
                .zip(b0.iter_mut())
                .zip(b1.iter_mut())
                .zip(b2.iter_mut())
            {
                let convolve = threshold <= 0.0 || luminance(glam::Vec3::from(*p)) > threshold;
                let keep = if convolve { 1.0 } else { 0.0 };
                (*r, *g, *b) = (p[0] * keep, p[1] * keep, p[2] * keep);
            }
        });
    let [o0, o1, o2] = convolved;
    let [k0, k1, k2] = kernels;
    convolver.convolve([b0, b1, b2], [k0, k1, k2], k, [o0, o1, o2]);
    // Crop the margin; add back what passed through (the source minus its bright part).
    if *closed {
        output.rgb.fill([0.0; 3]);
        return;
    }
    let (b0, b1, b2) = (&*b0, &*b1, &*b2);
    let (o0, o1, o2) = (&*o0, &*o1, &*o2);
    output
        .rgb
        .par_chunks_exact_mut(w)
        .enumerate()
        .for_each(|(y, dst)| {
            let i = (y + m) * fw + m;
            let p = &src.rgb[i..i + w];
            let (b0, b1, b2) = (&b0[i..i + w], &b1[i..i + w], &b2[i..i + w]);
            let (o0, o1, o2) = (&o0[i..i + w], &o1[i..i + w], &o2[i..i + w]);
            for (x, pixel) in dst.iter_mut().enumerate() {
                let p = p[x];
                *pixel = [
                    o0[x] + (p[0] - b0[x]),
                    o1[x] + (p[1] - b1[x]),
                    o2[x] + (p[2] - b2[x]),
                ];
            }
        });
}
