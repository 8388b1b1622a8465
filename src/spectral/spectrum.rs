//! Colour: the CIE 1931 2° colour matching functions, light spectra, and the spectral samples (wavelength,
//! XYZ weight) that the chromatic PSF sums over; XYZ → linear Rec. 709 / sRGB primaries.
//!
//! Data: CIE 1931 2° standard observer and CIE standard illuminant D65, 5 nm tables (CIE, public data;
//! exported with colour-science 0.4.7), embedded from `src/data/`.
//!
//! Quadrature: K wavelengths λᵢ evenly over [min, max] each stand for the bin [λᵢ − Δ/2, λᵢ + Δ/2]
//! (Δ = (max − min)/(K − 1)), and carry the weight wᵢ = ∫_bin S(λ)·(x̄, ȳ, z̄)(λ) dλ, integrated at 1 nm on
//! the linearly interpolated tables (zero outside 380–780 nm). Line spectra (sodium) are their lines.
//! The RGB matrix is built from the Rec. 709 primaries and the white point of D65 integrated from the same
//! tables, so a D65 spectrum gives R = G = B exactly up to the bins' coverage of the table.

use std::path::Path;

use glam::{DMat3, DVec3};

use crate::config::{OpticsConfig, SpectrumKind};
use crate::error::Error;

const CIE_1931: &str = include_str!("../data/cie1931_2deg_5nm.csv");
const D65: &str = include_str!("../data/cie_d65_5nm.csv");

/// A tabulated function of wavelength, linearly interpolated, zero outside its range.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Wavelengths in nm, increasing.
    pub nm: Vec<f64>,
    /// Values per column.
    pub values: Vec<Vec<f64>>,
}

impl Table {
    /// Parses a CSV with a header line and `columns` value columns after the wavelength.
    pub fn parse(text: &str, columns: usize, origin: &str) -> Result<Self, Error> {
        let mut nm = Vec::new();
        let mut values = vec![Vec::new(); columns];
        let bad =
            |line: usize, message: String| Error::Usage(format!("{origin}:{line}: {message}"));
        for (i, line) in text.lines().enumerate().skip(1) {
            let line_no = i + 1;
            if line.trim().is_empty() {
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            if fields.len() != columns + 1 {
                return Err(bad(
                    line_no,
                    format!(
                        "expected {} comma-separated numbers, got {}",
                        columns + 1,
                        fields.len()
                    ),
                ));
            }
            let parse = |s: &str| s.parse::<f64>().ok().filter(|v| v.is_finite());
            let w = parse(fields[0]).ok_or_else(|| {
                bad(
                    line_no,
                    format!("wavelength_nm = {:?}: allowed a finite number", fields[0]),
                )
            })?;
            if nm.last().is_some_and(|&last| w <= last) {
                return Err(bad(
                    line_no,
                    format!("wavelength_nm = {w}: allowed increasing wavelengths"),
                ));
            }
            nm.push(w);
            for (c, column) in values.iter_mut().enumerate() {
                let v = parse(fields[c + 1]).filter(|v| *v >= 0.0).ok_or_else(|| {
                    bad(
                        line_no,
                        format!("value = {:?}: allowed a finite number >= 0", fields[c + 1]),
                    )
                })?;
                column.push(v);
            }
        }
        if nm.len() < 2 {
            return Err(bad(
                1,
                "allowed at least two rows of data after the header".into(),
            ));
        }
        Ok(Self { nm, values })
    }

    /// Column `c` at wavelength `nm` (linear interpolation; 0 outside the table).
    pub fn at(&self, c: usize, nm: f64) -> f64 {
        if nm < self.nm[0] || nm > *self.nm.last().expect("tables have rows") {
            return 0.0;
        }
        let i = self
            .nm
            .partition_point(|&w| w <= nm)
            .clamp(1, self.nm.len() - 1);
        let (w0, w1) = (self.nm[i - 1], self.nm[i]);
        let f = (nm - w0) / (w1 - w0);
        self.values[c][i - 1] * (1.0 - f) + self.values[c][i] * f
    }
}

/// The CIE 1931 2° colour matching functions (x̄, ȳ, z̄), 380–780 nm.
pub fn cie_1931() -> Table {
    Table::parse(CIE_1931, 3, "cie1931_2deg_5nm.csv").expect("the embedded CIE table parses")
}

/// CIE standard illuminant D65, relative spectral power, 300–830 nm.
pub fn d65() -> Table {
    Table::parse(D65, 1, "cie_d65_5nm.csv").expect("the embedded D65 table parses")
}

/// Planck's law: relative spectral radiance of a blackbody at `kelvin` (arbitrary scale).
pub fn planck(nm: f64, kelvin: f64) -> f64 {
    // c₂ = hc/k in nm·K.
    const C2: f64 = 1.438_776_877e7;
    let l = nm * 1e-3; // µm keeps the numbers moderate
    l.powi(-5) / ((C2 / (nm * kelvin)).exp() - 1.0)
}

/// The spectrum of the light.
#[derive(Clone, Debug, PartialEq)]
pub enum Spectrum {
    /// Equal energy per nm.
    EqualEnergy,
    /// Tabulated relative power (D65 or a user CSV).
    Tabulated(Table),
    /// Blackbody at a temperature in K.
    Blackbody(f64),
    /// Emission lines (nm, relative power).
    Lines(Vec<(f64, f64)>),
}

impl Spectrum {
    /// The spectrum selected by the `[optics]` table; `spectrum_file` paths are read here.
    pub fn from_config(optics: &OpticsConfig) -> Result<Self, Error> {
        Ok(match optics.spectrum {
            SpectrumKind::EqualEnergy => Spectrum::EqualEnergy,
            SpectrumKind::D65 => Spectrum::Tabulated(d65()),
            SpectrumKind::Blackbody => Spectrum::Blackbody(optics.blackbody_k),
            // Low-pressure sodium: the D2 and D1 lines, D2 about twice as strong.
            SpectrumKind::Sodium => Spectrum::Lines(vec![(588.995, 2.0), (589.592, 1.0)]),
            SpectrumKind::Csv => {
                let file = optics.spectrum_file.as_deref().unwrap_or("");
                let path = Path::new(file);
                let text = std::fs::read_to_string(path).map_err(|e| Error::Read {
                    path: path.to_path_buf(),
                    source: e,
                })?;
                Spectrum::Tabulated(Table::parse(&text, 1, file)?)
            }
        })
    }

