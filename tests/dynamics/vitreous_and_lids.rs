//! The vitreous body and the lids in bare worlds.

use crate::common::{bare_world, schedule_with};
use bevy_ecs::prelude::*;
use eyeglare::config::Config;
use eyeglare::eye::components::{
    Eyelash, Eyelid, LidAction, LidSide, VitreousBody, VitreousParticle,
};
use eyeglare::eye::params::VitreousParams;
use eyeglare::eye::resources::{AdaptationInput, EyeRng, LidSchedule};
use eyeglare::schedule::Simulation;
use eyeglare::schedule::spawn::spawn_lids;
use eyeglare::systems::{attach_eyelashes, drift_vitreous, move_eyelids};
use glam::{DVec2, DVec3};

fn vitreous_world(config: &Config, fps: f64) -> (World, Entity, Entity) {
    let mut world = bare_world(fps, 0, 1.0);
    world.insert_resource(EyeRng::new(5));
    let body = world
        .spawn((
            VitreousBody {
                next_saccade_s: f64::INFINITY,
                ..Default::default()
            },
            VitreousParams {
                vitreous: config.vitreous.clone(),
                pupil_retina_mm: config.eye.pupil_retina_mm,
            },
        ))
        .id();
    let particle = world
        .spawn(VitreousParticle {
            body_mm: DVec3::new(1.0, 0.5, 2.0),
            radius_mm: 0.05,
            transmittance: 0.3,
            centre_mm: DVec2::ZERO,
            projected_radius_mm: 0.0,
        })
        .id();
    (world, body, particle)
}

#[test]
fn no_impulses_no_motion() {
    let mut config = Config::default();
    config.vitreous.saccade_rate_hz = 0.0;
    let (mut world, body, particle) = vitreous_world(&config, 24.0);
    let mut schedule = schedule_with(drift_vitreous);
    schedule.run(&mut world);
    let first = world.get::<VitreousParticle>(particle).unwrap().centre_mm;
    for _ in 0..2400 {
        schedule.run(&mut world);
    }
    assert_eq!(
        world.get::<VitreousBody>(body).unwrap().angles_rad,
        DVec3::ZERO
    );
    assert_eq!(
        world.get::<VitreousParticle>(particle).unwrap().centre_mm,
        first
    );
    // The projection is the similar-triangles one: (x, y)·d/(d − z), z = centre depth + 2 mm.
    let d = config.eye.pupil_retina_mm;
    let z = config.vitreous.centre_depth_mm + 2.0;
    let expected = DVec2::new(1.0, 0.5) * d / (d - z);
    assert!(
        (first - expected).length() < 1e-12,
        "{first:?} vs {expected:?}"
    );
}

#[test]
fn an_impulse_decays_without_swinging_through() {
    let config = Config::default();
    let (mut world, body, particle) = vitreous_world(&config, 100.0);
    let mut schedule = schedule_with(drift_vitreous);
    schedule.run(&mut world);
    let rest = world.get::<VitreousParticle>(particle).unwrap().centre_mm;
    world
        .get_mut::<VitreousBody>(body)
        .unwrap()
        .angular_velocity_rad_s = DVec3::new(0.1, -0.05, 0.2);
    let mut tilt_x = Vec::new();
    for _ in 0..1000 {
        schedule.run(&mut world);
        tilt_x.push(world.get::<VitreousBody>(body).unwrap().angles_rad.x);
    }
    let peak = tilt_x.iter().cloned().fold(0.0, f64::max);
    assert!(peak > 1e-3, "the kick moved the body: peak {peak}");
    // Overdamped: the angle never changes sign and, past its peak, falls monotonically.
    assert!(
        tilt_x.iter().all(|&a| a >= 0.0),
        "an overdamped body does not swing through"
    );
    let peak_at = tilt_x.iter().position(|&a| a == peak).unwrap();
    assert!(
        tilt_x[peak_at..].windows(2).all(|w| w[1] <= w[0]),
        "monotone decay after the peak"
    );
    assert!(
        tilt_x[999] < 0.05 * peak,
        "after 10 s: {} of the peak",
        tilt_x[999] / peak
    );
    // The particle moved while the body was tilted, and comes back.
    let end = world.get::<VitreousParticle>(particle).unwrap().centre_mm;
    assert!((end - rest).length() < 0.05 * 1.0);
}

#[test]
fn saccades_follow_their_rate() {
    let config = Config::default();
    let mut sim = Simulation::new(&config);
    let frames = (600.0 * config.run.fps) as u64;
    sim.fast_forward_to(frames);
    let body = sim
        .world
        .query::<&VitreousBody>()
        .single(&sim.world)
        .unwrap()
        .clone();
    let expected = config.vitreous.saccade_rate_hz * 600.0;
    let got = body.saccades as f64;
    assert!(
        (got - expected).abs() < 0.1 * expected,
        "{got} saccades in 10 min, expected {expected}"
    );
}

