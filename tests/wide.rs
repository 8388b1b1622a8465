//! The wide part of the PSF (beyond the grid's window) against analytic answers and oracles: Bessel
//! functions against their integral, a disc's Airy pattern and its energy, the halo's radius and colour,
//! the CIE calibration, the composite against a direct evaluation of the same kernel, and brightness.

// Loops over channels index several per-channel arrays together.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{clear_pupil, optics_sim};
use eyeglare::Config;
use eyeglare::config::Brightness;
use eyeglare::glare::composite::{Composite, SourceFrame};
use eyeglare::psf::airy::{airy, airy_beyond, airy_density, bessel_j0, bessel_j1};
use eyeglare::psf::scatterers::{Scatterer, channel_weights};
use eyeglare::psf::wide::WideModel;
use eyeglare::psf::{Optics, WidePsf};
use eyeglare::util::image::HdrImage;

/// Jₙ(x) = (1/π) ∫₀^π cos(nτ − x sin τ) dτ, by Simpson's rule on 4000 intervals.
fn bessel_integral(n: f64, x: f64) -> f64 {
    let m = 4000;
    let h = std::f64::consts::PI / m as f64;
    let f = |t: f64| (n * t - x * t.sin()).cos();
    let mut s = f(0.0) + f(std::f64::consts::PI);
    for k in 1..m {
        s += if k % 2 == 1 { 4.0 } else { 2.0 } * f(k as f64 * h);
    }
    s * h / 3.0 / std::f64::consts::PI
}

#[test]
fn bessel_functions_match_their_integral_representation() {
    for i in 0..400 {
        let x = 0.05 * i as f64 * (1.0 + 0.01 * i as f64);
        let (j0, j1) = (bessel_integral(0.0, x), bessel_integral(1.0, x));
        assert!(
            (bessel_j0(x) - j0).abs() < 2e-7,
            "J0({x}) {} vs {j0}",
            bessel_j0(x)
        );
        assert!(
            (bessel_j1(x) - j1).abs() < 2e-7,
            "J1({x}) {} vs {j1}",
            bessel_j1(x)
        );
    }
    // The Airy pattern's first zero at x = 3.8317 and the encircled energy's limits.
    assert!(airy(3.8317).abs() < 1e-8 && (airy(0.0) - 1.0).abs() < 1e-12);
    assert!((airy_beyond(0.0) - 1.0).abs() < 1e-7 && airy_beyond(300.0) < 0.003);
}

fn model(config: &Config) -> WideModel {
    let sim = optics_sim(config, false);
    sim.world.resource::<WidePsf>().model.clone().unwrap()
}

#[test]
fn a_discs_pattern_beyond_the_window_is_its_airy_pattern_with_its_energy() {
    // One 9 µm disc of transmittance 0.2 in a pupil of 7 mm² open area, alone (no halo, no pupil rim: the
    // rim is added when the pupil radius is > 0, so pass 0). It diffracts 1 − e^(−σ) of the light,
    // σ = (1 − t)² π a² / A (the module's shadowing; ≈ σ for one disc).
    let mut config = clear_pupil(3.0, 256, 10.0);
    config.lens.halo_efficiency = 0.0;
    let m = model(&config);
    let sim = optics_sim(&config, false);
    let optics = sim.world.resource::<Optics>();
    let weights = channel_weights(&optics.samples, optics.xyz_to_rgb);
    let disc = Scatterer::disc(0.009, 0.2);
    let eps = -(-disc.scatter_mm2 / 7.0).exp_m1();
    let mut d = vec![0.0; m.axis.n];
    for c in [0usize, 2, 3] {
        m.structures(c, &[disc], 0.0, 7.0, true, &mut d);
        // Against the per-wavelength formula, summed with the channel's weights.
        for theta in [0.3, 1.0, 2.0, 2.5, 4.0, 8.0, 20.0] {
            let oracle: f64 = optics
                .samples
                .iter()
                .zip(&weights[c])
                .map(|(s, w)| w * airy_density(eps, 0.009, s.nm, theta))
                .sum();
            let fast = m.axis.interpolate(&d, theta);
            let tol = 0.01 * oracle.abs() + 1e-9 * eps;
            assert!(
                (fast - oracle).abs() <= tol,
                "channel {c}, {theta}°: {fast:.6e} against {oracle:.6e}"
            );
        }
        // Its energy over the forward hemisphere: ε (1 − J0(ka)² − J1(ka)²), per wavelength.
        let expected: f64 = optics
            .samples
            .iter()
            .zip(&weights[c])
            .map(|(s, w)| {
                let x = std::f64::consts::TAU / (s.nm * 1e-6) * 0.009;
                w * eps * (1.0 - airy_beyond(x))
            })
            .sum();
        let energy = m.integrate(&d);
        assert!(
            (energy - expected).abs() < 2e-3 * expected,
            "channel {c}: energy {energy:.6e} against {expected:.6e}"
        );
    }
}

