//! Shared set-up of the criterion benches: sizes, the quick mode, worlds built outside the timed loop,
//! and fixed-size thread pools.
//!
//! `EYEGLARE_BENCH_QUICK=1 cargo bench` is the smoke mode (smallest sizes, short measurements): it
//! checks that every bench runs, in about two minutes of measuring.
#![allow(dead_code)]

use std::time::Duration;

use criterion::Criterion;
use eyeglare::glare::composite::SourceFrame;
use eyeglare::psf::insert_optics;
use eyeglare::util::image::HdrImage;
use eyeglare::{Config, Simulation};

/// Whether `EYEGLARE_BENCH_QUICK` is set (to anything but `0`).
pub fn quick() -> bool {
    std::env::var("EYEGLARE_BENCH_QUICK").is_ok_and(|v| v != "0")
}

/// Criterion with measurement times that keep `cargo bench` under 15 minutes here, shorter when quick.
pub fn criterion() -> Criterion {
    let c = Criterion::default().configure_from_args();
    if quick() {
        c.warm_up_time(Duration::from_millis(300))
            .measurement_time(Duration::from_secs(1))
            .sample_size(10)
    } else {
        c.warm_up_time(Duration::from_secs(1))
            .measurement_time(Duration::from_secs(3))
            .sample_size(20)
    }
}

/// Aperture grid sides N.
pub fn grids() -> &'static [u32] {
    if quick() {
        &[256]
    } else {
        &[256, 512, 1024, 2048]
    }
}

/// Image sizes (width, height) of the glare stages.
pub fn images() -> &'static [(usize, usize)] {
    if quick() {
        &[(512, 512)]
    } else {
        &[(512, 512), (1280, 720), (1920, 1080)]
    }
}

/// Wavelength counts of the spectral stage.
pub fn wavelength_counts() -> &'static [u32] {
    if quick() { &[32] } else { &[16, 32] }
}

/// Thread counts.
pub const THREADS: [usize; 2] = [1, 2];

/// A rayon pool of exactly `threads` threads.
pub fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
}

/// The default eye with an `n`² grid and `wavelengths` samples, optics inserted, a few frames in.
pub fn eye(n: u32, wavelengths: u32) -> Simulation {
    eye_with(n, wavelengths, &Config::default())
}

/// [`eye`] with a given config (e.g. without chromatic aberration, the side-by-side baseline).
pub fn eye_with(n: u32, wavelengths: u32, config: &Config) -> Simulation {
    let mut config = config.clone();
    config.aperture.grid = n;
    config.optics.wavelengths = wavelengths;
    let mut sim = Simulation::new(&config);
    insert_optics(&mut sim.world, &config, false).expect("default optics");
    sim.fast_forward_to(5);
    sim.step();
    sim
}

/// The default eye (512² PSFs, 32 λ) compositing a `w` × `h` HDR frame with street-light highlights, as
/// `eyeglare apply` runs it, a few frames in.
pub fn frame_world(w: usize, h: usize) -> Simulation {
    frame_world_with(w, h, &Config::default())
}

/// [`frame_world`] with a given config (e.g. without the wide part, the side-by-side baseline).
pub fn frame_world_with(w: usize, h: usize, config: &Config) -> Simulation {
    let config = config.clone();
    let mut sim = Simulation::new(&config);
    insert_optics(&mut sim.world, &config, false).expect("default optics");
    // As `apply` runs it: no mono PSF where the colour PSF does not need it, and no N × N colour PSF
    // where no PSF file is written (`glare.write_psf = false`).
    eyeglare::psf::colour_psf_only(&mut sim.world);
    if !config.glare.write_psf {
        eyeglare::psf::binned::binned_kernel_only(&mut sim.world);
    }
    let mut image = HdrImage::new(w, h);
    for (i, p) in image.rgb.iter_mut().enumerate() {
        let (x, y) = (i % w, i / w);
        *p = if x % 97 == 13 && y % 61 == 7 {
            [5e4, 4e4, 3e4]
        } else {
            [2.0, 2.0, 2.5]
        };
    }
    sim.world.insert_resource(SourceFrame { image, margin: 0 });
    let composite = eyeglare::glare::composite::Composite::for_world(
        &mut sim.world,
        w,
        h,
        40.0,
        &config.glare,
        false,
    );
    sim.world.insert_resource(composite);
    sim.fast_forward_to(3);
    sim.step();
    sim
}
