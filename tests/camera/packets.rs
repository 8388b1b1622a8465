//! 16-ray packets against single rays, ray generation against its scalar definition.

// Lane loops index several arrays by the lane, and `!(t > 0.0)` is the packets' own test for an inactive
// lane (NaN included), as `lanes` documents it.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use super::*;

/// A packet of random rays: `coherent` ones leave a 2 cm disc around one point in directions within a few
/// degrees (a pixel's lens samples), the others go anywhere; some lanes are inactive and some bounded.
fn random_packet(s: &mut u64, coherent: bool) -> RayPacket {
    let mut packet = RayPacket::EMPTY;
    let base = Vec3::new(lcg(s), lcg(s), lcg(s)) * 20.0 - 10.0;
    let aim = (Vec3::new(lcg(s), lcg(s), lcg(s)) - 0.5).normalize();
    for k in 0..LANES {
        let (o, d) = if coherent {
            let jitter = Vec3::new(lcg(s), lcg(s), lcg(s)) - 0.5;
            (
                base + 0.02 * jitter,
                aim + 0.05 * Vec3::new(jitter.z, jitter.x, jitter.y),
            )
        } else {
            (
                Vec3::new(lcg(s), lcg(s), lcg(s)) * 20.0 - 10.0,
                (Vec3::new(lcg(s), lcg(s), lcg(s)) - 0.5).normalize(),
            )
        };
        let t_max = match (lcg(s) * 8.0) as u32 {
            0 => -1.0,
            1 => lcg(s) * 15.0,
            _ => f32::INFINITY,
        };
        packet.set(k, &Ray { origin: o, dir: d }, t_max);
    }
    packet
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn packets_find_the_single_ray_hits_bit_for_bit(seed in 0u64..1_000_000, n in 1usize..400) {
        let tris = random_triangles(n, seed);
        let bvh = Bvh::build(tris.clone());
        let mut s = seed ^ 0x5151;
        for round in 0..40 {
            let packet = random_packet(&mut s, round % 2 == 0);
            let hits = bvh.closest_packet(&packet);
            let mut ignore = [u32::MAX; LANES];
            for (k, slot) in ignore.iter_mut().enumerate() {
                if k % 3 == 0 { *slot = hits.triangle[k]; }
            }
            let blocked = bvh.occluded_packet(&packet, &ignore);
            for k in 0..LANES {
                let t_max = packet.t_max[k];
                let ray = packet.ray(k);
                if !(t_max > 0.0) {
                    prop_assert!(hits.get(k).is_none() && !blocked[k], "inactive lane {} answered", k);
                    continue;
                }
                let single = bvh.closest(&ray, t_max, u32::MAX);
                match (hits.get(k), single) {
                    (Some(a), Some(b)) => {
                        prop_assert_eq!(a.t.to_bits(), b.t.to_bits(), "lane {}: t {} vs {}", k, a.t, b.t);
                        prop_assert!(a.triangle == b.triangle || a.t == b.t);
                        if a.triangle == b.triangle {
                            prop_assert_eq!(a.uv, b.uv);
                        }
                    }
                    (None, None) => {}
                    (a, b) => prop_assert!(false, "lane {}: packet {:?} vs single ray {:?}", k, a, b),
                }
                // And against the brute-force oracle directly.
                let slow = brute_force_closest(&tris, &ray, t_max, u32::MAX);
                prop_assert_eq!(hits.get(k).map(|h| h.t), slow.map(|h| h.t));
                prop_assert_eq!(blocked[k], bvh.occluded(&ray, t_max, ignore[k]), "lane {}", k);
            }
        }
    }
}

#[test]
fn tile_packets_carry_the_rays_of_sample_position_and_ray() {
    for (samples, aperture, model) in [
        (1, 0.0, LensModel::ThinLens),
        (5, 30.0, LensModel::ThinLens),
        (16, 30.0, LensModel::Lecture),
    ] {
        let mut config = camera(11, aperture, samples, model);
        config.height = 6;
        let view = CameraView::at(&config, 0.0, None, None);
        let mut seen = vec![0u32; 11 * 6];
        for (x0, y0) in [(0, 0), (4, 0), (8, 4)] {
            let (tw, th) = (4.min(11 - x0), 4.min(6 - y0));
            let mut next = vec![0u32; tw * th];
            eyeglare::camera::samples::tile_packets(
                &view,
                7,
                2,
                [x0, y0, tw, th],
                |packet, lanes, owners| {
                    for k in 0..LANES {
                        if k >= lanes {
                            assert!(
                                !(packet.t_max[k] > 0.0),
                                "lane {k} beyond {lanes} is active"
                            );
                            continue;
                        }
                        let p = owners[k];
                        let (x, y) = (x0 + p % tw, y0 + p / tw);
                        let s = next[p];
                        next[p] += 1;
                        let (px, py, lens) = sample_position(7, 2, 11, (x, y), s, samples);
                        let ray = view.ray(px, py, lens);
                        assert_eq!(packet.ray(k), ray, "pixel ({x}, {y}) sample {s}");
                        seen[y * 11 + x] += 1;
                    }
                },
            );
            assert!(next.iter().all(|&n| n == samples));
        }
        assert_eq!(seen.iter().filter(|&&n| n == samples).count(), 16 + 16 + 6);
    }
}

#[test]
fn the_concentric_disc_keeps_within_1e6_of_its_trigonometric_form() {
    let mut worst = 0f64;
    for i in 0..=200 {
        let x = (i as f64 / 100.0 - 1.0) * std::f64::consts::FRAC_PI_4;
        let (s, c) = eyeglare::camera::view::sin_cos_quarter(x as f32);
        worst = worst
            .max((f64::from(s) - x.sin()).abs())
            .max((f64::from(c) - x.cos()).abs());
    }
    assert!(worst < 1e-7, "sin/cos error {worst:e}");
    let mut s = 3u64;
    for _ in 0..20000 {
        let (u, v) = (lcg(&mut s), lcg(&mut s));
        let (a, b) = (2.0 * f64::from(u) - 1.0, 2.0 * f64::from(v) - 1.0);
        let (r, phi) = if a.abs() > b.abs() {
            (a, std::f64::consts::FRAC_PI_4 * b / a)
        } else if b != 0.0 {
            (
                b,
                std::f64::consts::FRAC_PI_2 - std::f64::consts::FRAC_PI_4 * a / b,
            )
        } else {
            (0.0, 0.0)
        };
        let (x, y) = eyeglare::camera::view::concentric_disc(u, v);
        assert!(
            (f64::from(x) - r * phi.cos()).abs() < 1e-6
                && (f64::from(y) - r * phi.sin()).abs() < 1e-6
        );
        assert!(x * x + y * y <= 1.0 + 1e-6);
    }
    assert_eq!(
        eyeglare::camera::view::concentric_disc(0.5, 0.5),
        (0.0, 0.0)
    );
}