#[test]
fn the_halo_is_a_ring_at_simpsons_radius_red_outside_blue() {
    let config = Config::default();
    let m = model(&config);
    let mut profile = vec![0.0; m.axis.n];
    let mut peaks = Vec::new();
    for c in [0usize, 2] {
        // The halo alone: no scatterers, a 6 mm pupil (whose rim pattern is negligible at 2–6°).
        m.structures(c, &[], 3.0, 28.27, true, &mut profile);
        let (j, _) = (0..m.axis.n)
            .filter(|&j| (2.0..7.0).contains(&m.axis.value(j)))
            .map(|j| (j, profile[j]))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        peaks.push(m.axis.value(j));
    }
    let (red, blue) = (peaks[0], peaks[1]);
    // Simpson 1953: the red ring at about 4°; ± 15 %.
    assert!((red - 4.0).abs() <= 0.6, "red ring at {red:.2}°");
    assert!(
        red > blue * 1.1,
        "red {red:.2}° is not outside blue {blue:.2}°"
    );
}

#[test]
fn the_halo_keeps_its_light_on_a_grid_whose_window_reaches_it() {
    // The near field never draws the fibres' fine grating, so the halo must not be tapered with the
    // structures: on a 4096² grid over 10 mm the taper runs over 3.5–4.5°, across the ring.
    let config = Config::default();
    let coarse = model(&config);
    let sim = optics_sim(&config, false);
    let optics = sim.world.resource::<Optics>();
    let fine = WideModel::new(
        4096,
        10.0,
        config.optics.reference_nm,
        &optics.samples,
        optics.xyz_to_rgb,
        coarse.halo,
        coarse.gsf,
    );
    assert!(
        fine.taper_deg.0 < 4.0 && fine.taper_deg.1 > 4.0,
        "taper {:?}° does not cross the ring",
        fine.taper_deg
    );
    let no_fill = eyeglare::psf::wide::Fill {
        density: vec![0.0; coarse.axis.n],
        energy: 0.0,
    };
    let mut frame = eyeglare::psf::wide::WideFrame::default();
    fine.frame(&[], 3.0, 28.27, &no_fill, &mut frame);
    for c in [0usize, 1, 2] {
        let mut halo = vec![0.0; fine.axis.n];
        fine.add_halo(c, 3.0, &mut halo);
        let ring_light = fine.integrate(&halo);
        // The ring carries η·f of the light (f = 1 − 0.6²/3² of the 6 mm pupil over the fibres).
        let expected = coarse.halo.efficiency * (1.0 - 0.36 / 9.0);
        assert!(
            (ring_light - expected).abs() < 0.01 * expected,
            "channel {c}: ring light {ring_light:.4e}, expected {expected:.4e}"
        );
        // The frame's wide part holds the whole ring at every angle, inside the taper too.
        for (j, (&w, &h)) in frame.density[c].iter().zip(&halo).enumerate() {
            assert!(
                w >= h - 1e-12 * h.abs(),
                "channel {c}, {:.2}°: wide part {w:.4e} below the ring's {h:.4e}",
                fine.axis.value(j)
            );
        }
    }
}

#[test]
fn the_default_eye_matches_cie_180_at_25_and_70_years() {
    for age in [25.0, 70.0] {
        let mut config = Config::default();
        config.eye.age_years = age;
        let cal = eyeglare::app::scatter::calibrate(&config, 2.0).unwrap();
        for (theta, factor) in [
            (0.3, 1.5),
            (0.5, 1.5),
            (1.0, 1.3),
            (2.0, 1.3),
            (5.0, 1.3),
            (10.0, 1.3),
            (20.0, 1.3),
            (30.0, 1.3),
        ] {
            let ratio = cal.at(theta) / cal.axis.interpolate(&cal.cie, theta);
            assert!(
                ratio <= factor && ratio >= 1.0 / factor,
                "age {age}, {theta}°: composite / CIE = {ratio:.3}"
            );
        }
        // The particles' own diffraction carries most of the light where the corona's needles are (the
        // fill the rest): at 25 years at least 70 % at 1° and 2°.
        if age == 25.0 {
            for theta in [1.0, 2.0] {
                let fill = cal.fill_share(theta);
                assert!(
                    fill <= 0.3,
                    "age {age}, {theta}°: the CIE fill is {fill:.3} of it"
                );
            }
        }
        for theta in [1.0, 3.0, 10.0] {
            let (e, g) = (cal.energy_beyond(theta), cal.cie_beyond(theta));
            assert!(
                (e - g).abs() <= 0.1 * g,
                "age {age}: energy beyond {theta}° {e:.4} against CIE {g:.4}"
            );
        }
    }
}