    /// Relative power at `nm`.
    pub fn power(&self, nm: f64) -> f64 {
        match self {
            Spectrum::EqualEnergy => 1.0,
            Spectrum::Tabulated(t) => t.at(0, nm),
            Spectrum::Blackbody(k) => planck(nm, *k),
            Spectrum::Lines(_) => 0.0,
        }
    }
}

/// One wavelength of the chromatic sum and its XYZ weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpectralSample {
    /// Wavelength in nm.
    pub nm: f64,
    /// ∫ S·(x̄, ȳ, z̄) over this sample's bin (or the line's power times the CMFs), normalised so Σ Y = 1.
    pub xyz: DVec3,
}

/// The evenly spaced wavelengths of the `[optics]` table, in nm.
pub fn wavelengths_nm(optics: &OpticsConfig) -> Vec<f64> {
    let k = optics.wavelengths.max(1) as usize;
    if k == 1 {
        return vec![optics.min_nm];
    }
    (0..k)
        .map(|i| optics.min_nm + (optics.max_nm - optics.min_nm) * i as f64 / (k - 1) as f64)
        .collect()
}

/// ∫ S·(x̄, ȳ, z̄) dλ over [lo, hi] nm at 1 nm steps (midpoint rule on the interpolated tables).
fn integrate_xyz(spectrum: &Spectrum, cmf: &Table, lo: f64, hi: f64) -> DVec3 {
    let steps = ((hi - lo).max(0.0)).ceil() as usize;
    if steps == 0 {
        return DVec3::ZERO;
    }
    let h = (hi - lo) / steps as f64;
    (0..steps)
        .map(|s| {
            let nm = lo + h * (s as f64 + 0.5);
            spectrum.power(nm) * DVec3::new(cmf.at(0, nm), cmf.at(1, nm), cmf.at(2, nm)) * h
        })
        .sum()
}

/// The spectral samples for a spectrum and wavelength set, normalised so their Y weights sum to 1.
pub fn spectral_samples(spectrum: &Spectrum, wavelengths: &[f64]) -> Vec<SpectralSample> {
    let cmf = cie_1931();
    let mut samples: Vec<SpectralSample> = match spectrum {
        Spectrum::Lines(lines) => lines
            .iter()
            .map(|&(nm, p)| SpectralSample {
                nm,
                xyz: p * DVec3::new(cmf.at(0, nm), cmf.at(1, nm), cmf.at(2, nm)),
            })
            .collect(),
        _ => {
            let k = wavelengths.len();
            let half = if k > 1 {
                0.5 * (wavelengths[1] - wavelengths[0])
            } else {
                0.5
            };
            wavelengths
                .iter()
                .map(|&nm| SpectralSample {
                    nm,
                    xyz: integrate_xyz(spectrum, &cmf, nm - half, nm + half),
                })
                .collect()
        }
    };
    let y: f64 = samples.iter().map(|s| s.xyz.y).sum();
    if y > 0.0 {
        for s in &mut samples {
            s.xyz /= y;
        }
    }
    samples
}

/// The XYZ of D65 integrated from the embedded tables over 380–780 nm, normalised to Y = 1.
pub fn d65_white_xyz() -> DVec3 {
    let w = integrate_xyz(&Spectrum::Tabulated(d65()), &cie_1931(), 380.0, 780.0);
    w / w.y
}

/// The matrix from CIE XYZ to linear Rec. 709 / sRGB RGB with the D65 white of [`d65_white_xyz`].
pub fn xyz_to_rgb() -> DMat3 {
    let xyz = |x: f64, y: f64| DVec3::new(x / y, 1.0, (1.0 - x - y) / y);
    let primaries = DMat3::from_cols(xyz(0.64, 0.33), xyz(0.30, 0.60), xyz(0.15, 0.06));
    let scale = primaries.inverse() * d65_white_xyz();
    let rgb_to_xyz = primaries * DMat3::from_diagonal(scale);
    rgb_to_xyz.inverse()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_matrix_matches_the_standard_one() {
        // IEC 61966-2-1 XYZ→sRGB first row: 3.2406, −1.5372, −0.4986 (white from CIE tables differs slightly).
        let m = xyz_to_rgb();
        let row0 = DVec3::new(m.x_axis.x, m.y_axis.x, m.z_axis.x);
        assert!(
            (row0 - DVec3::new(3.2406, -1.5372, -0.4986))
                .abs()
                .max_element()
                < 5e-3,
            "{row0:?}"
        );
    }

    #[test]
    fn planck_peaks_by_wien() {
        // Wien: λ_max = 2.897771955e6 nm·K / T.
        let t = 5000.0;
        let peak = (300..1000)
            .max_by(|a, b| planck(*a as f64, t).total_cmp(&planck(*b as f64, t)))
            .unwrap();
        assert!(
            (peak as f64 - 2.897771955e6 / t).abs() <= 1.0,
            "peak {peak}"
        );
    }
}
