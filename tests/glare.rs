//! Glare composition against oracles (direct convolution), energy, edges, margins, angular size.

// Loops over pixels and channels index several planes together.
#![allow(clippy::needless_range_loop)]

mod common;

use bevy_ecs::prelude::*;
use common::lcg;
use eyeglare::config::GlareConfig;
use eyeglare::glare::composite::{Composite, SourceFrame};
use eyeglare::glare::convolve::{
    Convolver, FftConvolver, TiledConvolver, convolve_direct, kernel_radius, resample_psf,
};
use eyeglare::psf::Psf;
use eyeglare::systems::convolve_glare;
use eyeglare::util::image::HdrImage;

#[test]
fn fft_convolution_equals_direct_convolution() {
    for (w, h, k) in [
        (17usize, 11usize, 5usize),
        (40, 23, 9),
        (64, 64, 15),
        (9, 30, 7),
        (300, 170, 31),
    ] {
        let mut s = (w * h * k) as u64;
        let planes: Vec<Vec<f32>> = (0..3)
            .map(|_| (0..w * h).map(|_| lcg(&mut s) * 10.0).collect())
            .collect();
        let kernels: Vec<Vec<f32>> = (0..3)
            .map(|_| (0..k * k).map(|_| lcg(&mut s)).collect())
            .collect();
        // The whole-plane convolver, tiles of several sides (a tile just wider than the kernel, one
        // larger than the image), and whichever the cost model picks.
        let convolvers: Vec<(String, Convolver)> = vec![
            (
                "whole".into(),
                Convolver::Whole(FftConvolver::new(w, h, k, 3)),
            ),
            (
                format!("tiles {}", k + 1),
                Convolver::Tiled(TiledConvolver::new(w, h, k, k + 1, 3)),
            ),
            (
                format!("tiles {}", 2 * k + 2),
                Convolver::Tiled(TiledConvolver::new(w, h, k, 2 * k + 2, 3)),
            ),
            (
                "tiles 96".into(),
                Convolver::Tiled(TiledConvolver::new(w, h, k, 96, 3)),
            ),
            ("picked".into(), Convolver::new(w, h, k)),
        ];
        for (name, mut conv) in convolvers {
            let mut out = vec![vec![0f32; w * h]; 3];
            let [o0, o1, o2] = &mut out[..] else {
                unreachable!()
            };
            conv.convolve(
                [&planes[0], &planes[1], &planes[2]],
                [&kernels[0], &kernels[1], &kernels[2]],
                k,
                [o0, o1, o2],
            );
            for c in 0..3 {
                let slow = convolve_direct(&planes[c], w, h, &kernels[c], k);
                let peak = slow.iter().cloned().fold(0.0, f64::max);
                let err = out[c]
                    .iter()
                    .zip(&slow)
                    .map(|(a, b)| (f64::from(*a) - b).abs())
                    .fold(0.0, f64::max);
                assert!(
                    err / peak < 1e-5,
                    "{name}: {w}x{h}, k {k}, channel {c}: max error {:.2e} of peak",
                    err / peak
                );
            }
        }
    }
}

/// A world with a synthetic PSF and a source frame, ready for the composite system.
fn composite_world(
    w: usize,
    h: usize,
    psf_plane: &[f32],
    n: usize,
    margin: bool,
    glare: &GlareConfig,
) -> World {
    let mut world = World::new();
    let psf_dpp = 0.01;
    let vfov = 2.0 * (0.02f64.to_radians() * h as f64 / 2.0).atan().to_degrees(); // 0.02°/px at the centre
    let mut psf = Psf::new(n, 10.0, 575.0);
    psf.degrees_per_pixel = psf_dpp;
    psf.rgb = [psf_plane.to_vec(), psf_plane.to_vec(), psf_plane.to_vec()];
    psf.transmitted_mm2 = 1.0;
    // No wide part; no pupil, so no brightness reference (gain 1).
    let composite = Composite::new(w, h, vfov, n, psf_dpp, glare, margin, None, 0.0);
    let m = composite.margin;
    world.insert_resource(psf);
    world.insert_resource(SourceFrame {
        image: HdrImage::new(w + 2 * m, h + 2 * m),
        margin: m,
    });
    world.insert_resource(composite);
    world
}

