//! Per-frame cost of the spectral stage: the monochromatic PSF rescaled to every wavelength and integrated
//! against the CIE 1931 functions into RGB (N = 256 … 2048; 16 and 32 wavelengths; 1 and 2 threads);
//! and side by side at 2 threads and 32 wavelengths, the same stage as a glare run without PSF files
//! makes it: the bands binned straight onto a 1920 × 1080, 40° frame's kernel grid, no N × N colour PSF.

mod support;

use bevy_ecs::prelude::*;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use eyeglare::systems::integrate_spectrum;

fn spectral(c: &mut Criterion) {
    let mut group = c.benchmark_group("spectral");
    for threads in support::THREADS {
        let pool = support::pool(threads);
        for &lambdas in support::wavelength_counts() {
            for &n in support::grids() {
                let mut sim = support::eye(n, lambdas);
                let mut schedule = Schedule::default();
                schedule.add_systems(integrate_spectrum);
                let id = BenchmarkId::new(format!("{lambdas}l_{threads}t"), n);
                group.bench_with_input(id, &n, |b, _| {
                    b.iter(|| pool.install(|| schedule.run(&mut sim.world)))
                });
            }
        }
    }
    group.finish();
}

/// The stage binned onto the kernel grid of a 1920 × 1080 frame at 40° (as `Composite::for_world` plans
/// it), without the N × N colour PSF (`glare.write_psf = false`), at 2 threads.
fn spectral_binned(c: &mut Criterion) {
    let mut group = c.benchmark_group("spectral_binned");
    let pool = support::pool(2);
    for &n in support::grids() {
        let mut sim = support::eye(n, 32);
        let dpp = sim.world.resource::<eyeglare::psf::Psf>().degrees_per_pixel;
        let q = dpp / eyeglare::glare::composite::degrees_per_pixel(40.0, 1080);
        let r =
            eyeglare::glare::composite::full_kernel_radius(n as usize, dpp, 1080, 40.0, 1.0, true);
        assert!(eyeglare::psf::BinnedPsf::insert(&mut sim.world, q, r));
        eyeglare::psf::binned_kernel_only(&mut sim.world);
        let mut schedule = Schedule::default();
        schedule.add_systems(integrate_spectrum);
        group.bench_with_input(BenchmarkId::new("32l_2t", n), &n, |b, _| {
            b.iter(|| pool.install(|| schedule.run(&mut sim.world)))
        });
    }
    group.finish();
}

criterion_group! { name = benches; config = support::criterion(); targets = spectral, spectral_binned }
criterion_main!(benches);
