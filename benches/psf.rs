//! Per-frame cost of the PSF stage: rasterise the default eye's aperture, FFT it, integrate the
//! 32-wavelength RGB PSF; and each step alone. Grids 256², 512², 1024². The World is built once per size.

use bevy_ecs::prelude::*;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use eyeglare::psf::insert_optics;
use eyeglare::systems::{compute_psf, integrate_spectrum, rasterise_aperture};
use eyeglare::{Config, Simulation};

fn eye(n: u32) -> Simulation {
    let mut config = Config::default();
    config.aperture.grid = n;
    let mut sim = Simulation::new(&config);
    insert_optics(&mut sim.world, &config, false).expect("default optics");
    sim.fast_forward_to(5);
    sim
}

fn psf_stage(c: &mut Criterion) {
    let mut group = c.benchmark_group("psf_frame");
    group.sample_size(30);
    for n in [256u32, 512, 1024] {
        let mut sim = eye(n);
        let mut all = Schedule::default();
        all.add_systems((rasterise_aperture, compute_psf, integrate_spectrum).chain());
        group.bench_with_input(BenchmarkId::new("rasterise+fft+rgb32", n), &n, |b, _| {
            b.iter(|| all.run(&mut sim.world))
        });
        let single = |system: fn(&mut Schedule)| {
            let mut schedule = Schedule::default();
            system(&mut schedule);
            schedule
        };
        let parts: [(&str, fn(&mut Schedule)); 3] = [
            ("rasterise", |s| {
                s.add_systems(rasterise_aperture);
            }),
            ("fft", |s| {
                s.add_systems(compute_psf);
            }),
            ("rgb32", |s| {
                s.add_systems(integrate_spectrum);
            }),
        ];
        for (name, add) in parts {
            let mut schedule = single(add);
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| schedule.run(&mut sim.world))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, psf_stage);
criterion_main!(benches);
