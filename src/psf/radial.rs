//! Radial profiles of PSFs: a log-spaced angle axis, the near field's cos² taper, and the azimuthal
//! mean of a centred PSF plane as a density over solid angle.

/// A log-spaced axis: value(j) = exp(ln_lo + j·step), j in 0..n.
#[derive(Clone, Debug, PartialEq)]
pub struct LogAxis {
    /// ln of the first value.
    pub ln_lo: f64,
    /// Step in ln.
    pub step: f64,
    /// Number of samples.
    pub n: usize,
}

impl LogAxis {
    /// `n` samples from `lo` to `hi`.
    pub fn new(lo: f64, hi: f64, n: usize) -> Self {
        Self {
            ln_lo: lo.ln(),
            step: (hi / lo).ln() / (n - 1) as f64,
            n,
        }
    }

    /// The j-th value.
    pub fn value(&self, j: usize) -> f64 {
        (self.ln_lo + self.step * j as f64).exp()
    }

    /// Where `v` falls on the axis: the node j below it and the fraction f towards j + 1, by which
    /// [`LogAxis::interpolate`] weighs the table (None outside the axis).
    pub fn locate(&self, v: f64) -> Option<(usize, f64)> {
        if v <= 0.0 {
            return None;
        }
        let x = (v.ln() - self.ln_lo) / self.step;
        if x < 0.0 || x > (self.n - 1) as f64 {
            return None;
        }
        let j = (x.floor() as usize).min(self.n - 2);
        Some((j, x - j as f64))
    }

    /// Linear interpolation in ln of the table `values` at `v` (0 outside the axis).
    pub fn interpolate(&self, values: &[f64], v: f64) -> f64 {
        self.locate(v)
            .map_or(0.0, |(j, f)| values[j] * (1.0 - f) + values[j + 1] * f)
    }
}

/// The cos² taper: 1 below a, 0 above b.
pub fn taper(theta: f64, (a, b): (f64, f64)) -> f64 {
    if theta <= a {
        1.0
    } else if theta >= b {
        0.0
    } else {
        let s = (theta - a) / (b - a);
        (0.5 * std::f64::consts::PI * s).cos().powi(2)
    }
}

/// `plane` (a centred N × N PSF plane, sample spacing `deg_per_px`) times the taper τ, scaled to sum 1
/// (all zero if nothing is left).
pub fn tapered(plane: &[f32], n: usize, deg_per_px: f64, taper_deg: (f64, f64)) -> Vec<f32> {
    let c = (n / 2) as f64;
    let mut out: Vec<f32> = plane
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let d =
                ((((i / n) as f64 - c).powi(2) + ((i % n) as f64 - c).powi(2)).sqrt()) * deg_per_px;
            v * taper(d, taper_deg) as f32
        })
        .collect();
    let sum: f64 = out.iter().map(|&v| f64::from(v)).sum();
    if sum > 0.0 {
        let inv = (1.0 / sum) as f32;
        out.iter_mut().for_each(|v| *v *= inv);
    }
    out
}

/// The azimuthal mean of a centred N × N plane (sample spacing `deg_per_px` degrees, values as fractions
/// per sample) on the axis, as a density in sr⁻¹: ring means over one-sample-wide rings, interpolated.
pub fn azimuthal_density(plane: &[f32], n: usize, deg_per_px: f64, axis: &LogAxis) -> Vec<f64> {
    let c = (n / 2) as f64;
    let rings = n / 2 + 2;
    let (mut sum, mut count) = (vec![0.0f64; rings], vec![0usize; rings]);
    for r in 0..n {
        for k in 0..n {
            let d = ((r as f64 - c).powi(2) + (k as f64 - c).powi(2)).sqrt();
            let i = d.round() as usize;
            if i < rings {
                sum[i] += f64::from(plane[r * n + k]);
                count[i] += 1;
            }
        }
    }
    let pixel_sr = deg_per_px.to_radians().powi(2);
    let mean: Vec<f64> = sum
        .iter()
        .zip(&count)
        .map(|(s, &k)| if k > 0 { s / k as f64 / pixel_sr } else { 0.0 })
        .collect();
    (0..axis.n)
        .map(|j| {
            let x = axis.value(j) / deg_per_px;
            let i = x.floor() as usize;
            if i + 1 >= rings - 1 {
                return 0.0;
            }
            let f = x - i as f64;
            mean[i] * (1.0 - f) + mean[i + 1] * f
        })
        .collect()
}
