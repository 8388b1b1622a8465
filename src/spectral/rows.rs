//! The row loops of the scaled chromatic PSF, written once, generic over how a row gathers its samples:
//! `Portable` here, the AVX2 and AVX-512 gathers in `crate::spectral::simd` (x86-64). Every build does the same
//! operations in the same order, so all give the same bits (Rust never fuses a multiply and an add on
//! its own; tested).

use crate::spectral::maps::AxisMap;
use crate::util::sums::dot32;

/// Samples past the end of each blended row, so that a 32-wide window starting at any index stays inside
/// it (the AVX-512 build loads such windows; the lanes past the row are never selected).
pub(crate) const BLEND_PAD: usize = 32;

/// Row i's terms A(i) Σⱼ F₀[i, j] A(j) of every wavelength's sampled energy, into `terms` (one per map;
/// 0 where the map does not read row i). Each row of `mono` is read once for all wavelengths.
#[inline(always)]
pub(crate) fn sampled_row_terms(i: usize, row: &[f32], maps: &[AxisMap], terms: &mut [f64]) {
    for (term, map) in terms.iter_mut().zip(maps) {
        *term = match map.source_range() {
            Some((first, last)) if (first..=last).contains(&i) && map.received[i] != 0.0 => {
                f64::from(map.received[i])
                    * f64::from(dot32(&row[first..=last], &map.received[first..=last]))
            }
            _ => 0.0,
        };
    }
}

/// The horizontal half of one wavelength's row: for each output k, the blended row's bilinear sample
/// v = b[j] + f·(b[j + 1] − b[j]) (j = `index[k]`, f = `frac[k]`) added to X, Y, Z with weights `w`.
pub(crate) trait RowGather: Copy {
    /// Accumulates; `index`, `frac` and the three rows have one length and every j + 1 < `blend.len()`.
    fn gather_accumulate(
        self,
        blend: &[f32],
        index: &[u32],
        frac: &[f32],
        w: [f32; 3],
        xyz: [&mut [f32]; 3],
    );
}

/// Plain Rust, one sample at a time.
#[derive(Clone, Copy)]
pub(crate) struct Portable;

impl RowGather for Portable {
    #[inline(always)]
    fn gather_accumulate(
        self,
        blend: &[f32],
        index: &[u32],
        frac: &[f32],
        [wx, wy, wz]: [f32; 3],
        [xs, ys, zs]: [&mut [f32]; 3],
    ) {
        for ((((x, y), z), &j), &f) in xs
            .iter_mut()
            .zip(ys.iter_mut())
            .zip(zs.iter_mut())
            .zip(index)
            .zip(frac)
        {
            let j = j as usize;
            let (b0, b1) = (blend[j], blend[j + 1]);
            let v = b0 + f * (b1 - b0);
            *x += wx * v;
            *y += wy * v;
            *z += wz * v;
        }
    }
}

/// One output row of [`crate::spectral::chromatic::ScaledChromatic::integrate`] with the given gather:
/// every wavelength's bilinear sample of `mono` accumulated as XYZ into `xyz` (three rows of N). With
/// `m` = Some(M) the rows are cleared first and converted to RGB (M·XYZ) in place at the end; with None
/// the XYZ is added to what they hold (the wavelength bands, converted once after the last).
/// `scratch` (N + [`BLEND_PAD`]) holds the vertically blended source row.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn integrate_row_body<G: RowGather>(
    gather: G,
    row: usize,
    n: usize,
    mono: &[f32],
    maps: &[AxisMap],
    weights: &[[f32; 3]],
    m: Option<&[[f32; 3]; 3]>,
    xyz: [&mut [f32]; 3],
    scratch: &mut [f32],
) {
    let [xs, ys, zs] = xyz;
    if m.is_some() {
        xs.fill(0.0);
        ys.fill(0.0);
        zs.fill(0.0);
    }
    let blend = &mut scratch[..n + BLEND_PAD];
    for (map, &w) in maps.iter().zip(weights) {
        if row < map.lo || row >= map.hi {
            continue;
        }
        // Vertical: blend the two source rows over the columns this wavelength reads.
        let i0 = map.index[row] as usize;
        let fy = map.frac[row];
        let (j_lo, j_hi) = (
            map.index[map.lo] as usize,
            map.index[map.hi - 1] as usize + 2,
        );
        let top = &mono[i0 * n + j_lo..i0 * n + j_hi];
        let bottom = &mono[(i0 + 1) * n + j_lo..(i0 + 1) * n + j_hi];
        for ((out, &a), &b) in blend[j_lo..j_hi].iter_mut().zip(top).zip(bottom) {
            *out = a + fy * (b - a);
        }
        // Horizontal: gather along the blended row and accumulate X, Y, Z.
        let (lo, hi) = (map.lo, map.hi);
        gather.gather_accumulate(
            blend,
            &map.index[lo..hi],
            &map.frac[lo..hi],
            w,
            [&mut xs[lo..hi], &mut ys[lo..hi], &mut zs[lo..hi]],
        );
    }
    if let Some(m) = m {
        xyz_to_rgb_in_place(m, 1.0, [xs, ys, zs]);
    }
}

/// Rows of X, Y, Z turned into R, G, B in place: M·(scale·XYZ) (a scale of 1 changes no bit).
#[inline(always)]
pub(crate) fn xyz_to_rgb_in_place(m: &[[f32; 3]; 3], scale: f32, rows: [&mut [f32]; 3]) {
    let [xs, ys, zs] = rows;
    for ((r, g), b) in xs.iter_mut().zip(ys.iter_mut()).zip(zs.iter_mut()) {
        let (x, y, z) = (*r * scale, *g * scale, *b * scale);
        *r = m[0][0] * x + m[0][1] * y + m[0][2] * z;
        *g = m[1][0] * x + m[1][1] * y + m[1][2] * z;
        *b = m[2][0] * x + m[2][1] * y + m[2][2] * z;
    }
}
