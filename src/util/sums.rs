//! Sums and dot products in a fixed order with independent lanes, so that they vectorise (Rust keeps the
//! order of floating-point additions, so a plain `.sum()` is one serial chain) and give the same bits on
//! every build: each lane adds its own elements in order, then the lanes are added in lane order.

/// Σ of f32 samples in f64, eight lanes.
#[inline(always)]
pub fn sum_f64(values: &[f32]) -> f64 {
    let chunks = values.chunks_exact(8);
    let tail: f64 = chunks.remainder().iter().map(|&v| f64::from(v)).sum();
    let mut acc = [0f64; 8];
    for c in chunks {
        for l in 0..8 {
            acc[l] += f64::from(c[l]);
        }
    }
    acc.iter().sum::<f64>() + tail
}

/// Σ of squares of f32 samples in f64, eight lanes.
#[inline(always)]
pub fn sum_squares_f64(values: &[f32]) -> f64 {
    let chunks = values.chunks_exact(8);
    let tail: f64 = chunks
        .remainder()
        .iter()
        .map(|&v| f64::from(v) * f64::from(v))
        .sum();
    let mut acc = [0f64; 8];
    for c in chunks {
        for l in 0..8 {
            acc[l] += f64::from(c[l]) * f64::from(c[l]);
        }
    }
    acc.iter().sum::<f64>() + tail
}

/// Σ aᵢ bᵢ over the shorter length, in f32 with 32 lanes (each lane a product then a sum, never fused).
#[inline(always)]
pub fn dot32(a: &[f32], b: &[f32]) -> f32 {
    let len = a.len().min(b.len());
    let (a, b) = (&a[..len], &b[..len]);
    let (ca, cb) = (a.chunks_exact(32), b.chunks_exact(32));
    let tail: f32 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    let mut acc = [0f32; 32];
    for (x, y) in ca.zip(cb) {
        for l in 0..32 {
            acc[l] += x[l] * y[l];
        }
    }
    acc.iter().sum::<f32>() + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lane_sums_agree_with_f64_sums() {
        for len in [0, 1, 7, 8, 31, 32, 33, 100, 517] {
            let a: Vec<f32> = (0..len).map(|i| ((i * 37) % 101) as f32 / 101.0).collect();
            let b: Vec<f32> = (0..len)
                .map(|i| ((i * 53) % 97) as f32 / 97.0 - 0.3)
                .collect();
            let s: f64 = a.iter().map(|&v| f64::from(v)).sum();
            assert!(
                (sum_f64(&a) - s).abs() <= 1e-12 * s.abs().max(1.0),
                "len {len}"
            );
            let q: f64 = a.iter().map(|&v| f64::from(v) * f64::from(v)).sum();
            assert!(
                (sum_squares_f64(&a) - q).abs() <= 1e-12 * q.max(1.0),
                "len {len}"
            );
            let d: f64 = a
                .iter()
                .zip(&b)
                .map(|(&x, &y)| f64::from(x) * f64::from(y))
                .sum();
            assert!(
                (f64::from(dot32(&a, &b)) - d).abs() <= 1e-5 * (len as f64).max(1.0),
                "len {len}"
            );
        }
    }
}