fn lid_world(config: &Config, fps: f64) -> (World, Schedule) {
    let mut world = bare_world(fps, 0, config.adaptation.luminance_cd_m2);
    let mut rng = EyeRng::new(config.run.seed);
    spawn_lids(&mut world, config, &mut rng);
    world.insert_resource(rng);
    (world, schedule_with(move_eyelids))
}

fn upper(world: &mut World) -> Eyelid {
    world
        .query::<&Eyelid>()
        .iter(world)
        .find(|l| l.side == LidSide::Upper)
        .unwrap()
        .clone()
}

#[test]
fn blink_count_follows_the_rate_over_ten_minutes() {
    let config = Config::default();
    let fps = 100.0;
    let (mut world, mut schedule) = lid_world(&config, fps);
    for _ in 0..(600.0 * fps) as usize {
        schedule.run(&mut world);
    }
    let blinks = world.resource::<LidSchedule>().blinks as f64;
    let expected = config.lids.blink_rate_per_min * 10.0;
    assert!(
        (blinks - expected).abs() <= 0.2 * expected,
        "{blinks} blinks in 10 min, expected {expected} ± 20 %"
    );
}

#[test]
fn at_a_blinks_peak_the_upper_lid_covers_the_whole_pupil() {
    let mut config = Config::default();
    config.lids.squint_rate_per_min = 0.0;
    let fps = 1000.0;
    let (mut world, mut schedule) = lid_world(&config, fps);
    let mut peak: Option<Eyelid> = None;
    let mut durations = Vec::new();
    for _ in 0..(60.0 * fps) as usize {
        schedule.run(&mut world);
        let lid = upper(&mut world);
        if let LidAction::Blink { duration_s, .. } = lid.action {
            if durations.last() != Some(&duration_s) {
                durations.push(duration_s);
            }
            if peak.as_ref().is_none_or(|p| lid.closure > p.closure) {
                peak = Some(lid);
            }
        }
    }
    let peak = peak.expect("at least one blink in a minute");
    // The largest pupil is 9 mm: radius 4.5 mm. The closed upper lid edge lies below all of it.
    assert!(peak.closure > 0.999, "peak closure {}", peak.closure);
    assert!(
        peak.edge_mm <= -4.5,
        "upper lid edge at the peak: {} mm",
        peak.edge_mm
    );
    assert!(
        durations.iter().all(|d| (0.1..=0.4).contains(d)),
        "blink durations {durations:?}"
    );
}

#[test]
fn a_luminance_jump_makes_a_flinch_and_squints_happen() {
    let mut config = Config::default();
    config.lids.blink_rate_per_min = 0.0;
    config.lids.squint_rate_per_min = 6.0;
    let fps = 100.0;
    let (mut world, mut schedule) = lid_world(&config, fps);
    for _ in 0..100 {
        schedule.run(&mut world);
    }
    // Jump by three decades: input now 1000× the last frame's.
    world.resource_mut::<AdaptationInput>().luminance_cd_m2 = 1000.0;
    world.resource_mut::<AdaptationInput>().previous_cd_m2 = 1.0;
    schedule.run(&mut world);
    assert!(matches!(upper(&mut world).action, LidAction::Flinch { .. }));
    world.resource_mut::<AdaptationInput>().previous_cd_m2 = 1000.0;
    let mut max_closure: f64 = 0.0;
    for _ in 0..(config.lids.flinch_duration_s * fps) as usize {
        schedule.run(&mut world);
        max_closure = max_closure.max(upper(&mut world).closure);
    }
    assert!(
        (max_closure - config.lids.flinch_closure).abs() < 0.02,
        "flinch peak closure {max_closure}"
    );
    for _ in 0..(120.0 * fps) as usize {
        schedule.run(&mut world);
    }
    let s = world.resource::<LidSchedule>();
    assert_eq!(s.flinches, 1);
    assert!(s.squints >= 5, "{} squints in 2 min at 6/min", s.squints);
}

#[test]
fn lashes_move_with_their_lid() {
    let config = Config::default();
    let mut sim = Simulation::new(&config);
    sim.step();
    let lashes = |sim: &mut Simulation| -> Vec<Eyelash> {
        sim.world
            .query::<&Eyelash>()
            .iter(&sim.world)
            .cloned()
            .collect()
    };
    let before = lashes(&mut sim);
    assert_eq!(
        before.len() as u32,
        config.lashes.upper + config.lashes.lower
    );
    // Close the upper lid by hand and let the lash system follow.
    let mut q = sim.world.query::<&mut Eyelid>();
    for mut lid in q.iter_mut(&mut sim.world) {
        if lid.side == LidSide::Upper {
            lid.edge_mm -= 3.0;
        }
    }
    let mut schedule = Schedule::default();
    schedule.add_systems(attach_eyelashes);
    schedule.run(&mut sim.world);
    let after = lashes(&mut sim);
    for (b, a) in before.iter().zip(&after) {
        let dy = a.root_mm.y - b.root_mm.y;
        match a.side {
            LidSide::Upper => assert!((dy + 3.0).abs() < 1e-12, "upper lash moved {dy}"),
            LidSide::Lower => assert_eq!(dy, 0.0),
        }
        assert_eq!(a.root_mm.x, b.root_mm.x);
    }
}
