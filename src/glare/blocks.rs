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
                    add_row(acc, &src[y * fw..(y + 1) * fw]);
                }
                block_sums(acc, f, row);
            });
    }
}

/// `acc` += `row`, sample by sample (a coarse row's running sum of its image rows).
#[inline(always)]
fn add_row(acc: &mut [f32], row: &[f32]) {
    for (a, v) in acc.iter_mut().zip(row) {
        *a += v;
    }
}

/// Each coarse sample of `out` = the sum of its block of `f` samples of the summed row `acc`.
#[inline(always)]
fn block_sums(acc: &[f32], f: usize, out: &mut [f32]) {
    for (o, block) in out.iter_mut().zip(acc.chunks(f)) {
        *o = block.iter().sum::<f32>();
    }
}

/// Splits the fw-wide AoS frame `src` into the three planes `bright` (a pixel's channels where
/// `keep(pixel)`, else 0) and sums their f × f blocks into `dst` as [`downsample`] does, in one pass:
/// each coarse row splits its f image rows and adds them to its row of `scratch` while they are in
/// cache, in [`downsample`]'s order, so `dst` has its bits without reading the planes again.
#[allow(clippy::too_many_arguments)]
pub fn split_downsample(
    src: &[[f32; 3]],
    fw: usize,
    f: usize,
    keep: impl Fn(&[f32; 3]) -> bool + Sync,
    bright: [&mut [f32]; 3],
    dst: &mut [Vec<f32>; 3],
    cw: usize,
    scratch: &mut [Vec<f32>; 3],
) {
    let [b0, b1, b2] = bright;
    let [d0, d1, d2] = dst;
    let [s0, s1, s2] = scratch;
    let band = f * fw;
    src.par_chunks(band)
        .zip(b0.par_chunks_mut(band))
        .zip(b1.par_chunks_mut(band))
        .zip(b2.par_chunks_mut(band))
        .zip(d0.par_chunks_mut(cw))
        .zip(d1.par_chunks_mut(cw))
        .zip(d2.par_chunks_mut(cw))
        .zip(s0.par_chunks_mut(fw))
        .zip(s1.par_chunks_mut(fw))
        .zip(s2.par_chunks_mut(fw))
        .for_each(
            |(((((((((src, b0), b1), b2), d0), d1), d2), a0), a1), a2)| {
                for a in [&mut *a0, &mut *a1, &mut *a2] {
                    a.fill(0.0);
                }
                for (y, p) in src.chunks(fw).enumerate() {
                    let rows = y * fw..(y + 1) * fw;
                    let (r0, r1, r2) =
                        (&mut b0[rows.clone()], &mut b1[rows.clone()], &mut b2[rows]);
                    for (((p, r), g), b) in p
                        .iter()
                        .zip(r0.iter_mut())
                        .zip(r1.iter_mut())
                        .zip(r2.iter_mut())
                    {
                        let k = if keep(p) { 1.0 } else { 0.0 };
                        (*r, *g, *b) = (p[0] * k, p[1] * k, p[2] * k);
                    }
                    for (a, row) in [(&mut *a0, &*r0), (&mut *a1, &*r1), (&mut *a2, &*r2)] {
                        add_row(a, row);
                    }
                }
                for (out, acc) in [(d0, &*a0), (d1, &*a1), (d2, &*a2)] {
                    block_sums(acc, f, out);
                }
            },
        );
}

/// The two coarse samples around image position `p` (coarse centres at f·(i + ½)) on an axis of `n`
/// coarse samples, and the weight of the second; clamped at the edges.
pub fn bilinear_at(p: usize, n: usize, f: usize) -> (usize, usize, f32) {
    let x = ((p as f64 + 0.5) / f as f64 - 0.5).clamp(0.0, (n - 1) as f64);
    let i = (x.floor() as usize).min(n.saturating_sub(2));
    let fr = if n > 1 { (x - i as f64) as f32 } else { 0.0 };
    (i, (i + 1).min(n - 1), fr)
}

/// Rows i₀ and i₁ of the cw-wide plane `coarse` blended with weight f_y toward i₁ (`rows`, from
/// [`bilinear_at`]) and scaled by `scale`, into `out` (cw): one vertical blend per coarse column, so
/// that an image row's pixels each cost one horizontal blend.
pub fn blend_rows(
    coarse: &[f32],
    cw: usize,
    (i0, i1, fy): (usize, usize, f32),
    scale: f32,
    out: &mut [f32],
) {
    let (r0, r1) = (
        &coarse[i0 * cw..(i0 + 1) * cw],
        &coarse[i1 * cw..(i1 + 1) * cw],
    );
    for ((o, a), b) in out.iter_mut().zip(r0).zip(r1) {
        *o = (a + (b - a) * fy) * scale;
    }
}