fn gaussian_psf(n: usize, sigma: f64) -> Vec<f32> {
    let c = (n / 2) as f64;
    let mut p: Vec<f32> = (0..n * n)
        .map(|i| {
            let (y, x) = ((i / n) as f64 - c, (i % n) as f64 - c);
            (-(x * x + y * y) / (2.0 * sigma * sigma)).exp() as f32
        })
        .collect();
    let s: f32 = p.iter().sum();
    p.iter_mut().for_each(|v| *v /= s);
    p
}

fn run_composite(world: &mut World) {
    let mut schedule = Schedule::default();
    schedule.add_systems(convolve_glare);
    schedule.run(world);
}

/// A closed eye (no light through the pupil) shows a black frame, even after an open one left its
/// light in the composite's planes.
#[test]
fn a_closed_eye_shows_a_black_frame() {
    let n = 64;
    let psf = gaussian_psf(n, 4.0);
    let mut world = composite_world(80, 60, &psf, n, false, &GlareConfig::default());
    for p in world.resource_mut::<SourceFrame>().image.rgb.iter_mut() {
        *p = [3.0, 2.0, 1.0];
    }
    run_composite(&mut world);
    let centre = world.resource::<Composite>().output.rgb[30 * 80 + 40];
    assert!(centre[1] > 1.0, "the open frame's centre: {centre:?}");
    world.resource_mut::<Psf>().transmitted_mm2 = 0.0;
    run_composite(&mut world);
    let c = world.resource::<Composite>();
    assert!(c.closed);
    assert!(
        c.output.rgb.iter().all(|p| *p == [0.0; 3]),
        "a closed frame is not black"
    );
}

#[test]
fn a_single_bright_pixel_becomes_the_resampled_psf() {
    let n = 64;
    let psf = gaussian_psf(n, 4.0);
    let glare = GlareConfig::default();
    let mut world = composite_world(80, 60, &psf, n, false, &glare);
    let (x0, y0) = (30usize, 25usize);
    world.resource_mut::<SourceFrame>().image.rgb[y0 * 80 + x0] = [1000.0, 500.0, 250.0];
    run_composite(&mut world);
    let c = world.resource::<Composite>();
    let (q, r) = (c.q, c.r);
    assert!(
        (q - 0.5).abs() < 1e-6,
        "0.01°/px PSF on a 0.02°/px image: q = {q}"
    );
    let mut kernel = resample_psf(&psf, n, q, r);
    let sum: f32 = kernel.iter().sum();
    kernel.iter_mut().for_each(|v| *v /= sum);
    let k = 2 * r + 1;
    let mut max_err = 0f32;
    for y in 0..60 {
        for x in 0..80 {
            let (dx, dy) = (
                x as isize - x0 as isize + r as isize,
                y as isize - y0 as isize + r as isize,
            );
            let expected = if dx >= 0 && dy >= 0 && (dx as usize) < k && (dy as usize) < k {
                kernel[dy as usize * k + dx as usize]
            } else {
                0.0
            };
            for (ch, v) in [1000.0f32, 500.0, 250.0].iter().enumerate() {
                max_err = max_err.max((c.output.rgb[y * 80 + x][ch] - v * expected).abs());
            }
        }
    }
    assert!(
        max_err < 1e-3,
        "max deviation from the placed PSF: {max_err} (peak {})",
        1000.0 * kernel.iter().cloned().fold(0.0, f32::max)
    );
}

