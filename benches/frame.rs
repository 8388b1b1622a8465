//! Per-frame cost of whole frames on 1 and 2 threads: the PSF frame (rasterise + FFT + 32-λ RGB, N = 256
//! … 2048) and the glare frame (dynamics, the 512² PSF frame, resampling and FFT convolution of a 512²,
//! 1280 × 720 or 1920 × 1080 HDR input, as `eyeglare apply` runs it). Side by side at 2 threads: the same
//! without the eye's chromatic aberration (one FFT instead of one per wavelength band) and without the
//! wide part.

mod support;

use bevy_ecs::prelude::*;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use eyeglare::systems::{compute_psf, integrate_spectrum, rasterise_aperture};

fn psf_frame(c: &mut Criterion) {
    let mut group = c.benchmark_group("psf_frame");
    for threads in support::THREADS {
        let pool = support::pool(threads);
        for &n in support::grids() {
            let mut sim = support::eye(n, 32);
            let mut schedule = Schedule::default();
            schedule.add_systems((rasterise_aperture, compute_psf, integrate_spectrum).chain());
            group.bench_with_input(BenchmarkId::new(format!("{threads}t"), n), &n, |b, _| {
                b.iter(|| pool.install(|| schedule.run(&mut sim.world)))
            });
        }
    }
    group.finish();
}

/// The PSF frame without chromatic aberration (`optics.lca = false`): one rescaled FFT.
fn psf_frame_without_lca(c: &mut Criterion) {
    let mut group = c.benchmark_group("psf_frame_without_lca");
    let mut config = eyeglare::Config::default();
    config.optics.lca = false;
    let pool = support::pool(2);
    for &n in support::grids() {
        let mut sim = support::eye_with(n, 32, &config);
        let mut schedule = Schedule::default();
        schedule.add_systems((rasterise_aperture, compute_psf, integrate_spectrum).chain());
        group.bench_with_input(BenchmarkId::new("2t", n), &n, |b, _| {
            b.iter(|| pool.install(|| schedule.run(&mut sim.world)))
        });
    }
    group.finish();
}

fn glare_frame(c: &mut Criterion) {
    let mut group = c.benchmark_group("glare_frame");
    for threads in support::THREADS {
        let pool = support::pool(threads);
        for &(w, h) in support::images() {
            let mut sim = support::frame_world(w, h);
            let id = BenchmarkId::new(format!("{threads}t"), format!("{w}x{h}"));
            group.bench_function(id, |b| {
                b.iter(|| pool.install(|| std::hint::black_box(sim.step().pupil_mm)))
            });
        }
    }
    group.finish();
}

/// The same frames with the near field alone (`optics.wide_scatter = false`): the wide part's cost is
/// the difference, measured side by side in one run.
fn glare_frame_near_only(c: &mut Criterion) {
    let mut group = c.benchmark_group("glare_frame_near_only");
    let mut config = eyeglare::Config::default();
    config.optics.wide_scatter = false;
    let pool = support::pool(2);
    for &(w, h) in support::images() {
        let mut sim = support::frame_world_with(w, h, &config);
        let id = BenchmarkId::new("2t", format!("{w}x{h}"));
        group.bench_function(id, |b| {
            b.iter(|| pool.install(|| std::hint::black_box(sim.step().pupil_mm)))
        });
    }
    group.finish();
}

/// The glare frames without chromatic aberration.
fn glare_frame_without_lca(c: &mut Criterion) {
    let mut group = c.benchmark_group("glare_frame_without_lca");
    let mut config = eyeglare::Config::default();
    config.optics.lca = false;
    let pool = support::pool(2);
    for &(w, h) in support::images() {
        let mut sim = support::frame_world_with(w, h, &config);
        let id = BenchmarkId::new("2t", format!("{w}x{h}"));
        group.bench_function(id, |b| {
            b.iter(|| pool.install(|| std::hint::black_box(sim.step().pupil_mm)))
        });
    }
    group.finish();
}

criterion_group! { name = benches; config = support::criterion(); targets = psf_frame, psf_frame_without_lca, glare_frame, glare_frame_without_lca, glare_frame_near_only }
criterion_main!(benches);
