//! Counts heap allocations in steady-state frames: the per-frame path (dynamics, aperture, PSF,
//! 32-wavelength RGB, glare convolution) allocates nothing once its plans and buffers exist.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: defers to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn steady_state_frames_do_not_allocate() {
    use eyeglare::glare::composite::SourceFrame;
    use eyeglare::psf::insert_optics;
    use eyeglare::util::image::HdrImage;
    let mut config = eyeglare::Config::default();
    config.aperture.grid = 128;
    let mut sim = eyeglare::Simulation::new(&config);
    insert_optics(&mut sim.world, &config, false).unwrap();
    let mut image = HdrImage::new(200, 120);
    image.rgb[60 * 200 + 100] = [1e5; 3];
    sim.world.insert_resource(SourceFrame { image, margin: 0 });
    let composite = eyeglare::glare::composite::Composite::for_world(
        &mut sim.world,
        200,
        120,
        10.0,
        &config.glare,
        false,
    );
    sim.world.insert_resource(composite);
    // Warm up: plans, thread pool, first-frame settling, the static aperture.
    for _ in 0..10 {
        sim.step();
    }
    // Driven from outside rayon's pool, each parallel section injects a job into the pool's global queue,
    // whose blocks (63 jobs each) are allocated by crossbeam as it fills: with the frame's parallel
    // sections (FFT rows, column gathers, power, footprints, gains, spectral rows, convolution), about
    // ten of them per wavelength band and the eye's chromatic aberration giving about 20 bands per frame,
    // that is about 3 allocations per frame (3.4 measured), of blocks the queue then frees.
    let frames = 100;
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for _ in 0..frames {
        sim.step();
    }
    let outside = (ALLOCATIONS.load(Ordering::Relaxed) - before) as f64 / frames as f64;
    // Driven from a pool worker (nested parallel sections use the worker's own queue), nothing allocates.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let inside = pool.install(|| {
        for _ in 0..10 {
            sim.step();
        }
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        for _ in 0..frames {
            sim.step();
        }
        (ALLOCATIONS.load(Ordering::Relaxed) - before) as f64 / frames as f64
    });
    println!(
        "allocations per steady-state frame: {outside} driven from outside the pool, {inside} inside it"
    );
    // From outside the pool, rayon's injector allocates a block per 63 injected jobs (see above).
    assert!(outside <= 5.0, "{outside} allocations per frame");
    assert!(
        inside == 0.0,
        "{inside} allocations per frame inside the pool"
    );
}