#[test]
fn pixels_below_the_threshold_pass_through_and_the_bright_ones_spread() {
    // With `glare.threshold_cd_m2`, a frame is its dim pixels unchanged plus the convolution of its
    // bright ones: by linearity, the same frame with only the bright pixels at threshold 0, plus the
    // dim ones.
    let (n, w, h) = (64, 80, 60);
    let psf = gaussian_psf(n, 3.0);
    let thresholded = GlareConfig {
        threshold_cd_m2: 100.0,
        ..GlareConfig::default()
    };
    let mut world = composite_world(w, h, &psf, n, false, &thresholded);
    let mut bright_only = composite_world(w, h, &psf, n, false, &GlareConfig::default());
    let mut dim = vec![[0f32; 3]; w * h];
    let mut s = 11u64;
    for p in dim.iter_mut() {
        // Each channel below 60 cd/m², so every luminance is below the threshold.
        *p = [lcg(&mut s) * 60.0, lcg(&mut s) * 60.0, lcg(&mut s) * 60.0];
    }
    let lights = [
        (30usize, 25usize, [2e4f32, 1e4, 5e3]),
        (61, 40, [300.0, 250.0, 200.0]),
    ];
    {
        let mut src = world.resource_mut::<SourceFrame>();
        src.image.rgb.copy_from_slice(&dim);
        let mut only = bright_only.resource_mut::<SourceFrame>();
        for &(x, y, v) in &lights {
            src.image.rgb[y * w + x] = v;
            only.image.rgb[y * w + x] = v;
        }
    }
    run_composite(&mut world);
    run_composite(&mut bright_only);
    let (out, spread) = (
        &world.resource::<Composite>().output,
        &bright_only.resource::<Composite>().output,
    );
    let mut max_err = 0f32;
    for i in 0..w * h {
        let passed = if lights.iter().any(|&(x, y, _)| y * w + x == i) {
            [0.0; 3]
        } else {
            dim[i]
        };
        for c in 0..3 {
            max_err = max_err.max((out.rgb[i][c] - (spread.rgb[i][c] + passed[c])).abs());
        }
    }
    // The f32 transforms' rounding, about 1e-7 of the brightest pixel.
    assert!(
        max_err < 1e-2,
        "max deviation from the split frame: {max_err}"
    );
    // The lights did spread: a neighbour of the first one is well above its dim value.
    let i = 25 * w + 31;
    assert!(
        out.rgb[i][0] > dim[i][0] + 100.0,
        "{:?} vs {:?}",
        out.rgb[i],
        dim[i]
    );
}

#[test]
fn energy_is_conserved_and_nothing_wraps() {
    let n = 64;
    let psf = gaussian_psf(n, 3.0);
    let mut world = composite_world(120, 90, &psf, n, false, &GlareConfig::default());
    {
        let mut src = world.resource_mut::<SourceFrame>();
        let mut s = 5u64;
        for y in 20..70 {
            for x in 20..100 {
                src.image.rgb[y * 120 + x] = [lcg(&mut s) * 1e4, lcg(&mut s) * 10.0, lcg(&mut s)];
            }
        }
        // A bright pixel at the left edge.
        src.image.rgb[45 * 120] = [1e6, 0.0, 0.0];
    }
    let before: Vec<f64> = (0..3)
        .map(|c| {
            world
                .resource::<SourceFrame>()
                .image
                .rgb
                .iter()
                .map(|p| f64::from(p[c]))
                .sum()
        })
        .collect();
    run_composite(&mut world);
    let out = &world.resource::<Composite>().output;
    let r = world.resource::<Composite>().r;
    // Inside: the interior block's light is conserved (the edge pixel loses what falls off the left edge).
    let after: Vec<f64> = (0..3)
        .map(|c| out.rgb.iter().map(|p| f64::from(p[c])).sum())
        .collect();
    for c in 1..3 {
        assert!(
            (after[c] / before[c] - 1.0).abs() < 1e-3,
            "channel {c}: {} → {}",
            before[c],
            after[c]
        );
    }
    // The left-edge pixel puts nothing at the right edge (linear, not circular, convolution): a wrap would
    // bring a good part of its 1e6 there; what is left is the f32 transforms' rounding noise, about 1e-9
    // of that pixel per output pixel (measured 0.011 summed over the column with paired tiles).
    let right_edge: f32 = (0..90).map(|y| out.rgb[y * 120 + 119][0]).sum();
    assert!(
        right_edge.abs() < 0.1,
        "light wrapped to the right edge: {right_edge}"
    );
    assert!(
        out.rgb[45 * 120 + 1][0] > 1.0,
        "the edge pixel spread to its right"
    );
    assert!(r > 2);
}