#[test]
fn the_composite_falls_through_the_fills_onset_without_a_step() {
    // The CIE fill is whole from 0.1° and ramps in over the e-fold below. The default eye's composite
    // (luminance, mean of 0.5 s), averaged over bins ±0.1 wide in ln θ (past the near field's Airy
    // rings), falls from bin to bin between 0.03° and 0.3°: no bin holds more than 3 % above the one
    // before. A fill that started with a step at 0.1° made the bin across it 2.1 × the one before.
    let config = Config::default();
    let cal = eyeglare::app::scatter::calibrate(&config, 0.5).unwrap();
    let bin = |centre: f64| -> f64 {
        (0..=20)
            .map(|i| cal.at(centre * (0.01 * (i as f64 - 10.0)).exp()))
            .sum::<f64>()
            / 21.0
    };
    let mut previous = bin(0.03);
    let mut theta = 0.03;
    while theta < 0.3 {
        theta *= 0.1f64.exp();
        let level = bin(theta);
        assert!(
            level <= 1.03 * previous,
            "composite at {theta:.4}° {level:.4e} sr⁻¹ against {previous:.4e} one bin below"
        );
        previous = level;
    }
    // And the fill's onset itself: 0 up to 0.1°/e, 1 from 0.1°, continuous and rising between.
    use eyeglare::psf::wide::{FILL_FROM_DEG, FILL_ONSET_DEG, fill_onset};
    assert_eq!(fill_onset(FILL_ONSET_DEG), 0.0);
    assert_eq!(fill_onset(FILL_FROM_DEG), 1.0);
    assert!(fill_onset(FILL_ONSET_DEG * (1.0 + 1e-9)) < 1e-9);
    assert!(fill_onset(FILL_FROM_DEG * (1.0 - 1e-9)) > 1.0 - 1e-9);
    let mut last = 0.0;
    for i in 1..100 {
        let s = fill_onset(FILL_ONSET_DEG * (i as f64 / 100.0).exp());
        assert!(s > last, "the onset falls at step {i}");
        last = s;
    }
}

/// A small default eye composited over a `w` × `h` frame at `vfov` with one source of `power` in the
/// middle; returns the world after `frames` frames.
fn composite_world(
    config: &Config,
    w: usize,
    h: usize,
    vfov: f64,
    frames: usize,
) -> eyeglare::Simulation {
    let mut sim = eyeglare::Simulation::new(config);
    eyeglare::psf::insert_optics(&mut sim.world, config, false).unwrap();
    let mut image = HdrImage::new(w, h);
    image.rgb[(h / 2) * w + w / 2] = [1e6, 1e6, 1e6];
    sim.world.insert_resource(SourceFrame { image, margin: 0 });
    let composite = Composite::for_world(&mut sim.world, w, h, vfov, &config.glare, false);
    sim.world.insert_resource(composite);
    for _ in 0..frames {
        sim.step();
    }
    sim
}

/// [`composite_world`] for the default eye on a `grid`² aperture with `glare.brightness =
/// "normalised"` (the frame's light is the kernel's, whatever the lids let in).
fn normalised_composite(
    grid: u32,
    w: usize,
    h: usize,
    vfov: f64,
    frames: usize,
) -> eyeglare::Simulation {
    let mut config = Config::default();
    config.aperture.grid = grid;
    config.glare.brightness = Brightness::Normalised;
    composite_world(&config, w, h, vfov, frames)
}

#[test]
fn the_composite_equals_a_direct_evaluation_of_its_kernel() {
    // The oracle: the same composite kernel evaluated at full resolution, pixel by pixel (the near
    // kernel as the stage made it, plus W(θ)·Ω integrated over each pixel on 6 × 6 points, 120 × 120 at
    // the centre), placed at
    // the source. The pyramid must give the same light within the frame to 1e-3 and the same ring
    // profile within 15 % wherever the wide part dominates.
    let (w, h, vfov) = (480usize, 320usize, 60.0);
    let sim = normalised_composite(256, w, h, vfov, 2);
    let composite = sim.world.resource::<Composite>();
    let wide = sim.world.resource::<WidePsf>();
    let model = wide.model.as_ref().unwrap();
    let (cx, cy) = (w / 2, h / 2);
    let tan_px = composite.image_deg_per_px.to_radians().tan();
    let k = 2 * composite.r + 1;
    for c in 0..3 {
        let mut oracle = vec![0f64; w * h];
        for y in 0..h {
            for x in 0..w {
                let mut v = 0.0;
                let near_centre = x.abs_diff(cx) < 3 && y.abs_diff(cy) < 3;
                let s = if near_centre { 120 } else { 6 };
                for a in 0..s {
                    for b in 0..s {
                        let dx = x as f64 - cx as f64 + (b as f64 + 0.5) / s as f64 - 0.5;
                        let dy = y as f64 - cy as f64 + (a as f64 + 0.5) / s as f64 - 0.5;
                        let t = ((dx * dx + dy * dy).sqrt() * tan_px).atan();
                        let omega = (tan_px / s as f64).powi(2) * t.cos().powi(3);
                        v += model
                            .axis
                            .interpolate(&wide.frame.density[c], t.to_degrees())
                            * omega;
                    }
                }
                let (kx, ky) = (
                    x as isize - cx as isize + composite.r as isize,
                    y as isize - cy as isize + composite.r as isize,
                );
                if kx >= 0 && ky >= 0 && (kx as usize) < k && (ky as usize) < k {
                    v += f64::from(composite.kernels[c][ky as usize * k + kx as usize]);
                }
                oracle[y * w + x] = v * 1e6;
            }
        }
        let out: Vec<f64> = composite
            .output
            .rgb
            .iter()
            .map(|p| f64::from(p[c]))
            .collect();
        let (so, sf): (f64, f64) = (oracle.iter().sum(), out.iter().sum());
        assert!(
            (so - sf).abs() <= 1e-3 * so,
            "channel {c}: pyramid {sf:.6e} against direct {so:.6e}"
        );
        // Ring means from 3° out.
        for r_deg in [3.0f64, 6.0, 12.0, 20.0] {
            let r = r_deg.to_radians().tan() / tan_px;
            let ring = |img: &[f64]| {
                let mut sum = 0.0;
                for i in 0..360 {
                    let a = (i as f64).to_radians();
                    let (x, y) = (cx as f64 + r * a.cos(), cy as f64 + r * a.sin());
                    sum += img[y.round() as usize * w + x.round() as usize];
                }
                sum / 360.0
            };
            let (ro, rf) = (ring(&oracle), ring(&out));
            assert!(
                (rf - ro).abs() <= 0.15 * ro,
                "channel {c}, {r_deg}°: pyramid {rf:.4e} against direct {ro:.4e}"
            );
        }
    }
}

