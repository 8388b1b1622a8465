//! Per-frame cost of the Dynamics stage (pupil, lids, lashes, lens springs and particles, vitreous) for the
//! default eye, at several frame rates (the substep count follows the frame interval).

mod support;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use eyeglare::{Config, Simulation};

fn dynamics(c: &mut Criterion) {
    let mut group = c.benchmark_group("dynamics");
    for fps in [24.0, 60.0] {
        let mut config = Config::default();
        config.run.fps = fps;
        let mut sim = Simulation::new(&config);
        sim.fast_forward_to(10);
        group.bench_with_input(BenchmarkId::new("default_eye_step", fps), &fps, |b, _| {
            b.iter(|| std::hint::black_box(sim.step().pupil_mm));
        });
    }
    group.finish();
}

criterion_group! { name = benches; config = support::criterion(); targets = dynamics }
criterion_main!(benches);