#[test]
fn a_light_just_outside_the_frame_brightens_its_edge() {
    let n = 64;
    let psf = gaussian_psf(n, 6.0);
    let mut world = composite_world(60, 40, &psf, n, true, &GlareConfig::default());
    let m = world.resource::<Composite>().margin;
    assert!(m > 2, "margin {m}");
    let fw = 60 + 2 * m;
    // A light one pixel outside the left edge, in the margin.
    world.resource_mut::<SourceFrame>().image.rgb[(20 + m) * fw + (m - 1)] = [1e5; 3];
    run_composite(&mut world);
    let out = &world.resource::<Composite>().output;
    assert!(
        out.rgb[20 * 60][1] > 100.0,
        "edge pixel {:?}",
        out.rgb[20 * 60]
    );
    assert!(out.rgb[20 * 60 + 59][1].abs() < 1e-3);
}

#[test]
fn the_resampled_psf_keeps_its_angular_size() {
    // A PSF at 0.01°/px on a 0.02°/px image halves in pixels: its RMS radius halves, its energy stays.
    let n = 128;
    let psf = gaussian_psf(n, 8.0);
    let rms = |p: &[f32], side: usize| {
        let c = (side / 2) as f64;
        let (mut w, mut m) = (0.0, 0.0);
        for (i, v) in p.iter().enumerate() {
            let (y, x) = ((i / side) as f64 - c, (i % side) as f64 - c);
            w += f64::from(*v);
            m += f64::from(*v) * (x * x + y * y);
        }
        ((m / w).sqrt(), w)
    };
    let r = kernel_radius(n, 0.5);
    let kernel = resample_psf(&psf, n, 0.5, r);
    let (rms_psf, e_psf) = rms(&psf, n);
    let (rms_kernel, e_kernel) = rms(&kernel, 2 * r + 1);
    assert!(
        (e_kernel / e_psf - 1.0).abs() < 1e-5,
        "energy {e_psf} → {e_kernel}"
    );
    // Box-filtering to the coarser grid adds (1² − 0.5²)/6 px² per axis pair: correct for it.
    let expected = (0.25 * rms_psf * rms_psf + 2.0 * (1.0 - 0.25) / 12.0).sqrt();
    assert!(
        (rms_kernel / expected - 1.0).abs() < 0.01,
        "rms {rms_kernel:.4} px, expected {expected:.4} (PSF {rms_psf:.4})"
    );
    assert!((rms_kernel / rms_psf - 0.5).abs() < 0.02);
}

#[test]
fn no_output_sample_is_negative_where_the_kernel_is() {
    // A colour PSF is negative where its light is out of the Rec.709 gamut: here a Gaussian core with a
    // negative ring (a difference of Gaussians). The light beside the source would be negative; the
    // frame clips it to 0 and keeps the rest.
    let n = 64;
    let (core, wide) = (gaussian_psf(n, 3.0), gaussian_psf(n, 9.0));
    let psf: Vec<f32> = core
        .iter()
        .zip(&wide)
        .map(|(a, b)| 1.5 * a - 0.5 * b)
        .collect();
    assert!(psf.iter().any(|&v| v < 0.0));
    let mut world = composite_world(80, 60, &psf, n, false, &GlareConfig::default());
    world.resource_mut::<SourceFrame>().image.rgb[30 * 80 + 40] = [1e4; 3];
    run_composite(&mut world);
    let out = &world.resource::<Composite>().output;
    let negative = out.rgb.iter().flatten().filter(|&&v| v < 0.0).count();
    assert_eq!(negative, 0, "{negative} negative samples");
    // Where the ring is, the unclamped value is negative (the oracle: the kernel itself).
    let c = world.resource::<Composite>();
    let kernel = resample_psf(&psf, n, c.q, c.r);
    let side = 2 * c.r + 1;
    let ring = kernel.iter().position(|&v| v < 0.0).unwrap();
    let (ky, kx) = (ring / side, ring % side);
    let (y, x) = (30 + ky - c.r, 40 + kx - c.r);
    assert_eq!(out.rgb[y * 80 + x], [0.0; 3]);
    // The core keeps its light.
    assert!(
        out.rgb[30 * 80 + 40][1] > 500.0,
        "{:?}",
        out.rgb[30 * 80 + 40]
    );
}