/// Ring means of the composite's output around the source at the frame's centre (one of 10⁶ in a
/// single pixel, from [`composite_world`]) against the direct evaluation of the same kernel: the near
/// kernel as the stage made it plus W(θ)·Ω over each pixel (6 × 6 points), on 720 points of each ring
/// of `radii_deg`; each within `tolerance` (relative).
fn assert_rings_match_the_direct_kernel(
    sim: &eyeglare::Simulation,
    w: usize,
    h: usize,
    radii_deg: &[f64],
    tolerance: f64,
) {
    let composite = sim.world.resource::<Composite>();
    let wide = sim.world.resource::<WidePsf>();
    let model = wide.model.as_ref().unwrap();
    let (cx, cy) = (w / 2, h / 2);
    let (r, k) = (composite.r, 2 * composite.r + 1);
    let tan_px = composite.image_deg_per_px.to_radians().tan();
    let direct_at = |c: usize, x: usize, y: usize| {
        let s = 6;
        let mut v = 0.0;
        for a in 0..s {
            for b in 0..s {
                let dx = x as f64 - cx as f64 + (b as f64 + 0.5) / s as f64 - 0.5;
                let dy = y as f64 - cy as f64 + (a as f64 + 0.5) / s as f64 - 0.5;
                let t = ((dx * dx + dy * dy).sqrt() * tan_px).atan();
                let omega = (tan_px / s as f64).powi(2) * t.cos().powi(3);
                v += model
                    .axis
                    .interpolate(&wide.frame.density[c], t.to_degrees())
                    * omega;
            }
        }
        let (kx, ky) = (x + r, y + r);
        if kx >= cx && ky >= cy && kx - cx < k && ky - cy < k {
            v += f64::from(composite.kernels[c][(ky - cy) * k + (kx - cx)]);
        }
        v * 1e6
    };
    for c in 0..3 {
        for &r_deg in radii_deg {
            let rr = r_deg.to_radians().tan() / tan_px;
            let (mut got, mut want) = (0.0, 0.0);
            for i in 0..720 {
                let a = (i as f64 * 0.5).to_radians();
                let x = (cx as f64 + rr * a.cos()).round() as usize;
                let y = (cy as f64 + rr * a.sin()).round() as usize;
                assert!(x < w && y < h, "ring {r_deg}° leaves the frame");
                got += f64::from(composite.output.rgb[y * w + x][c]);
                want += direct_at(c, x, y);
            }
            assert!(
                (got - want).abs() <= tolerance * want,
                "channel {c}, {r_deg}°: ring mean {:.4e} against the direct {:.4e} ({:+.1} %)",
                got / 720.0,
                want / 720.0,
                100.0 * (got / want - 1.0)
            );
        }
    }
}

#[test]
fn the_wide_part_hands_over_between_its_levels_without_a_dip() {
    // A narrow field makes the levels coarse (level 1 six image pixels a side, level 2 24, 0.98°):
    // the inner part's ramp into level 2 must still come out smooth. Ring means from 5° (beyond the
    // halo, which level 1's 0.25° pixels smear) to 13.5° (through the ramp) are held to 3 % of the
    // direct evaluation of W(θ)·Ω over each pixel (the near kernel is nothing there).
    let (w, h, vfov) = (800usize, 800usize, 32.0);
    let sim = normalised_composite(256, w, h, vfov, 1);
    let composite = sim.world.resource::<Composite>();
    let levels = &composite.wide.as_ref().unwrap().levels;
    let factor = levels[levels.len() - 2].factor;
    assert!(
        factor >= 6,
        "level 1's factor {factor}: the test needs coarse levels"
    );
    assert_rings_match_the_direct_kernel(&sim, w, h, &[5.0, 6.0, 7.0, 8.0, 10.0, 12.0, 13.5], 0.03);
}

