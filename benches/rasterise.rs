//! Per-frame cost of rasterising every part of the default eye into the N² aperture grid (N = 256, 512,
//! 1024, 2048; static parts are drawn once, outside the loop).

mod support;

use bevy_ecs::prelude::*;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use eyeglare::systems::rasterise_aperture;

fn rasterise(c: &mut Criterion) {
    let mut group = c.benchmark_group("rasterise");
    for &n in support::grids() {
        let mut sim = support::eye(n, 32);
        let mut schedule = Schedule::default();
        schedule.add_systems(rasterise_aperture);
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| schedule.run(&mut sim.world))
        });
    }
    group.finish();
}

criterion_group! { name = benches; config = support::criterion(); targets = rasterise }
criterion_main!(benches);