/// The default eye's colour PSF on the kernel grid of frames of `height` lines at `vfov_deg` (frame 3,
/// each channel normalised to 1): as the composite reads it (binned from the bands' PSFs where the
/// scaled mode inserts a `BinnedPsf`) and the N × N colour PSF resampled to that grid.
fn kernel_and_resampled(
    config: &eyeglare::Config,
    height: usize,
    vfov_deg: f64,
) -> (Option<[Vec<f32>; 3]>, [Vec<f32>; 3]) {
    let mut sim = eyeglare::Simulation::new(config);
    eyeglare::psf::insert_optics(&mut sim.world, config, false).expect("optics");
    let composite = Composite::for_world(
        &mut sim.world,
        height,
        height,
        vfov_deg,
        &config.glare,
        false,
    );
    let (q, r) = (composite.q, composite.r);
    sim.world.insert_resource(composite);
    sim.world.insert_resource(SourceFrame {
        image: HdrImage::new(height, height),
        margin: 0,
    });
    sim.fast_forward_to(2);
    sim.step();
    let unit = |mut v: Vec<f32>| {
        let s: f64 = v.iter().map(|&x| f64::from(x)).sum();
        v.iter_mut().for_each(|x| *x = (f64::from(*x) / s) as f32);
        v
    };
    let psf = sim.world.resource::<Psf>();
    let resampled = std::array::from_fn(|c| unit(resample_psf(&psf.rgb[c], psf.n, q, r)));
    let binned = sim
        .world
        .get_resource::<eyeglare::psf::binned::BinnedPsf>()
        .map(|b| std::array::from_fn(|c| unit(b.rgb[c].clone())));
    (binned, resampled)
}

/// The relative L2 distance of `a` from `b`.
fn relative_l2(a: &[f32], b: &[f32]) -> f64 {
    let (mut d2, mut s2) = (0.0f64, 0.0f64);
    for (a, b) in a.iter().zip(b) {
        d2 += (f64::from(*a) - f64::from(*b)).powi(2);
        s2 += f64::from(*b).powi(2);
    }
    (d2 / s2).sqrt()
}

