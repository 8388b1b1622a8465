//! The demo's contact sheet: every sixth frame's tone-mapped image at a quarter size, four to a row.

/// A box-filtered thumbnail of 8-bit RGB at 1/`f` size.
pub(crate) fn thumbnail(rgb: &[u8], w: usize, h: usize, f: usize) -> Vec<u8> {
    let (tw, th) = ((w / f).max(1), (h / f).max(1));
    let mut out = vec![0u8; tw * th * 3];
    for y in 0..th {
        for x in 0..tw {
            for c in 0..3 {
                let mut sum = 0u32;
                for dy in 0..f {
                    for dx in 0..f {
                        let (sx, sy) = ((x * f + dx).min(w - 1), (y * f + dy).min(h - 1));
                        sum += u32::from(rgb[(sy * w + sx) * 3 + c]);
                    }
                }
                out[(y * tw + x) * 3 + c] = (sum / (f * f) as u32) as u8;
            }
        }
    }
    out
}

/// Tiles thumbnails `columns` wide; returns (pixels, width, height).
pub(crate) fn contact_sheet(
    thumbs: &[(u64, Vec<u8>)],
    tw: usize,
    th: usize,
    columns: usize,
) -> (Vec<u8>, usize, usize) {
    let rows = thumbs.len().div_ceil(columns);
    let (w, h) = (tw * columns, th * rows);
    let mut out = vec![0u8; w * h * 3];
    for (k, (_, t)) in thumbs.iter().enumerate() {
        let (ox, oy) = ((k % columns) * tw, (k / columns) * th);
        for y in 0..th {
            let dst = ((oy + y) * w + ox) * 3;
            out[dst..dst + tw * 3].copy_from_slice(&t[y * tw * 3..(y + 1) * tw * 3]);
        }
    }
    (out, w, h)
}
