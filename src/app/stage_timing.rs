//! `eyeglare bench`: a quick table of per-frame medians of every stage on this machine, for users who
//! want to know what each stage costs before a long run. (The criterion benches in `benches/` are the
//! careful measurement; this is the same work timed with a wall clock, median of repeated runs.)

use std::time::Instant;

use bevy_ecs::prelude::*;

use crate::camera::render::Renderer;
use crate::config::Config;
use crate::error::Error;
use crate::glare::composite::SourceFrame;
use crate::psf::insert_optics;
use crate::schedule::Simulation;
use crate::systems::{
    compute_psf, convolve_glare, integrate_spectrum, rasterise_aperture, sum_wide_scatter,
};
use crate::util::image::HdrImage;

/// One row of the table: stage name and median seconds per frame.
pub struct Timing {
    /// What was timed.
    pub stage: String,
    /// Median wall time of one run, s.
    pub median_s: f64,
}

fn median_of(runs: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut times: Vec<f64> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn system_schedule<M>(
    system: impl IntoScheduleConfigs<bevy_ecs::system::ScheduleSystem, M>,
) -> Schedule {
    let mut schedule = Schedule::default();
    schedule.add_systems(system);
    schedule
}

/// Times every stage for `config` (its aperture grid), glare on `width` × `height` frames, `runs` times.
pub fn time_stages(
    config: &Config,
    width: usize,
    height: usize,
    runs: usize,
) -> Result<Vec<Timing>, Error> {
    let mut rows = Vec::new();
    let mut push = |stage: String, median_s: f64| rows.push(Timing { stage, median_s });
    let n = config.aperture.grid;
    // Dynamics alone.
    let mut sim = Simulation::new(config);
    sim.fast_forward_to(5);
    push(
        format!("dynamics (one {} fps frame)", config.run.fps),
        median_of(runs * 10, || {
            sim.skip();
        }),
    );
    // The PSF stages.
    insert_optics(&mut sim.world, config, false)?;
    sim.step();
    for (name, mut schedule) in [
        ("rasterise aperture", system_schedule(rasterise_aperture)),
        ("FFT PSF", system_schedule(compute_psf)),
        ("32-λ RGB PSF", system_schedule(integrate_spectrum)),
    ] {
        let label = format!("{name} ({n}²)");
        push(label, median_of(runs, || schedule.run(&mut sim.world)));
    }
    // The wide part: its cost follows the particles, not the grid.
    let mut wide = system_schedule(sum_wide_scatter);
    push(
        "wide part (the particles' far fields)".into(),
        median_of(runs, || wide.run(&mut sim.world)),
    );
    // Glare composition on a synthetic frame with street-light highlights.
    let mut image = HdrImage::new(width, height);
    for (i, p) in image.rgb.iter_mut().enumerate() {
        *p = if i % 9973 == 0 {
            [5e4, 4e4, 3e4]
        } else {
            [2.0, 2.0, 2.5]
        };
    }
    sim.world.insert_resource(SourceFrame { image, margin: 0 });
    let composite = crate::glare::composite::Composite::for_world(
        &mut sim.world,
        width,
        height,
        40.0,
        &config.glare,
        false,
    );
    let k = 2 * composite.r + 1;
    sim.world.insert_resource(composite);
    // The colour PSF as a glare run makes it: binned onto the kernel's grid, and N × N as well only
    // for the PSF files (`glare.write_psf`).
    if !config.glare.write_psf {
        crate::psf::binned::binned_kernel_only(&mut sim.world);
    }
    let mut colour = system_schedule(integrate_spectrum);
    push(
        if config.glare.write_psf {
            format!("32-λ RGB PSF ({n}²) and kernel ({k}²)")
        } else {
            format!("32-λ kernel ({k}², glare.write_psf off)")
        },
        median_of(runs, || colour.run(&mut sim.world)),
    );
    let mut convolve = system_schedule(convolve_glare);
    push(
        format!("convolve glare ({width} x {height})"),
        median_of(runs, || convolve.run(&mut sim.world)),
    );
    // As `apply` runs it: no mono PSF where the colour PSF does not need it.
    crate::psf::colour_psf_only(&mut sim.world);
    let files = if config.glare.write_psf {
        ", PSF file's N² colour PSF"
    } else {
        ""
    };
    push(
        format!("whole glare frame ({width} x {height}, {n}² PSF{files})"),
        median_of(runs, || {
            sim.step();
        }),
    );
    // Ray casting the demo scene at the same size, one sample per pixel.
    let mut scene = crate::camera::scene::demo::demo();
    scene.camera.width = width as u32;
    scene.camera.height = height as u32;
    let view = crate::camera::view::CameraView::at(&scene.camera, 0.0, None, None);
    let renderer = Renderer::new(scene);
    let mut frame = HdrImage::new(width, height);
    push(
        format!("ray cast demo scene ({width} x {height}, 1 spp, shaded)"),
        median_of(runs.min(5), || renderer.render(&view, 1, 0, &mut frame)),
    );
    Ok(rows)
}

/// The table as text.
pub fn table(rows: &[Timing], threads: usize) -> String {
    let mut out = format!(
        "per-frame medians on {threads} thread(s)\n{:<52} {:>12} {:>10}\n",
        "stage", "median", "per s"
    );
    for r in rows {
        out.push_str(&format!(
            "{:<52} {:>9.3} ms {:>10.1}\n",
            r.stage,
            1e3 * r.median_s,
            1.0 / r.median_s
        ));
    }
    out
}