#[test]
fn the_core_hands_over_to_level_1_without_a_dip() {
    // Where the core ramps out (from the near field's taper's end, 0.53°, to 0.9 of its square) into
    // the middle level, and the middle level into level 1 (0.3°), the levels must still give the whole
    // kernel: ring means from 0.4° to 1.6° are held to the direct evaluation (the near kernel as the
    // stage made it, plus W(θ)·Ω over each pixel on 6 × 6 points), in both of `core_plan`'s cases: to
    // 2 % where the core is the near kernel, 5 % where it reaches 1.35°.
    // At 9° on 600 lines the near kernel's square (57 pixels, 0.86°) holds the core's ramp over six
    // pixels of a middle level of two image pixels (0.03°), so the core is the near kernel; at 15°
    // (0.025° a pixel) it does not, and the core reaches 1.35° with a middle level of 0.15°. With the
    // core handing over straight to level 1 at 0.5°–0.76° (before 2026-12-22) the 9° frame failed at
    // +11 % at 0.5° and −33 % at 0.7°; with the 1.35° core but no middle level at −5.1 % at 0.8°.
    // Measured, worst ring of R, G, B: 9° −1.0 % at 0.7° (−4.2 % at 1.0° with the 1.35° core that
    // it had before the near square took it, −4.8 % at 0.7° with a four-pixel ramp); 15° −3.9 % at
    // 1.0°.
    let radii = [0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.2, 1.4, 1.6];
    for (vfov, core_is_near, tolerance) in [(9.0, true, 0.02), (15.0, false, 0.05)] {
        let (w, h) = (600usize, 600usize);
        let sim = normalised_composite(512, w, h, vfov, 1);
        let composite = sim.world.resource::<Composite>();
        let r_near = eyeglare::glare::convolve::kernel_radius(512, composite.q);
        assert_eq!(
            composite.r == r_near,
            core_is_near,
            "{vfov}°: core {} against the near kernel's {r_near}",
            composite.r
        );
        assert_rings_match_the_direct_kernel(&sim, w, h, &radii, tolerance);
    }
}

#[test]
fn the_wide_parts_core_is_as_sharp_as_the_image() {
    // Within the full kernel's square the wide part (the steep CIE fill, ramping in from 0.037°) is
    // carried at the image's resolution, not on a coarse level: pixel by pixel, the frame minus the
    // near kernel placed at the source equals W(θ)·Ω integrated over each pixel (24 × 24 points,
    // 120 × 120 at the centre), within 2 %, out to where the core's ramp begins (the end of the near
    // field's taper) less the finest level's spread. A coarse level (the middle one is 2 pixels a
    // side here, level 1 4) would smear this θ⁻³ core over its blocks by tens of percent.
    let (w, h, vfov) = (320usize, 240usize, 15.0);
    let sim = normalised_composite(512, w, h, vfov, 1);
    let composite = sim.world.resource::<Composite>();
    let wide = sim.world.resource::<WidePsf>();
    let model = wide.model.as_ref().unwrap();
    let factor = composite.wide.as_ref().unwrap().levels[0].factor;
    let (r, k) = (composite.r, 2 * composite.r + 1);
    let tan_px = composite.image_deg_per_px.to_radians().tan();
    let reach = model.taper_deg.1.to_radians().tan() / tan_px - factor as f64;
    assert!(
        factor >= 2 && reach >= 3.0,
        "finest level's factor {factor}, core radius {r}: the test needs a sharp core of several pixels"
    );
    let (cx, cy) = (w / 2, h / 2);
    let mut checked = 0;
    for c in 0..3 {
        // (dx, dy, W·Ω over the pixel, the frame's wide part there)
        let mut pixels = Vec::new();
        for y in cy - r..=cy + r {
            for x in cx - r..=cx + r {
                let (dx, dy) = (x as f64 - cx as f64, y as f64 - cy as f64);
                if (dx * dx + dy * dy).sqrt() > reach {
                    continue;
                }
                let s = if dx.abs() < 2.0 && dy.abs() < 2.0 {
                    120
                } else {
                    24
                };
                let mut oracle = 0.0;
                for a in 0..s {
                    for b in 0..s {
                        let sx = dx + (b as f64 + 0.5) / s as f64 - 0.5;
                        let sy = dy + (a as f64 + 0.5) / s as f64 - 0.5;
                        let t = ((sx * sx + sy * sy).sqrt() * tan_px).atan();
                        let omega = (tan_px / s as f64).powi(2) * t.cos().powi(3);
                        oracle += model
                            .axis
                            .interpolate(&wide.frame.density[c], t.to_degrees())
                            * omega;
                    }
                }
                let (kx, ky) = (x + r - cx, y + r - cy);
                let near = f64::from(composite.kernels[c][ky * k + kx]);
                let got = f64::from(composite.output.rgb[y * w + x][c]) / 1e6 - near;
                pixels.push((dx, dy, oracle, got));
            }
        }
        // Pixels inside 0.037° (where the CIE fill starts to ramp in) hold almost nothing of the wide
        // part: they are held to 0.1 % of the brightest.
        let peak = pixels.iter().map(|p| p.2).fold(0.0, f64::max);
        assert!(peak > 0.0, "channel {c}: no wide part in the core");
        for (dx, dy, oracle, got) in pixels {
            assert!(
                (got - oracle).abs() <= 0.02 * oracle + 1e-3 * peak,
                "channel {c}, pixel ({dx}, {dy}) from the source: wide part {got:.5e}, \
                 W·Ω over the pixel {oracle:.5e} (peak {peak:.5e})"
            );
            checked += 1;
        }
    }
    assert!(checked >= 3 * 25, "only {checked} pixels checked");
}

