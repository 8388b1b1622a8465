//! Per-frame cost of the glare stage: resampling the 512² RGB PSF to the image's pixel pitch and the FFT
//! convolution of a 512², 1280 × 720 or 1920 × 1080 HDR frame, on 1 and 2 threads.

mod support;

use bevy_ecs::prelude::*;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use eyeglare::systems::convolve_glare;

fn convolve(c: &mut Criterion) {
    let mut group = c.benchmark_group("convolve");
    for threads in support::THREADS {
        let pool = support::pool(threads);
        for &(w, h) in support::images() {
            let mut sim = support::frame_world(w, h);
            let mut schedule = Schedule::default();
            schedule.add_systems(convolve_glare);
            let id = BenchmarkId::new(format!("{threads}t"), format!("{w}x{h}"));
            group.bench_function(id, |b| {
                b.iter(|| pool.install(|| schedule.run(&mut sim.world)))
            });
        }
    }
    group.finish();
}

criterion_group! { name = benches; config = support::criterion(); targets = convolve }
criterion_main!(benches);
