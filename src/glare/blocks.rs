//! Moving light between a frame and its coarse levels: f × f block sums down, bilinear interpolation
//! (divided by f², so the light is kept away from the edges) up. Used by the wide part's levels.

use rayon::prelude::*;

/// Sums f × f blocks of the three fw-wide planes `src` into the cw × ch planes `dst` (partial blocks at
/// the edges), coarse rows in parallel: each coarse row first adds its f image rows into its row of
/// `scratch` (three planes of ch × fw; contiguous, vectorised), then sums that row's blocks of f.
pub fn downsample(
    src: [&[f32]; 3],
    fw: usize,
    f: usize,
    dst: &mut [Vec<f32>; 3],
    (cw, ch): (usize, usize),
    scratch: &mut [Vec<f32>; 3],
) {
    let fh = src[0].len() / fw;
    for ((dst, src), scratch) in dst.iter_mut().zip(src).zip(scratch.iter_mut()) {
        dst.par_chunks_mut(cw)
            .zip(scratch.par_chunks_mut(fw))
            .enumerate()
            .for_each(|(cy, (row, acc))| {
                debug_assert!(cy < ch);
                acc.fill(0.0);
                for y in cy * f..((cy + 1) * f).min(fh) {
                    for (a, v) in acc.iter_mut().zip(&src[y * fw..(y + 1) * fw]) {
                        *a += v;
                    }
                }
                for (o, block) in row.iter_mut().zip(acc.chunks(f)) {
                    *o = block.iter().sum::<f32>();
                }
            });
    }
}

/// The two coarse samples around image position `p` (coarse centres at f·(i + ½)) on an axis of `n`
/// coarse samples, and the weight of the second; clamped at the edges.
pub fn bilinear_at(p: usize, n: usize, f: usize) -> (usize, usize, f32) {
    let x = ((p as f64 + 0.5) / f as f64 - 0.5).clamp(0.0, (n - 1) as f64);
    let i = (x.floor() as usize).min(n.saturating_sub(2));
    let fr = if n > 1 { (x - i as f64) as f32 } else { 0.0 };
    (i, (i + 1).min(n - 1), fr)
}

/// Adds the bilinear interpolation of the three cw × ch planes `coarse` (`size`; its pixel centres at
/// f·(i + ½) image pixels), divided by f², to every pixel of the fw-wide planes `dst`, with the image
/// columns' samples `columns` from [`bilinear_at`].
pub fn upsample_add(
    coarse: &[Vec<f32>; 3],
    (cw, ch): (usize, usize),
    f: usize,
    columns: &[(usize, usize, f32)],
    dst: [&mut [f32]; 3],
    fw: usize,
) {
    let inv = 1.0 / (f * f) as f32;
    let [d0, d1, d2] = dst;
    d0.par_chunks_mut(fw)
        .zip(d1.par_chunks_mut(fw))
        .zip(d2.par_chunks_mut(fw))
        .enumerate()
        .for_each(|(y, ((a, b), c))| {
            let (i0, i1, fy) = bilinear_at(y, ch, f);
            for (row, coarse) in [a, b, c].into_iter().zip(coarse) {
                let (r0, r1) = (
                    &coarse[i0 * cw..(i0 + 1) * cw],
                    &coarse[i1 * cw..(i1 + 1) * cw],
                );
                for (o, &(j0, j1, fx)) in row.iter_mut().zip(columns) {
                    let top = r0[j0] * (1.0 - fx) + r0[j1] * fx;
                    let bottom = r1[j0] * (1.0 - fx) + r1[j1] * fx;
                    *o += (top * (1.0 - fy) + bottom * fy) * inv;
                }
            }
        });
}
