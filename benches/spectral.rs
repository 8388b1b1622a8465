//! Per-frame cost of the spectral stage: the monochromatic PSF rescaled to every wavelength and integrated
//! against the CIE 1931 functions into RGB (N = 256 … 2048; 16 and 32 wavelengths; 1 and 2 threads);
//! and side by side at 2 threads and 32 wavelengths, the same stage as a glare run without PSF files
//! makes it: the bands binned straight onto a 1920 × 1080, 40° frame's kernel grid, no N × N colour PSF;
//! and the two ways to the near kernel across kernel sides at 512² (binned, against the N × N colour
//! PSF plus its resampling), which `spectral::binned::binning_pays` chooses between.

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
        assert!(eyeglare::psf::binned::BinnedPsf::insert(
            &mut sim.world,
            q,
            r
        ));
        eyeglare::psf::binned::binned_kernel_only(&mut sim.world);
        let mut schedule = Schedule::default();
        schedule.add_systems(integrate_spectrum);
        group.bench_with_input(BenchmarkId::new("32l_2t", n), &n, |b, _| {
            b.iter(|| pool.install(|| schedule.run(&mut sim.world)))
        });
    }
    group.finish();
}

/// The near kernel of side k both ways at 512², 32 λ, 2 threads: `binned/k` the colour stage binned
/// onto the kernel (no N × N colour PSF), `resampled/k` the N × N colour stage and the resampling of its
/// three planes to the kernel, as the glare stage does where binning does not pay.
fn kernel_paths(c: &mut Criterion) {
    use eyeglare::glare::convolve::KernelResampler;
    let mut group = c.benchmark_group("kernel_paths_512_2t");
    let pool = support::pool(2);
    let sides: &[usize] = if support::quick() {
        &[73]
    } else {
        &[35, 73, 151, 201, 301]
    };
    for &k in sides {
        let r = k / 2;
        // A pitch whose near PSF about fills the kernel (a 512² PSF reaches about 256.5 q pixels).
        let q = r as f64 / 260.0;
        let mut sim = support::eye(512, 32);
        eyeglare::psf::binned::BinnedPsf::insert_unchecked(&mut sim.world, q, r);
        eyeglare::psf::binned::binned_kernel_only(&mut sim.world);
        let mut schedule = Schedule::default();
        schedule.add_systems(integrate_spectrum);
        group.bench_with_input(BenchmarkId::new("binned", k), &k, |b, _| {
            b.iter(|| pool.install(|| schedule.run(&mut sim.world)))
        });
        let mut sim = support::eye(512, 32);
        let mut resampler = KernelResampler::new(512, q, r);
        let mut kernels = [vec![0f32; k * k], vec![0f32; k * k], vec![0f32; k * k]];
        let mut schedule = Schedule::default();
        schedule.add_systems(integrate_spectrum);
        group.bench_with_input(BenchmarkId::new("resampled", k), &k, |b, _| {
            b.iter(|| {
                pool.install(|| {
                    schedule.run(&mut sim.world);
                    let psf = sim.world.resource::<eyeglare::psf::Psf>();
                    let [a, b, c] = &mut kernels;
                    resampler.resample([&psf.rgb[0], &psf.rgb[1], &psf.rgb[2]], [a, b, c]);
                })
            })
        });
    }
    group.finish();
}

criterion_group! { name = benches; config = support::criterion(); targets = spectral, spectral_binned, kernel_paths }
criterion_main!(benches);
