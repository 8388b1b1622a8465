//! Per-frame cost of the monochromatic PSF: the N² complex FFT of the pupil function, |·|², centring and
//! normalisation (N = 256 … 2048), on 1 and 2 threads.

mod support;

use bevy_ecs::prelude::*;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use eyeglare::systems::compute_psf;

fn fft_psf(c: &mut Criterion) {
    let mut group = c.benchmark_group("fft_psf");
    for threads in support::THREADS {
        let pool = support::pool(threads);
        for &n in support::grids() {
            let mut sim = support::eye(n, 32);
            let mut schedule = Schedule::default();
            schedule.add_systems(compute_psf);
            group.bench_with_input(BenchmarkId::new(format!("{threads}t"), n), &n, |b, _| {
                b.iter(|| pool.install(|| schedule.run(&mut sim.world)))
            });
        }
    }
    group.finish();
}

criterion_group! { name = benches; config = support::criterion(); targets = fft_psf }
criterion_main!(benches);
