//! Per-frame cost of whole frames on 1 and 2 threads: the PSF frame (rasterise, then the 32-λ RGB PSF,
//! one FFT per wavelength band, N = 256 … 2048; the mono PSF's FFT only where the RGB PSF is made from
//! it, as `psf` and `apply` run it) and the glare frame (dynamics, the 512² PSF's bands binned onto the
//! image's grid as the near kernel, and the FFT convolution of a 512², 1280 × 720 or 1920 × 1080 HDR
//! input, as `eyeglare apply` runs it with `glare.write_psf = false`: no N × N colour PSF). Side by
//! side at 2 threads: the same with the N × N colour PSF that the default PSF files add, without the
//! eye's chromatic aberration (one FFT instead of one per wavelength band) and without the wide part.

mod support;

use bevy_ecs::prelude::*;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use eyeglare::systems::{compute_psf, integrate_spectrum, rasterise_aperture};

/// PSF frames of the eye `config` (its grid set per size) in group `name`, at each of `threads`.
fn psf_frames(c: &mut Criterion, name: &str, threads: &[usize], config: &eyeglare::Config) {
    let mut group = c.benchmark_group(name);
    for &t in threads {
        let pool = support::pool(t);
        for &n in support::grids() {
            let mut sim = support::eye_with(n, 32, config);
            // As `psf` runs it: no mono PSF where the colour PSF does not need it.
            eyeglare::psf::colour_psf_only(&mut sim.world);
            let mut schedule = Schedule::default();
            schedule.add_systems((rasterise_aperture, compute_psf, integrate_spectrum).chain());
            group.bench_with_input(BenchmarkId::new(format!("{t}t"), n), &n, |b, _| {
                b.iter(|| pool.install(|| schedule.run(&mut sim.world)))
            });
        }
    }
    group.finish();
}

/// Glare frames of the eye `config` over the image sizes in group `name`, at each of `threads`.
fn glare_frames(c: &mut Criterion, name: &str, threads: &[usize], config: &eyeglare::Config) {
    let mut group = c.benchmark_group(name);
    for &t in threads {
        let pool = support::pool(t);
        for &(w, h) in support::images() {
            let mut sim = support::frame_world_with(w, h, config);
            let id = BenchmarkId::new(format!("{t}t"), format!("{w}x{h}"));
            group.bench_function(id, |b| {
                b.iter(|| pool.install(|| std::hint::black_box(sim.step().pupil_mm)))
            });
        }
    }
    group.finish();
}

/// The default eye with `change` applied.
fn eye_config(change: impl FnOnce(&mut eyeglare::Config)) -> eyeglare::Config {
    let mut config = eyeglare::Config::default();
    change(&mut config);
    config
}

fn psf_frame(c: &mut Criterion) {
    psf_frames(
        c,
        "psf_frame",
        &support::THREADS,
        &eyeglare::Config::default(),
    );
}

/// The PSF frame without chromatic aberration (`optics.lca = false`): one rescaled FFT.
fn psf_frame_without_lca(c: &mut Criterion) {
    let config = eye_config(|c| c.optics.lca = false);
    psf_frames(c, "psf_frame_without_lca", &[2], &config);
}

/// The glare stage's eye: no PSF files, so the colour PSF is made on the kernel's grid only.
fn glare_eye(change: impl FnOnce(&mut eyeglare::Config)) -> eyeglare::Config {
    eye_config(|c| {
        c.glare.write_psf = false;
        change(c)
    })
}

fn glare_frame(c: &mut Criterion) {
    glare_frames(c, "glare_frame", &support::THREADS, &glare_eye(|_| {}));
}

/// The glare frames as the default `apply` runs them, with the N × N colour PSF that its PSF files
/// (`glare.write_psf`, on by default) are written from.
fn glare_frame_with_psf_file(c: &mut Criterion) {
    let config = eye_config(|c| c.glare.write_psf = true);
    glare_frames(c, "glare_frame_with_psf_file", &[2], &config);
}

/// The glare frames without chromatic aberration.
fn glare_frame_without_lca(c: &mut Criterion) {
    let config = glare_eye(|c| c.optics.lca = false);
    glare_frames(c, "glare_frame_without_lca", &[2], &config);
}

/// The same frames with the near field alone (`optics.wide_scatter = false`): the wide part's cost is
/// the difference, measured side by side in one run.
fn glare_frame_near_only(c: &mut Criterion) {
    let config = glare_eye(|c| c.optics.wide_scatter = false);
    glare_frames(c, "glare_frame_near_only", &[2], &config);
}

criterion_group! { name = benches; config = support::criterion(); targets = psf_frame, psf_frame_without_lca, glare_frame, glare_frame_with_psf_file, glare_frame_without_lca, glare_frame_near_only }
criterion_main!(benches);
