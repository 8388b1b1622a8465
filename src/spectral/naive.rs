//! The oracle of the scaled chromatic PSF: one bilinear sample per pixel and wavelength, in f64.

use crate::spectral::spectrum::SpectralSample;

/// The oracle: one bilinear sample of the mono PSF per output pixel and wavelength, in f64, each wavelength
/// scaled so its samples sum to the mono PSF's energy inside its footprint; returns XYZ.
pub fn rescale_naive(
    mono: &[f32],
    n: usize,
    reference_nm: f64,
    samples: &[SpectralSample],
) -> [Vec<f64>; 3] {
    let c = (n / 2) as f64;
    let mut xyz = [vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n * n]];
    let at = |r: usize, k: usize| f64::from(mono[r * n + k]);
    for s in samples {
        let scale = reference_nm / s.nm;
        let mut plane = vec![0.0; n * n];
        for row in 0..n {
            for col in 0..n {
                let (y, x) = (c + scale * (row as f64 - c), c + scale * (col as f64 - c));
                if x < 0.0 || y < 0.0 || x > (n - 1) as f64 || y > (n - 1) as f64 {
                    continue;
                }
                let (i, j) = (
                    (y.floor() as usize).min(n - 2),
                    (x.floor() as usize).min(n - 2),
                );
                let (fy, fx) = (y - i as f64, x - j as f64);
                plane[row * n + col] = scale
                    * scale
                    * ((1.0 - fy) * ((1.0 - fx) * at(i, j) + fx * at(i, j + 1))
                        + fy * ((1.0 - fx) * at(i + 1, j) + fx * at(i + 1, j + 1)));
            }
        }
        // Footprint: source samples whose position lies inside the window mapped back by 1/s.
        let inside = |k: usize| {
            let out = c + (k as f64 - c) / scale;
            (-0.5..=n as f64 - 0.5).contains(&out)
        };
        let mut footprint = 0.0;
        for i in (0..n).filter(|&i| inside(i)) {
            for j in (0..n).filter(|&j| inside(j)) {
                footprint += at(i, j);
            }
        }
        let sampled: f64 = plane.iter().sum();
        let gain = if sampled > 0.0 {
            footprint / sampled
        } else {
            1.0
        };
        for (i, v) in plane.iter().enumerate() {
            xyz[0][i] += s.xyz.x * gain * v;
            xyz[1][i] += s.xyz.y * gain * v;
            xyz[2][i] += s.xyz.z * gain * v;
        }
    }
    xyz
}
