//! Shared helpers for the integration tests.
#![allow(dead_code)]
// The elimination below reads one row while it writes another: index loops say so best.
#![allow(clippy::needless_range_loop)]

use bevy_ecs::prelude::*;
use eyeglare::eye::resources::{AdaptationInput, FrameState, SimClock};
use eyeglare::systems::tick_clock;

/// A bare world with only a clock (at `fps`, `substeps`) and a steady adaptation input.
pub fn bare_world(fps: f64, substeps: u32, luminance_cd_m2: f64) -> World {
    let mut world = World::new();
    world.insert_resource(SimClock::new(fps, substeps));
    world.insert_resource(AdaptationInput::steady(luminance_cd_m2));
    world.insert_resource(FrameState::default());
    world
}

/// A schedule with the clock tick followed by the given systems, in order.
pub fn schedule_with<M>(
    systems: impl IntoScheduleConfigs<bevy_ecs::system::ScheduleSystem, M>,
) -> Schedule {
    let mut schedule = Schedule::default();
    schedule.add_systems((tick_clock, systems).chain());
    schedule
}

/// Mean and standard deviation.
pub fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// One-sided power spectrum by a naive DFT of the mean-removed series at sample rate `fs_hz`:
/// (frequency in Hz, power) for bins 1..n/2.
pub fn power_spectrum(xs: &[f64], fs_hz: f64, max_hz: f64) -> Vec<(f64, f64)> {
    let n = xs.len();
    let (mean, _) = mean_sd(xs);
    let mut out = Vec::new();
    for k in 1..n / 2 {
        let f = k as f64 * fs_hz / n as f64;
        if f > max_hz {
            break;
        }
        let (mut re, mut im) = (0.0, 0.0);
        for (i, x) in xs.iter().enumerate() {
            let phase = std::f64::consts::TAU * ((k * i) % n) as f64 / n as f64;
            re += (x - mean) * phase.cos();
            im -= (x - mean) * phase.sin();
        }
        out.push((f, re * re + im * im));
    }
    out
}

/// A config with only a clear, fixed pupil of `diameter_mm` on an `n`-sample grid `width_mm` wide, in focus.
pub fn clear_pupil(diameter_mm: f64, n: u32, width_mm: f64) -> eyeglare::Config {
    let mut c = eyeglare::Config::default();
    c.pupil.diameter_mm = Some(diameter_mm);
    c.lids.enabled = false;
    c.lashes.enabled = false;
    c.cornea.enabled = false;
    c.lens.enabled = false;
    c.vitreous.enabled = false;
    c.retina.enabled = false;
    c.aperture.grid = n;
    c.aperture.width_mm = width_mm;
    c
}

/// An eye with optics after its first frame.
pub fn optics_sim(config: &eyeglare::Config, mono_only: bool) -> eyeglare::Simulation {
    let mut sim = eyeglare::Simulation::new(config);
    eyeglare::psf::insert_optics(&mut sim.world, config, mono_only).expect("optics build");
    sim.step();
    sim
}

/// The azimuthal mean of a centred N × N plane at radius `r` samples (bilinear, 720 angles).
pub fn ring_mean(plane: &[f32], n: usize, r: f64) -> f64 {
    let c = (n / 2) as f64;
    let mut sum = 0.0;
    for k in 0..720 {
        let a = std::f64::consts::TAU * k as f64 / 720.0;
        let (x, y) = (c + r * a.cos(), c + r * a.sin());
        let (i, j) = (y.floor() as usize, x.floor() as usize);
        let (fy, fx) = (y - i as f64, x - j as f64);
        let at = |i: usize, j: usize| f64::from(plane[i * n + j]);
        sum += (1.0 - fy) * ((1.0 - fx) * at(i, j) + fx * at(i, j + 1))
            + fy * ((1.0 - fx) * at(i + 1, j) + fx * at(i + 1, j + 1));
    }
    sum / 720.0
}