#[test]
fn the_binned_kernel_is_the_resampled_colour_psf_and_as_close_to_the_exact_mode() {
    // The composite's near kernel comes straight from the bands' PSFs (whole cells of each band's PSF
    // mapped to each wavelength's scale); the path it replaced rescales point samples onto the N × N
    // grid and resamples them: they differ only inside a PSF sample. Against the exact mode (one
    // chirp-z transform per wavelength, resampled), whose distance from both is the bands' own error,
    // the binned kernel is no further than the resampled one, within half a per cent. (Without
    // chromatic aberration, whose one band keeps the short wavelengths' sharp cores, the binned kernel
    // is 10× closer to the exact mode in B: 9.4e-4 against 9.1e-3.) Kernels too wide for binning to
    // pay (720 lines at 3°: 649 pixels across) are resampled from the N × N colour PSF.
    let config = eyeglare::Config::default();
    let (binned, _) = kernel_and_resampled(&config, 720, 3.0);
    assert!(binned.is_none(), "a 649-pixel kernel was binned");
    let mut exact = config.clone();
    exact.optics.chromatic = eyeglare::config::Chromatic::Exact;
    let mut scaled_up = config.clone();
    scaled_up.glare.scale = 4.0;
    let mut one_band = config.clone();
    one_band.optics.lca = false;
    for (config, height, vfov, tolerance) in [
        (&config, 512, 40.0, 0.005),
        (&config, 600, 9.0, 0.015),
        (&scaled_up, 512, 40.0, 0.012),
        (&one_band, 512, 40.0, 0.012),
    ] {
        let (binned, resampled) = kernel_and_resampled(config, height, vfov);
        let binned = binned.expect("the scaled mode bins its kernel where that pays");
        let truth = (config.glare.scale == 1.0).then(|| {
            let mut exact = exact.clone();
            exact.optics.lca = config.optics.lca;
            let (none, truth) = kernel_and_resampled(&exact, height, vfov);
            assert!(none.is_none(), "the exact mode resamples its colour PSF");
            truth
        });
        for c in 0..3 {
            let apart = relative_l2(&binned[c], &resampled[c]);
            let what = format!(
                "{height} lines at {vfov}°, scale {}, channel {c}",
                config.glare.scale
            );
            assert!(
                apart < tolerance,
                "{what}: binned and resampled {apart:.2e} apart"
            );
            if let Some(truth) = &truth {
                let (b, r) = (
                    relative_l2(&binned[c], &truth[c]),
                    relative_l2(&resampled[c], &truth[c]),
                );
                println!(
                    "{what}: apart {apart:.2e}; from the exact mode: binned {b:.2e}, resampled {r:.2e}"
                );
                assert!(
                    b < r + 0.005,
                    "{what}: binned {b:.2e} from the exact mode, resampled {r:.2e}"
                );
            }
        }
    }
}

#[test]
fn frames_without_the_psf_files_colour_psf_are_the_same_bits() {
    // `glare.write_psf = false` skips the N × N colour PSF that only the PSF files read: the frames
    // are those of a run that makes it, bit for bit, with and without chromatic aberration.
    for lca in [true, false] {
        let mut config = eyeglare::Config::default();
        config.aperture.grid = 128;
        config.optics.lca = lca;
        let frames = |kernel_only: bool| {
            let mut sim = eyeglare::Simulation::new(&config);
            eyeglare::psf::insert_optics(&mut sim.world, &config, false).expect("optics");
            eyeglare::psf::colour_psf_only(&mut sim.world);
            if kernel_only {
                eyeglare::psf::binned::binned_kernel_only(&mut sim.world);
            }
            let composite =
                Composite::for_world(&mut sim.world, 96, 64, 20.0, &config.glare, false);
            sim.world.insert_resource(composite);
            let mut image = HdrImage::new(96, 64);
            image.rgb[30 * 96 + 40] = [1e5, 5e4, 2e4];
            image
                .rgb
                .iter_mut()
                .skip(7)
                .step_by(13)
                .for_each(|p| *p = [3.0, 2.0, 1.0]);
            sim.world.insert_resource(SourceFrame { image, margin: 0 });
            (0..3)
                .map(|_| {
                    sim.step();
                    let rgb = sim.world.resource::<Psf>().rgb[1].iter().any(|&v| v != 0.0);
                    let out = &sim.world.resource::<Composite>().output.rgb;
                    (
                        out.iter()
                            .flatten()
                            .map(|v| v.to_bits())
                            .collect::<Vec<_>>(),
                        rgb,
                    )
                })
                .collect::<Vec<_>>()
        };
        let (full, kernel_only) = (frames(false), frames(true));
        for (f, ((a, made), (b, skipped))) in full.iter().zip(&kernel_only).enumerate() {
            assert!(a == b, "lca {lca}, frame {f}: the frames differ");
            assert!(
                *made && !*skipped,
                "lca {lca}: the N × N colour PSF made {made}, skipped {skipped}"
            );
        }
    }
}
