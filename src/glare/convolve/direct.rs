//! The oracle of both FFT convolvers: direct linear convolution in f64, O(w·h·k²).

/// The oracle: direct linear convolution of a w × h plane with a centred k × k kernel (zero outside).
pub fn convolve_direct(image: &[f32], w: usize, h: usize, kernel: &[f32], k: usize) -> Vec<f64> {
    let r = (k / 2) as isize;
    let mut out = vec![0f64; w * h];
    for y in 0..h as isize {
        for x in 0..w as isize {
            let mut sum = 0f64;
            for ky in -r..=r {
                for kx in -r..=r {
                    let (sx, sy) = (x - kx, y - ky);
                    if sx >= 0 && sy >= 0 && sx < w as isize && sy < h as isize {
                        sum += f64::from(image[(sy as usize) * w + sx as usize])
                            * f64::from(kernel[((ky + r) as usize) * k + (kx + r) as usize]);
                    }
                }
            }
            out[(y as usize) * w + x as usize] = sum;
        }
    }
    out
}
