//! Per-frame cost of the spectral stage: the monochromatic PSF rescaled to every wavelength and integrated
//! against the CIE 1931 functions into RGB (N = 256 … 2048; 16 and 32 wavelengths; 1 and 2 threads).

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

criterion_group! { name = benches; config = support::criterion(); targets = spectral }
criterion_main!(benches);