#[test]
fn retinal_brightness_follows_the_lids_and_a_blink_fades() {
    let base = |upper: f64| {
        let mut c = Config::default();
        c.aperture.grid = 128;
        c.pupil.diameter_mm = Some(6.0);
        c.lids.blink_rate_per_min = 0.0;
        c.lids.squint_rate_per_min = 0.0;
        c.lids.open_upper_mm = upper;
        c
    };
    let mean = |sim: &eyeglare::Simulation| {
        let c = sim.world.resource::<Composite>();
        let s: f64 = c.output.rgb.iter().map(|p| f64::from(p[1])).sum();
        (
            s / c.output.rgb.len() as f64,
            c.gain,
            sim.world.resource::<eyeglare::psf::Psf>().transmitted_mm2,
        )
    };
    // A flat field, so that nothing leaves the frame.
    let flat = |config: &Config| {
        let mut sim = eyeglare::Simulation::new(config);
        eyeglare::psf::insert_optics(&mut sim.world, config, false).unwrap();
        let mut image = HdrImage::new(96, 64);
        image.rgb.iter_mut().for_each(|p| *p = [10.0; 3]);
        sim.world.insert_resource(SourceFrame { image, margin: 0 });
        let composite = Composite::for_world(&mut sim.world, 96, 64, 20.0, &config.glare, false);
        sim.world.insert_resource(composite);
        sim.step();
        sim
    };
    let (open_mean, open_gain, open_t) = mean(&flat(&base(4.6)));
    let (squint_mean, squint_gain, squint_t) = mean(&flat(&base(1.0)));
    // Open: the gain is the open pupil's area over the adapted one's, 1 here (fixed pupil, lids above it).
    assert!((open_gain - 1.0).abs() < 1e-12, "open gain {open_gain}");
    assert!(
        squint_t < 0.8 * open_t,
        "the squint covers {squint_t} of {open_t} mm²"
    );
    let ratio = squint_mean / open_mean;
    assert!(
        (ratio - squint_gain / open_gain).abs() < 0.02 * ratio,
        "the squint dims the image by {ratio:.4}, the light by {:.4}",
        squint_gain / open_gain
    );
    // Normalised: the squint no longer dims it.
    let mut n_open = base(4.6);
    n_open.glare.brightness = Brightness::Normalised;
    let mut n_squint = base(1.0);
    n_squint.glare.brightness = Brightness::Normalised;
    let (a, _, _) = mean(&flat(&n_open));
    let (b, _, _) = mean(&flat(&n_squint));
    assert!((a - b).abs() < 0.02 * a, "normalised: {a} against {b}");
    // A blink fades out and back: frequent blinks at 100 fps, the gain passes between 0.05 and 0.95.
    let mut blink = base(4.6);
    blink.lids.blink_rate_per_min = 120.0;
    blink.run.fps = 100.0;
    let mut sim = eyeglare::Simulation::new(&blink);
    eyeglare::psf::insert_optics(&mut sim.world, &blink, false).unwrap();
    let mut image = HdrImage::new(32, 24);
    image.rgb.iter_mut().for_each(|p| *p = [10.0; 3]);
    sim.world.insert_resource(SourceFrame { image, margin: 0 });
    let composite = Composite::for_world(&mut sim.world, 32, 24, 20.0, &blink.glare, false);
    sim.world.insert_resource(composite);
    let mut gains = Vec::new();
    for _ in 0..300 {
        sim.step();
        gains.push(sim.world.resource::<Composite>().gain);
    }
    let between = gains
        .iter()
        .filter(|&&g| g > 0.05 && g < 0.95 * open_gain)
        .count();
    let closed = gains.iter().filter(|&&g| g < 0.05 * open_gain).count();
    assert!(
        between >= 4,
        "a blink's fade has {between} intermediate frames: {gains:?}"
    );
    assert!(closed >= 1, "no frame was (nearly) closed: {gains:?}");
}

/// The frame's wide part and model, and the exported image's side and pixel size (as `eyeglare psf`
/// writes psf_wide_NNNN.exr at the default ±60°).
fn exported_wide(sim: &eyeglare::Simulation) -> (&WidePsf, &WideModel, (usize, f64)) {
    let wide = sim.world.resource::<WidePsf>();
    let model = wide
        .model
        .as_ref()
        .expect("the default eye has a wide part");
    let side = eyeglare::export::psf_series::WIDE_SIDE;
    (wide, model, (side, 60.0 / (side / 2) as f64))
}

