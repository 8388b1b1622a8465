//! The pupil system in a bare world: Moon & Spencer, damped adaptation, hippus statistics.

use crate::common::{bare_world, mean_sd, power_spectrum, schedule_with};
use bevy_ecs::prelude::*;
use eyeglare::config::{Config, PupilModel};
use eyeglare::dynamics::pupil::{mean_diameter_mm, moon_spencer_mm};
use eyeglare::eye::components::Pupil;
use eyeglare::eye::resources::AdaptationInput;
use eyeglare::schedule::spawn::pupil_bundle;
use eyeglare::systems::step_pupil;

fn spawn_pupil(world: &mut World, config: &Config, seed: u64) -> Entity {
    let mut config = config.clone();
    config.adaptation.luminance_cd_m2 = world.resource::<AdaptationInput>().luminance_cd_m2;
    config.run.seed = seed;
    world.spawn(pupil_bundle(&config)).id()
}

#[test]
fn moon_spencer_at_three_luminances() {
    // p = 4.9 − 3 tanh(0.4 (log10 L + 1)), evaluated by hand.
    for (l, expected) in [(0.01, 6.0398), (1.0, 3.7602), (100.0, 2.3990)] {
        let p = moon_spencer_mm(l);
        assert!(
            (p - expected).abs() < 0.01,
            "L = {l} cd/m²: {p} mm, expected {expected} mm"
        );
    }
    // The refit stays inside the physiological range and shrinks with luminance.
    let f = |l| mean_diameter_mm(PupilModel::Frisvad2019, l);
    assert!(
        f(0.001) > f(1.0) && f(1.0) > f(1000.0),
        "{} {} {}",
        f(0.001),
        f(1.0),
        f(1000.0)
    );
}

fn adaptation_after(config: &Config, from: f64, to: f64, seconds: f64) -> f64 {
    let fps = 100.0;
    let mut world = bare_world(fps, 1, from);
    let pupil = spawn_pupil(&mut world, config, 1);
    let mut schedule = schedule_with(step_pupil);
    schedule.run(&mut world); // frame 0
    world.resource_mut::<AdaptationInput>().luminance_cd_m2 = to;
    // The reflex starts one latency after the step.
    let seconds = seconds + config.adaptation.latency_s;
    for _ in 0..(seconds * fps).round() as usize {
        schedule.run(&mut world);
    }
    let adapted = world.get::<Pupil>(pupil).unwrap().adapted_log10_cd_m2;
    (adapted - from.log10()) / (to.log10() - from.log10())
}

#[test]
fn damped_adaptation_reaches_95_percent_within_three_time_constants() {
    let config = Config::default();
    let tc = config.adaptation.constrict_time_s;
    let td = config.adaptation.dilate_time_s;
    // Brighter: constriction with the short time constant.
    let at_3tau = adaptation_after(&config, 1.0, 1000.0, 3.0 * tc);
    let at_2tau = adaptation_after(&config, 1.0, 1000.0, 2.0 * tc);
    assert!(
        at_3tau >= 0.95,
        "constriction: {at_3tau:.4} of the step after 3τ"
    );
    assert!(
        at_2tau < 0.95,
        "constriction is a lag, not a jump: {at_2tau:.4} after 2τ"
    );
    // Darker: dilation with the long time constant; it is slower than constriction.
    let dil = adaptation_after(&config, 1000.0, 1.0, 3.0 * td);
    assert!(dil >= 0.95, "dilation: {dil:.4} after 3τ");
    let dil_fast = adaptation_after(&config, 1000.0, 1.0, 3.0 * tc);
    assert!(
        dil_fast < 0.5,
        "dilation after 3 constriction time constants: {dil_fast:.4}"
    );
}

#[test]
fn the_reflex_waits_one_latency_then_constricts_no_faster_than_its_bound() {
    // A dark-adapted eye (0.001 cd/m², 6.9 mm) meets a 10⁵ cd/m² field at t = 0 (after frame 0), with a
    // near-instant adaptation lag, so that only the latency and the speed bound shape the response.
    let mut config = Config::default();
    config.pupil.hippus = false;
    config.adaptation.constrict_time_s = 0.01;
    let (latency, bound) = (
        config.adaptation.latency_s,
        config.pupil.max_constriction_mm_s,
    );
    assert_eq!((latency, bound), (0.25, 5.5));
    let fps = 200.0;
    let mut world = bare_world(fps, 1, 0.001);
    let pupil = spawn_pupil(&mut world, &config, 1);
    let mut schedule = schedule_with(step_pupil);
    schedule.run(&mut world);
    let start = world.get::<Pupil>(pupil).unwrap().mean_diameter_mm;
    world.resource_mut::<AdaptationInput>().luminance_cd_m2 = 1e5;
    let mut diameters = vec![start];
    for _ in 0..300 {
        schedule.run(&mut world);
        diameters.push(world.get::<Pupil>(pupil).unwrap().mean_diameter_mm);
    }
    // Frame k is at k/fps s after the step. Nothing moves before the latency has passed.
    let first_move = diameters.iter().position(|&d| d < start).unwrap();
    let t_move = first_move as f64 / fps;
    assert!(
        (t_move - latency).abs() <= 1.0 / fps + 1e-9,
        "the pupil first moved {t_move} s after the step; latency {latency} s"
    );
    // Then at most `bound` mm/s, and at the bound while far from the target.
    let steps: Vec<f64> = diameters.windows(2).map(|w| (w[0] - w[1]) * fps).collect();
    let fastest = steps.iter().cloned().fold(0.0, f64::max);
    assert!(fastest <= bound + 1e-9, "constricted at {fastest} mm/s");
    assert!(
        fastest > 0.99 * bound,
        "never reached the bound: {fastest} mm/s"
    );
    // And it ends at the bright field's diameter.
    let end = *diameters.last().unwrap();
    let target = mean_diameter_mm(config.pupil.model, 1e5);
    assert!((end - target).abs() < 1e-6, "{end} mm against {target} mm");
    // Without latency the first frame already moves.
    config.adaptation.latency_s = 0.0;
    let mut world = bare_world(fps, 1, 0.001);
    let pupil = spawn_pupil(&mut world, &config, 1);
    let mut schedule = schedule_with(step_pupil);
    schedule.run(&mut world);
    world.resource_mut::<AdaptationInput>().luminance_cd_m2 = 1e5;
    schedule.run(&mut world);
    assert!(world.get::<Pupil>(pupil).unwrap().mean_diameter_mm < start);
}

