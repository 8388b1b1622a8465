//! Reads `Psf` (this frame's RGB PSF) and `SourceFrame` (the HDR frame with its margin); writes
//! `Composite::output`, the frame with glare (cd/m², margin cropped).
//!
//! The kernel is the colour PSF on the image's angular grid: binned there straight from the bands' PSFs
//! where the world holds a [`BinnedPsf`] (`Composite::for_world` inserts one for the scaled mode; see
//! `crate::spectral::binned`), else `Psf::rgb` resampled (area-weighted, see `convolve`); each channel
//! normalised to sum 1, and convolved (linear FFT convolution) with the pixels brighter than
//! `glare.threshold_cd_m2`; the others pass through unchanged. Energy is conserved: Σ output = Σ input up
//! to the light the PSF carries beyond the frame. A closed eye (a full blink: no light through the pupil)
//! sees a black frame.
//!
//! With a wide part (`optics.wide_scatter`), the near kernel is tapered (τ of [`crate::psf::wide`]) and
//! weighted by the near field's share of each channel, plus the wide part's core (its light within the
//! near kernel's square, at full resolution), and the rest of the wide part is added from two coarser
//! levels ([`crate::glare::wide`]) over the whole frame and its margin. With `glare.brightness = "retinal"` the
//! frame is then scaled by the transmitted power over the adapted open eye's (π/4 d² at spawn), so lids,
//! squints, blinks and the pupil dim it.

use bevy_ecs::prelude::*;

use crate::glare::composite::{
    Composite, SourceFrame, brightness_gain, crop_and_restore, is_bright, normalise_kernels,
    split_bright,
};
use crate::psf::binned::BinnedPsf;
use crate::psf::{Psf, WidePsf};

/// Composites this frame's glare.
pub fn convolve_glare(
    psf: Res<Psf>,
    binned: Option<Res<BinnedPsf>>,
    wide_psf: Option<Res<WidePsf>>,
    source: Res<SourceFrame>,
    mut composite: ResMut<Composite>,
) {
    let Composite {
        size: (w, h),
        margin,
        resampler,
        r,
        glare,
        convolver,
        kernels,
        full_kernels,
        bright,
        convolved,
        output,
        closed,
        taper_mask,
        wide,
        reference_mm2,
        gain,
        ..
    } = &mut *composite;
    let (w, h, m, r) = (*w, *h, *margin, *r);
    let k = 2 * r + 1;
    // The kernel: the PSF on the image's grid, each channel summing to 1.
    *closed = psf.transmitted_mm2 <= 0.0;
    match binned.as_deref() {
        Some(binned) => {
            assert_eq!(
                binned.integrator.r, r,
                "the binned PSF's kernel does not match the composite's"
            );
            for (kernel, plane) in kernels.iter_mut().zip(&binned.rgb) {
                kernel.copy_from_slice(plane);
            }
        }
        None => {
            let [k0, k1, k2] = kernels;
            let [p0, p1, p2] = &psf.rgb;
            resampler.resample([p0, p1, p2], [k0, k1, k2]);
        }
    }
    if let Some(mask) = taper_mask {
        for kernel in kernels.iter_mut() {
            kernel
                .iter_mut()
                .zip(mask.iter())
                .for_each(|(v, m)| *v *= m);
        }
    }
    normalise_kernels(kernels);
    let wide_frame = wide_psf
        .as_ref()
        .filter(|w| w.model.is_some() && w.fill.is_some())
        .map(|w| &w.frame);
    if let Some(frame) = wide_frame {
        for (c, kernel) in kernels.iter_mut().enumerate() {
            let weight = frame.near_weight(c) as f32;
            kernel.iter_mut().for_each(|v| *v *= weight);
        }
    }
    let src = &source.image;
    let (fw, fh) = (src.width, src.height);
    assert!(
        fw == w + 2 * m && fh == h + 2 * m,
        "source {fw}x{fh} does not match frame {w}x{h} + margin {m}"
    );
    // A closed eye passes no light: the frame is black, and nothing need be split or convolved.
    if *closed {
        output.rgb.fill([0.0; 3]);
        return;
    }
    // The full-resolution kernel: the near field's plus the wide part's core (its light within the
    // near kernel's square, at the image's resolution).
    for (full, near) in full_kernels.iter_mut().zip(kernels.iter()) {
        full.copy_from_slice(near);
    }
    if let (Some(levels), Some(frame)) = (wide.as_mut(), wide_frame) {
        let [d0, d1, d2, _] = &frame.density;
        if let Some(core) = levels.core_kernels([d0, d1, d2]) {
            for (full, core) in full_kernels.iter_mut().zip(core) {
                full.iter_mut().zip(core).for_each(|(v, c)| *v += c);
            }
        }
    }
    // Split: pixels above the threshold are convolved, the rest pass through. With a wide part the
    // split also sums the bright planes' blocks into its first level, in the same pass.
    let threshold = glare.threshold_cd_m2 as f32;
    let mut wide = wide.as_mut().zip(wide_frame);
    let [b0, b1, b2] = bright;
    match &mut wide {
        Some((levels, _)) => {
            let keep = |p: &[f32; 3]| is_bright(p, threshold);
            levels.split(&src.rgb, fw, keep, [&mut *b0, &mut *b1, &mut *b2]);
        }
        None => split_bright(src, threshold, [&mut *b0, &mut *b1, &mut *b2]),
    }
    // The near field at full resolution and the wide part on its levels are independent: they run side
    // by side, so that a thread left idle by the near field's last tiles takes the wide part.
    let [o0, o1, o2] = convolved;
    let [k0, k1, k2] = full_kernels;
    let ((), levels) = rayon::join(
        || convolver.convolve([b0, b1, b2], [k0, k1, k2], k, [o0, o1, o2]),
        || {
            wide.map(|(levels, frame)| {
                let [d0, d1, d2, _] = &frame.density;
                levels.convolve([d0, d1, d2]);
                &*levels
            })
        },
    );
    // Crop the margin; add back what passed through (the source minus its bright part); scale by the
    // brightness gain in the same pass.
    *gain = brightness_gain(glare.brightness, psf.open_mm2, *reference_mm2);
    crop_and_restore(
        src,
        threshold,
        [o0, o1, o2],
        levels,
        m,
        *gain as f32,
        output,
    );
}