#[test]
fn the_wide_image_map_equals_the_point_by_point_image() {
    // The map `eyeglare psf` uses for psf_wide_NNNN.exr against the image evaluated point by point, on
    // the default eye's frame 1.
    use eyeglare::psf::wide_maps::{WideImageMap, wide_image};
    let sim = optics_sim(&Config::default(), false);
    let (wide, model, (side, dpp)) = exported_wide(&sim);
    let oracle = wide_image(&wide.frame, &model.axis, side, dpp);
    let fast = WideImageMap::new(&model.axis, side, dpp).apply(&wide.frame);
    let mut worst = 0.0f64;
    for c in 0..3 {
        let total: f64 = oracle[c].iter().map(|&v| f64::from(v)).sum();
        assert!(total > 0.01, "channel {c} holds the wide light ({total})");
        for (a, b) in oracle[c].iter().zip(&fast[c]) {
            let scale = f64::from(a.abs().max(1e-30));
            worst = worst.max(f64::from((a - b).abs()) / scale);
        }
    }
    assert!(worst < 1e-5, "largest relative difference {worst:e}");
}

#[test]
fn the_wide_image_holds_the_profiles_light_over_its_square() {
    // The exported image (257² azimuthal-equidistant pixels over ±60°) against a 1-D quadrature of the
    // same profile: ∫ W(θ) 2π sin θ q(θ) dθ, with q(θ) the share of the ring at θ inside the square
    // |x|, |y| ≤ h (1 up to h, then 1 − (4/π) arccos(h/θ) up to h√2). Before the pixels near the axis were
    // sampled finely enough, the image held 0.37 % too much light.
    use eyeglare::psf::wide_maps::WideImageMap;
    let sim = optics_sim(&Config::default(), false);
    let (wide, model, (side, dpp)) = exported_wide(&sim);
    let image = WideImageMap::new(&model.axis, side, dpp).apply(&wide.frame);
    let h = (side as f64 / 2.0) * dpp;
    let inside = |t: f64| {
        if t <= h {
            1.0
        } else if t >= h * std::f64::consts::SQRT_2 {
            0.0
        } else {
            1.0 - (4.0 / std::f64::consts::PI) * (h / t).acos()
        }
    };
    for c in 0..3 {
        let density = &wide.frame.density[c];
        // Log steps from 10⁻⁴° (the profile is 0 below its axis) to the square's corner.
        let steps = 400_000;
        let (lo, hi) = (1e-4f64.ln(), (h * std::f64::consts::SQRT_2).ln());
        let mut expected = 0.0;
        for k in 0..steps {
            let t = (lo + (k as f64 + 0.5) / steps as f64 * (hi - lo)).exp();
            let dt = t * (hi - lo) / steps as f64;
            let solid = std::f64::consts::TAU * t.to_radians().sin() * dt.to_radians();
            expected += model.axis.interpolate(density, t) * solid * inside(t);
        }
        let got: f64 = image[c].iter().map(|&v| f64::from(v)).sum();
        let error = got / expected - 1.0;
        eprintln!("channel {c}: image {got:.6}, quadrature {expected:.6}, {error:+.2e}");
        assert!(error.abs() < 5e-4, "channel {c}: {got} against {expected}");
    }
}

/// The composite's relative azimuthal modulation (standard deviation over mean) of the luminance on the
/// ring at `theta_deg` after one frame of `config`: the near field's ring samples, binned 3 × 3 (about a
/// frame pixel of 0.01° at this grid), weighted by the near field's share, over the composite's mean there.
fn ring_modulation(config: &Config, theta_deg: f64) -> f64 {
    let sim = optics_sim(config, false);
    let psf = sim.world.resource::<eyeglare::psf::Psf>();
    let wide = sim.world.resource::<WidePsf>();
    let model = wide.model.as_ref().unwrap();
    let xyz_to_rgb = sim.world.resource::<Optics>().xyz_to_rgb;
    let luminance = eyeglare::psf::luminance_plane(&psf.rgb, xyz_to_rgb);
    let near =
        eyeglare::psf::radial::tapered(&luminance, psf.n, psf.degrees_per_pixel, model.taper_deg);
    let (n, c) = (psf.n, (psf.n / 2) as f64);
    let bin = |r: usize, k: usize| -> f64 {
        let mut s = 0.0;
        for dr in 0..3 {
            for dk in 0..3 {
                s += f64::from(near[(r + dr - 1) * n + k + dk - 1]);
            }
        }
        s / 9.0
    };
    let radius = theta_deg / psf.degrees_per_pixel;
    let ring: Vec<f64> = (0..720)
        .map(|i| {
            let phi = std::f64::consts::TAU * (i as f64 + 0.5) / 720.0;
            bin(
                (c + radius * phi.sin()).round() as usize,
                (c + radius * phi.cos()).round() as usize,
            )
        })
        .collect();
    let mean = ring.iter().sum::<f64>() / ring.len() as f64;
    let sd = (ring.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / ring.len() as f64).sqrt();
    // Densities per sr: the near field's samples, and the wide part (fill and structures) there.
    let pixel_sr = psf.degrees_per_pixel.to_radians().powi(2);
    let w = wide.frame.near_weight(3);
    let wide_sr = model.axis.interpolate(&wide.frame.density[3], theta_deg);
    w * sd / pixel_sr / (w * mean / pixel_sr + wide_sr)
}