/// Adds the bilinear interpolation of the three cw × ch planes `coarse` (`size`; its pixel centres at
/// f·(i + ½) image pixels), divided by f², to every pixel of the fw-wide planes `dst`, with the image
/// columns' samples `columns` from [`bilinear_at`]. Each output row blends its two coarse rows once
/// ([`blend_rows`], divided by f²), so a pixel costs one horizontal blend.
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
            let rows = bilinear_at(y, ch, f);
            let mut blended: smallvec::SmallVec<[f32; 1024]> = smallvec::smallvec![0.0; cw];
            for (row, coarse) in [a, b, c].into_iter().zip(coarse) {
                blend_rows(coarse, cw, rows, inv, &mut blended);
                for (o, &(j0, j1, fx)) in row.iter_mut().zip(columns) {
                    let (v0, v1) = (blended[j0], blended[j1]);
                    *o += v0 + (v1 - v0) * fx;
                }
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fused_split_has_the_bits_of_the_split_then_the_block_sums() {
        // Sides off the block size, so that the last coarse row and column are partial.
        let (fw, fh, f) = (37usize, 23usize, 4usize);
        let (cw, ch) = (fw.div_ceil(f), fh.div_ceil(f));
        let mut s = 7u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 40) as f32 / (1u64 << 24) as f32
        };
        let src: Vec<[f32; 3]> = (0..fw * fh).map(|_| [next(), next(), next()]).collect();
        let keep = |p: &[f32; 3]| p[0] + p[1] > 0.8;
        // The two passes.
        let split: [Vec<f32>; 3] = std::array::from_fn(|c| {
            src.iter()
                .map(|p| if keep(p) { p[c] } else { 0.0 })
                .collect()
        });
        let plane = |len: usize| [vec![0f32; len], vec![0f32; len], vec![0f32; len]];
        let (mut two, mut rows) = (plane(cw * ch), plane(ch * fw));
        downsample(
            [&split[0], &split[1], &split[2]],
            fw,
            f,
            &mut two,
            (cw, ch),
            &mut rows,
        );
        // The fused pass.
        let (mut bright, mut fused, mut rows) = (plane(fw * fh), plane(cw * ch), plane(ch * fw));
        let [b0, b1, b2] = &mut bright;
        split_downsample(&src, fw, f, keep, [b0, b1, b2], &mut fused, cw, &mut rows);
        let bits = |v: &[Vec<f32>; 3]| v.concat().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&bright), bits(&split), "bright planes");
        assert_eq!(bits(&fused), bits(&two), "block sums");
        assert!(split[0].contains(&0.0) && split[0].iter().any(|&v| v > 0.0));
    }

    #[test]
    fn upsampling_adds_the_bilinear_interpolation_of_the_coarse_planes() {
        // The oracle: each image pixel's position in the coarse grid, its four neighbours and weights
        // worked out here in f64, divided by f², added to what the pixel held.
        let (cw, ch, f) = (9usize, 7usize, 4usize);
        let (fw, fh) = (cw * f - 3, ch * f - 2);
        let coarse: [Vec<f32>; 3] = std::array::from_fn(|c| {
            (0..cw * ch)
                .map(|i| ((i * 37 + c * 11) % 17) as f32 + 0.5)
                .collect()
        });
        let columns: Vec<(usize, usize, f32)> = (0..fw).map(|x| bilinear_at(x, cw, f)).collect();
        let mut dst: [Vec<f32>; 3] = std::array::from_fn(|c| vec![0.25 * c as f32; fw * fh]);
        let [a, b, c] = &mut dst;
        upsample_add(&coarse, (cw, ch), f, &columns, [a, b, c], fw);
        let at = |p: usize, n: usize| {
            let x = ((p as f64 + 0.5) / f as f64 - 0.5).clamp(0.0, (n - 1) as f64);
            let i = (x.floor() as usize).min(n - 2);
            (i, x - i as f64)
        };
        for (ch_i, plane) in dst.iter().enumerate() {
            for y in 0..fh {
                let (i, fy) = at(y, ch);
                for x in 0..fw {
                    let (j, fx) = at(x, cw);
                    let v = |r: usize, k: usize| f64::from(coarse[ch_i][r * cw + k]);
                    let top = v(i, j) * (1.0 - fx) + v(i, j + 1) * fx;
                    let bottom = v(i + 1, j) * (1.0 - fx) + v(i + 1, j + 1) * fx;
                    let want =
                        0.25 * ch_i as f64 + (top * (1.0 - fy) + bottom * fy) / (f * f) as f64;
                    let got = f64::from(plane[y * fw + x]);
                    assert!(
                        (got - want).abs() <= 1e-6 * want.abs().max(1.0),
                        "({x}, {y}, {ch_i}): {got} against {want}"
                    );
                }
            }
        }
    }
}
