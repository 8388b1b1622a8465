//! The pupil field P = t·exp(i a r²): the defocus phase coefficient a of a wavelength, the field written
//! separably from the transmission, the largest phase step between neighbouring samples and the grid
//! that keeps it at or below π/2.

use rayon::prelude::*;
use rustfft::num_complex::Complex32;

use crate::aperture::GridGeometry;

/// The defocus phase coefficient a in rad/mm² for φ = a·r²: π ΔD/λ (ΔD in diopters, λ in nm), or for the
/// non-physical rim override a = rim·(λ₀/λ)/R² (R = pupil radius in mm).
pub fn phase_coefficient(defocus_d: f64, wavelength_nm: f64, rim: Option<(f64, f64, f64)>) -> f64 {
    match rim {
        // (rim phase at λ₀, λ₀ in nm, pupil radius in mm)
        Some((rim_rad, reference_nm, radius_mm)) => {
            rim_rad * (reference_nm / wavelength_nm) / (radius_mm * radius_mm).max(1e-12)
        }
        // π ΔD r²/λ with r in m (1 mm² = 1e-6 m²) and λ in m (1 nm = 1e-9 m).
        None => std::f64::consts::PI * defocus_d * 1e-6 / (wavelength_nm * 1e-9),
    }
}

/// Writes the field P = t·exp(i a r²) into `out` from the transmission `t`, separably: exp(i a (x² + y²)) =
/// exp(i a x²)·exp(i a y²), with the per-column and per-row factors in `ex` and `ey` (length N each).
/// The rows inside `bbox` are written whole (zero outside its columns); `out` must be zero in the other
/// rows.
pub fn write_field(
    grid: &GridGeometry,
    t: &[f32],
    a: f64,
    bbox: [usize; 4],
    ex: &mut [Complex32],
    ey: &mut [Complex32],
    out: &mut [Complex32],
) {
    let n = grid.n;
    phase_factors(grid, a, ex, ey);
    let (ex, ey) = (&*ex, &*ey);
    out[bbox[0] * n..bbox[1] * n]
        .par_chunks_mut(n)
        .enumerate()
        .for_each(|(k, row)| field_rows(t, n, bbox, (ex, ey), bbox[0] + k, row));
}

/// The factors exp(i a u²) of the columns and rows (u the sample's position in mm) into `ex` and `ey`.
pub fn phase_factors(grid: &GridGeometry, a: f64, ex: &mut [Complex32], ey: &mut [Complex32]) {
    let h = grid.n as f64 / 2.0;
    let dx = grid.spacing_mm();
    for (k, (x, y)) in ex.iter_mut().zip(ey.iter_mut()).enumerate() {
        let u = (k as f64 - h) * dx;
        let z = Complex32::from_polar(1.0, (a * u * u) as f32);
        *x = z;
        *y = z;
    }
}

/// The field's rows `first`, `first` + 1, … (as many as `rows` holds, N samples each, all inside
/// `bbox`'s rows) from the transmission `t` of a side-`n` grid and the factors of [`phase_factors`]:
/// zero outside `bbox`'s columns.
pub fn field_rows(
    t: &[f32],
    n: usize,
    bbox: [usize; 4],
    (ex, ey): (&[Complex32], &[Complex32]),
    first: usize,
    rows: &mut [Complex32],
) {
    for (k, out_row) in rows.chunks_exact_mut(n).enumerate() {
        let r = first + k;
        let (t_row, row_phase) = (&t[r * n..(r + 1) * n], ey[r]);
        out_row[..bbox[2]].fill(Complex32::new(0.0, 0.0));
        out_row[bbox[3]..].fill(Complex32::new(0.0, 0.0));
        for c in bbox[2]..bbox[3] {
            out_row[c] = ex[c] * row_phase * t_row[c];
        }
    }
}

/// The largest phase step between neighbouring samples inside a pupil of radius `radius_mm` for φ = a r²:
/// |∂φ/∂r|·Δ at the rim = 2|a| R Δ.
pub fn max_phase_step(a: f64, radius_mm: f64, spacing_mm: f64) -> f64 {
    2.0 * a.abs() * radius_mm * spacing_mm
}

/// The smallest grid size 2^a·3^b (up to 4096·2^k) whose phase step stays at or below π/2, for a
/// current step `step` on a grid of side `n`.
pub fn grid_needed(n: usize, step: f64) -> usize {
    let target = (n as f64 * step / std::f64::consts::FRAC_PI_2).ceil() as usize;
    (target.max(n)..)
        .find(|&m| {
            let mut k = m;
            while k % 2 == 0 {
                k /= 2;
            }
            while k % 3 == 0 {
                k /= 3;
            }
            k == 1
        })
        .unwrap_or(target)
}