#[test]
fn the_corona_needles_modulate_the_veil_where_the_particles_carry_it() {
    // A 6 mm pupil on a grid of 4.9 µm samples (1024 over 5 mm would not hold it: 1024 over 7 mm, 6.8 µm,
    // near field to ±2.4°), in focus. The particles' interference makes the veil at 1° a pattern of
    // needles, which needs them to carry the light: with a fifth of the particles (the fill then carries
    // most of it) the modulation falls to less than half.
    let mut config = Config::default();
    config.pupil.diameter_mm = Some(6.0);
    config.aperture.grid = 1024;
    config.aperture.width_mm = 7.0;
    config.lids.enabled = false;
    config.optics.lca = false;
    let full = ring_modulation(&config, 1.0);
    let mut sparse = config.clone();
    sparse.cornea.particles /= 5;
    sparse.lens.particles /= 5;
    sparse.vitreous.particles /= 5;
    sparse.retina.particles /= 5;
    let few = ring_modulation(&sparse, 1.0);
    eprintln!("modulation at 1°: {full:.4} (all particles), {few:.4} (a fifth)");
    assert!(full >= 0.04, "the veil at 1° is modulated by {full:.3}");
    assert!(
        few < 0.5 * full,
        "a fifth of the particles: {few:.3} against {full:.3}"
    );
}

#[test]
fn the_near_field_carries_the_particles_light_as_the_wide_model_does() {
    // Inside the window the grid's FFT of the multiplied screen carries the particles' diffraction; the
    // wide model's D (Airy patterns with the overlaps' shadowing, 1 − e^(−σ) in all) must agree with it,
    // or the composite steps where the taper hands over. Without the shadowing the near field was
    // 0.6–0.7 of D at 0.2°–0.4°. Beyond 0.35° the rasteriser's area sampling (sinc² in power) lowers
    // the FFT, so the check stops at 0.3°. Monochromatic, no lids, no chromatic aberration.
    let mut config = Config::default();
    config.lids.enabled = false;
    config.optics.lca = false;
    let sim = optics_sim(&config, true);
    let psf = sim.world.resource::<eyeglare::psf::Psf>();
    let wide = sim.world.resource::<WidePsf>();
    let model = wide.model.as_ref().unwrap();
    let total: f64 = psf.mono.iter().map(|&v| f64::from(v)).sum();
    let plane: Vec<f32> = psf
        .mono
        .iter()
        .map(|&v| (f64::from(v) / total) as f32)
        .collect();
    let near =
        eyeglare::psf::radial::azimuthal_density(&plane, psf.n, psf.degrees_per_pixel, &model.axis);
    let radius = 0.5
        * sim
            .world
            .resource::<eyeglare::eye::resources::FrameState>()
            .pupil_mm;
    let mut d = vec![0.0; model.axis.n];
    model.structures(3, &wide.scatterers, radius, psf.open_mm2, true, &mut d);
    for theta in [0.1, 0.15, 0.2, 0.3] {
        let ratio = model.axis.interpolate(&near, theta) / model.axis.interpolate(&d, theta);
        eprintln!("{theta}°: near field / D = {ratio:.3}");
        assert!(
            (0.85..=1.15).contains(&ratio),
            "{theta}°: near field / D = {ratio:.3}"
        );
    }
}

#[test]
fn a_row_of_the_wide_part_filled_at_once_has_the_bits_of_its_pixels() {
    // The output pass fills each row's wide part level after level (`WideRow::fill`); each pixel's sum
    // must be `WideRow::at`'s, bit for bit, on a frame with a middle level (15°) and one without (90°).
    for (vfov, w, h) in [(15.0, 300usize, 200usize), (90.0, 160, 120)] {
        let sim = normalised_composite(128, w, h, vfov, 1);
        let composite = sim.world.resource::<Composite>();
        let levels = composite.wide.as_ref().expect("a wide part");
        let m = composite.margin;
        for y in [0, h / 3, h - 1] {
            levels.with_row(y + m, |row| {
                let mut filled = vec![[0f32; 3]; w];
                row.fill(m, &mut filled);
                for (x, v) in filled.iter().enumerate() {
                    let at = row.at(x + m);
                    assert_eq!(
                        v.map(f32::to_bits),
                        at.map(f32::to_bits),
                        "{vfov}°, row {y}, column {x}"
                    );
                }
                assert!(
                    filled.iter().any(|v| v[1] > 0.0),
                    "{vfov}°: row {y} holds no light"
                );
            });
        }
    }
}