/// Hippus statistics of a pupil adapted to give mean diameter `mean_mm`, over `seconds` at 50 fps.
fn hippus_series(mean_mm: f64, seconds: f64, seed: u64) -> Vec<f64> {
    let config = Config::default();
    let luminance = 10f64.powf(((mean_mm - 4.9) / -3.0).atanh() / 0.4 - 1.0);
    let fps = 50.0;
    let mut world = bare_world(fps, 1, luminance);
    let pupil = spawn_pupil(&mut world, &config, seed);
    let mut schedule = schedule_with(step_pupil);
    (0..(seconds * fps) as usize)
        .map(|_| {
            schedule.run(&mut world);
            world.get::<Pupil>(pupil).unwrap().diameter_mm
        })
        .collect()
}

#[test]
fn hippus_matches_the_authors_demo() {
    let series = hippus_series(6.6, 120.0, 11);
    let (mean, sd) = mean_sd(&series);
    assert!(
        (mean - 6.6).abs() < 0.05,
        "mean {mean:.4} mm, expected 6.6 ± 0.05"
    );
    assert!(
        (0.05..=0.3).contains(&sd),
        "SD {sd:.4} mm, expected 0.05..0.3 (demo: 0.11)"
    );
    let spectrum = power_spectrum(&series, 50.0, 25.0);
    let total: f64 = spectrum.iter().map(|p| p.1).sum();
    let below_1hz: f64 = spectrum.iter().filter(|p| p.0 < 1.0).map(|p| p.1).sum();
    assert!(
        below_1hz / total >= 0.8,
        "{:.3} of the power below 1 Hz",
        below_1hz / total
    );
    // Every value stays physiological.
    assert!(series.iter().all(|d| (1.5..=9.0).contains(d)));
}

#[test]
fn smaller_pupils_fluctuate_more_relative_to_their_size() {
    let (m_big, sd_big) = mean_sd(&hippus_series(6.6, 60.0, 3));
    let (m_small, sd_small) = mean_sd(&hippus_series(3.0, 60.0, 3));
    assert!(
        sd_small / m_small > sd_big / m_big,
        "relative SD: 3 mm pupil {:.4}, 6.6 mm pupil {:.4}",
        sd_small / m_small,
        sd_big / m_big
    );
}

#[test]
fn fixed_diameter_has_no_hippus_and_ignores_luminance() {
    let mut config = Config::default();
    config.pupil.diameter_mm = Some(4.0);
    let mut world = bare_world(24.0, 1, 1.0);
    let pupil = spawn_pupil(&mut world, &config, 1);
    let mut schedule = schedule_with(step_pupil);
    for frame in 0..100 {
        if frame == 50 {
            world.resource_mut::<AdaptationInput>().luminance_cd_m2 = 1e5;
        }
        schedule.run(&mut world);
        assert_eq!(world.get::<Pupil>(pupil).unwrap().diameter_mm, 4.0);
    }
}

#[test]
fn a_second_pupil_makes_the_one_pupil_systems_skip_instead_of_taking_the_first() {
    // One eye: the state records its pupil. A second pupil entity: the systems that read "the one
    // pupil" (record_state, the aperture, the camera) skip rather than use whichever comes first.
    let config = Config::default();
    let mut one = eyeglare::schedule::Simulation::new(&config);
    let recorded = one.step().pupil_mm;
    assert!((1.5..=9.0).contains(&recorded), "{recorded}");
    let mut two = eyeglare::schedule::Simulation::new(&config);
    let mut other = config.clone();
    other.pupil.diameter_mm = Some(8.5);
    two.world.spawn(pupil_bundle(&other));
    let state = two.step().clone();
    assert_ne!(state.pupil_mm, 8.5, "took the second pupil");
    assert_eq!(
        state.pupil_mm,
        eyeglare::eye::resources::FrameState::default().pupil_mm,
        "record_state ran with two pupils"
    );
}