/// The radius (samples) of the first zero of a centred PSF near `guess`: the samples within 2 of the
/// binned profile's minimum give a signed amplitude ±√I (+ inside, − outside), whose quadratic
/// least-squares fit crosses zero at the dark ring. No interpolation of the PSF is involved.
pub fn first_dark_ring(plane: &[f32], n: usize, guess: f64) -> f64 {
    let c = (n / 2) as f64;
    let samples: Vec<(f64, f64)> = (0..n * n)
        .map(|i| {
            (
                ((i / n) as f64 - c).hypot((i % n) as f64 - c),
                f64::from(plane[i]),
            )
        })
        .filter(|(r, _)| *r > 0.6 * guess && *r < 1.4 * guess)
        .collect();
    // Binned minimum (bins of 0.25 samples).
    let bins = ((0.8 * guess) / 0.25).ceil() as usize + 1;
    let mut sums = vec![(0.0, 0usize); bins];
    for (r, v) in &samples {
        let b = ((r - 0.6 * guess) / 0.25) as usize;
        sums[b.min(bins - 1)].0 += v;
        sums[b.min(bins - 1)].1 += 1;
    }
    let best = (0..bins)
        .filter(|&b| sums[b].1 > 0)
        .min_by(|&a, &b| (sums[a].0 / sums[a].1 as f64).total_cmp(&(sums[b].0 / sums[b].1 as f64)))
        .unwrap();
    let r_min = 0.6 * guess + 0.25 * (best as f64 + 0.5);
    // Quadratic fit of the signed amplitude over r_min ± 2.
    let pts: Vec<(f64, f64)> = samples
        .iter()
        .filter(|(r, _)| (r - r_min).abs() < 2.0)
        .map(|&(r, v)| {
            (
                r - r_min,
                if r < r_min {
                    v.max(0.0).sqrt()
                } else {
                    -v.max(0.0).sqrt()
                },
            )
        })
        .collect();
    let mut m = [[0.0f64; 3]; 3];
    let mut rhs = [0.0f64; 3];
    for &(x, y) in &pts {
        let p = [1.0, x, x * x];
        for a in 0..3 {
            rhs[a] += p[a] * y;
            for b in 0..3 {
                m[a][b] += p[a] * p[b];
            }
        }
    }
    let coef = solve3(m, rhs);
    // Root of c0 + c1 x + c2 x² nearest 0 (Newton from 0).
    let mut x = 0.0;
    for _ in 0..50 {
        let f = coef[0] + coef[1] * x + coef[2] * x * x;
        let d = coef[1] + 2.0 * coef[2] * x;
        x -= f / d;
    }
    r_min + x
}

fn solve3(mut m: [[f64; 3]; 3], mut b: [f64; 3]) -> [f64; 3] {
    for col in 0..3 {
        let pivot = (col..3)
            .max_by(|&a, &c| m[a][col].abs().total_cmp(&m[c][col].abs()))
            .unwrap();
        m.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..3 {
            let f = m[row][col] / m[col][col];
            for k in col..3 {
                m[row][k] -= f * m[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 3];
    for row in (0..3).rev() {
        x[row] = (b[row] - (row + 1..3).map(|k| m[row][k] * x[k]).sum::<f64>()) / m[row][row];
    }
    x
}

/// Second moment Σ w r² / Σ w of a centred plane, in samples².
pub fn second_moment(plane: &[f32], n: usize) -> f64 {
    let c = (n / 2) as f64;
    let (mut w, mut m) = (0.0, 0.0);
    for r in 0..n {
        for k in 0..n {
            let v = f64::from(plane[r * n + k]);
            w += v;
            m += v * ((r as f64 - c).powi(2) + (k as f64 - c).powi(2));
        }
    }
    m / w
}

/// The tests' random numbers: a 64-bit LCG (Knuth's MMIX constants), its top 24 bits as a float in
/// [0, 1). Deterministic and independent of the crate's own streams.
pub fn lcg(seed: &mut u64) -> f32 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 40) as f32) / (1u64 << 24) as f32
}
