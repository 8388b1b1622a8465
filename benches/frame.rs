//! Per-frame cost of the whole glare frame — dynamics, rasterise, FFT PSF, 32-wavelength RGB, PSF
//! resampling and FFT convolution — at 512 × 512 and 1920 × 1080 with 512² PSFs (an HDR input frame
//! with street-light highlights, as `eyeglare apply` runs it); and the convolution stage alone.

use bevy_ecs::prelude::*;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use eyeglare::composite::{Composite, SourceFrame};
use eyeglare::psf::{Psf, insert_optics};
use eyeglare::render::HdrImage;
use eyeglare::systems::convolve_glare;
use eyeglare::{Config, Simulation};

fn frame_world(w: usize, h: usize) -> Simulation {
    let config = Config::default();
    let mut sim = Simulation::new(&config);
    insert_optics(&mut sim.world, &config, false).expect("default optics");
    let mut image = HdrImage::new(w, h);
    for (i, p) in image.rgb.iter_mut().enumerate() {
        let (x, y) = (i % w, i / w);
        *p = if x % 97 == 13 && y % 61 == 7 {
            [5e4, 4e4, 3e4]
        } else {
            [2.0, 2.0, 2.5]
        };
    }
    let (n, dpp) = {
        let psf = sim.world.resource::<Psf>();
        (psf.n, psf.degrees_per_pixel)
    };
    sim.world.insert_resource(SourceFrame { image, margin: 0 });
    sim.world
        .insert_resource(Composite::new(w, h, 40.0, n, dpp, &config.glare, false));
    sim.fast_forward_to(3);
    sim
}

fn frame(c: &mut Criterion) {
    let mut group = c.benchmark_group("glare_frame");
    group.sample_size(20);
    for (w, h) in [(512usize, 512usize), (1920, 1080)] {
        let mut sim = frame_world(w, h);
        let label = format!("{w}x{h}");
        group.bench_function(BenchmarkId::new("whole_frame", &label), |b| {
            b.iter(|| std::hint::black_box(sim.step().pupil_mm))
        });
        let mut convolve = Schedule::default();
        convolve.add_systems(convolve_glare);
        group.bench_function(BenchmarkId::new("convolve", &label), |b| {
            b.iter(|| convolve.run(&mut sim.world))
        });
    }
    group.finish();
}

criterion_group!(benches, frame);
criterion_main!(benches);
