//! The lens spring grid in a bare world: return to rest, forced response in band, bounded energy,
//! particles riding the grid.

use crate::common::{bare_world, power_spectrum, schedule_with};
use bevy_ecs::prelude::*;
use eyeglare::config::Config;
use eyeglare::dynamics::lens::bilinear_position_mm;
use eyeglare::dynamics::lens::{integrate_grid, potential_energy};
use eyeglare::eye::components::{Accommodation, LensGrid, LensParticle};
use eyeglare::schedule::spawn::lens_grid_bundle;
use eyeglare::systems::{move_lens_particles, step_lens_springs};
use glam::DVec2;

#[test]
fn unforced_grid_returns_to_rest() {
    let config = Config::default();
    let (mut grid, _, params) = lens_grid_bundle(&config);
    // Kick every interior node.
    for (k, u) in grid.displacement_mm.iter_mut().enumerate() {
        *u = DVec2::new(((k * 37) % 11) as f64 - 5.0, ((k * 13) % 7) as f64 - 3.0) * 0.01;
    }
    for i in 0..grid.n {
        for j in 0..grid.n {
            if grid.is_rim(i, j) {
                grid.displacement_mm[i * grid.n + j] = DVec2::ZERO;
            }
        }
    }
    let start = potential_energy(&grid, &params, 0.0);
    for _ in 0..5000 {
        integrate_grid(&mut grid, &params, 0.0, 0.001);
    }
    let end = potential_energy(&grid, &params, 0.0) + grid.kinetic_energy();
    let max_u = grid
        .displacement_mm
        .iter()
        .map(|u| u.length())
        .fold(0.0, f64::max);
    assert!(end < 1e-12 * start, "energy {start:e} -> {end:e}");
    assert!(max_u < 1e-8, "largest displacement after 5 s: {max_u:e} mm");
}

fn defocus_series(config: &Config, fps: f64, frames: usize) -> (Vec<f64>, f64) {
    let mut world = bare_world(fps, 0, 1.0);
    let entity = world.spawn(lens_grid_bundle(config)).id();
    let mut schedule = schedule_with(step_lens_springs);
    let series = (0..frames)
        .map(|_| {
            schedule.run(&mut world);
            world.get::<Accommodation>(entity).unwrap().defocus_d
        })
        .collect();
    (
        series,
        world.get::<Accommodation>(entity).unwrap().hf_frequency_hz,
    )
}

#[test]
fn forced_response_peaks_in_the_configured_bands() {
    // Fast component only: the response's spectral peak lies in the 1.3–2.1 Hz band.
    let mut config = Config::default();
    config.lens.lf_amplitude_d = 0.0;
    let (series, f_hf) = defocus_series(&config, 50.0, 3000);
    let spectrum = power_spectrum(&series, 50.0, 10.0);
    let peak = spectrum
        .iter()
        .cloned()
        .fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    let [lo, hi] = config.lens.hf_band_hz;
    assert!(
        (lo..=hi).contains(&peak.0),
        "fast peak at {:.3} Hz, band {lo}..{hi} (drawn {f_hf:.3} Hz)",
        peak.0
    );
    assert!(
        (peak.0 - f_hf).abs() < 0.05,
        "peak {:.3} Hz vs drive {f_hf:.3} Hz",
        peak.0
    );
    // The defocus amplitude follows the drive (a stiff grid tracks it): RMS of a sinusoid = a/√2.
    let rms = (series.iter().map(|d| d * d).sum::<f64>() / series.len() as f64).sqrt();
    let expected = config.lens.hf_amplitude_d / 2f64.sqrt();
    assert!(
        (rms - expected).abs() < 0.2 * expected,
        "defocus RMS {rms:.4} D, drive {expected:.4} D"
    );

    // Slow component only: ≥ 90 % of the response power lies below the 0.6 Hz cutoff.
    let mut config = Config::default();
    config.lens.hf_amplitude_d = 0.0;
    let (series, _) = defocus_series(&config, 20.0, 2400);
    let spectrum = power_spectrum(&series, 20.0, 10.0);
    let total: f64 = spectrum.iter().map(|p| p.1).sum();
    let low: f64 = spectrum
        .iter()
        .filter(|p| p.0 < config.lens.lf_cutoff_hz)
        .map(|p| p.1)
        .sum();
    assert!(
        low / total >= 0.9,
        "{:.3} of the slow response below {} Hz",
        low / total,
        config.lens.lf_cutoff_hz
    );
}

#[test]
fn energy_stays_bounded_over_1e5_steps() {
    let mut config = Config::default();
    // A harsh drive: 1 D fast and slow at 1000 fps.
    config.lens.hf_amplitude_d = 1.0;
    config.lens.lf_amplitude_d = 1.0;
    let mut world = bare_world(1000.0, 1, 1.0);
    let entity = world.spawn(lens_grid_bundle(&config)).id();
    let mut schedule = schedule_with(step_lens_springs);
    let mut max_energy: f64 = 0.0;
    for step in 0..100_000 {
        schedule.run(&mut world);
        if step % 100 == 0 {
            let grid = world.get::<LensGrid>(entity).unwrap();
            let e = grid.kinetic_energy() + potential_energy(grid, world.get(entity).unwrap(), 0.0);
            assert!(e.is_finite(), "energy not finite at step {step}");
            max_energy = max_energy.max(e);
        }
    }
    // Bound: the potential energy of the largest quasi-static strain (|A| ≤ 2 D) with the same margin as
    // the kinetic energy of a mass tracking it; far below anything that would mean a blow-up.
    let grid = world.get::<LensGrid>(entity).unwrap();
    let max_u = grid
        .displacement_mm
        .iter()
        .map(|u| u.length())
        .fold(0.0, f64::max);
    let static_limit =
        2.0 * config.lens.strain_per_diopter * config.lens.half_width_mm * std::f64::consts::SQRT_2;
    assert!(
        max_u <= static_limit,
        "largest displacement {max_u} mm > {static_limit} mm"
    );
    let omega = std::f64::consts::TAU * config.lens.natural_hz;
    let bound = (grid.n * grid.n) as f64 * omega * omega * static_limit * static_limit * 10.0;
    assert!(
        max_energy < bound,
        "max energy {max_energy:e} over bound {bound:e}"
    );
}

#[test]
fn particles_ride_the_grid() {
    let config = Config::default();
    let mut world = bare_world(24.0, 0, 1.0);
    let (mut grid, acc, params) = lens_grid_bundle(&config);
    let cell = (8, 8);
    let uv = DVec2::new(0.25, 0.75);
    let rest = bilinear_position_mm(&grid, cell, uv);
    // Shift the four nodes of the cell by a known vector: the particle moves by exactly that vector.
    let shift = DVec2::new(0.01, -0.02);
    for (i, j) in [(8, 8), (8, 9), (9, 8), (9, 9)] {
        grid.displacement_mm[i * grid.n + j] = shift;
    }
    world.spawn((grid, acc, params));
    let p = world
        .spawn(LensParticle {
            cell,
            uv,
            centre_mm: rest,
            radius_mm: 0.01,
            transmittance: 0.5,
        })
        .id();
    let mut schedule = Schedule::default();
    schedule.add_systems(move_lens_particles);
    schedule.run(&mut world);
    let moved = world.get::<LensParticle>(p).unwrap().centre_mm;
    assert!(
        (moved - rest - shift).length() < 1e-12,
        "moved {moved:?} from {rest:?}"
    );
}
