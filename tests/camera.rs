//! The ray-cast camera: intersection and BVH against brute force, projection, pinhole, depth of field
//! against the circle-of-confusion formulas, and scene-file errors.

use eyeglare::camera::bvh::Bvh;
use eyeglare::camera::geometry::{Ray, Triangle, brute_force_closest, intersect};
use eyeglare::camera::packet::{LANES, RayPacket};
use eyeglare::camera::render::Renderer;
use eyeglare::camera::samples::sample_position;
use eyeglare::camera::scene::{CameraConfig, LensModel, Light, LightKind, Material, Scene, Sky};
use eyeglare::camera::view::CameraView;
use eyeglare::util::image::HdrImage;
use glam::Vec3;
use proptest::prelude::*;

fn lcg(seed: &mut u64) -> f32 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 40) as f32) / (1u64 << 24) as f32
}

fn random_triangles(n: usize, seed: u64) -> Vec<Triangle> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            let c = Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)) * 10.0 - 5.0;
            let mut v = || c + (Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)) - 0.5) * 2.0;
            Triangle {
                v: [v(), v(), v()],
                material: 0,
            }
        })
        .collect()
}

#[test]
fn moller_trumbore_agrees_with_a_plane_and_barycentric_test() {
    // Independent oracle: intersect the plane, then test the point's barycentric signs.
    let tris = random_triangles(200, 1);
    let mut s = 99u64;
    let mut checked = 0;
    for _ in 0..20000 {
        let o = Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)) * 16.0 - 8.0;
        let d = (Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)) - 0.5).normalize();
        let tri = &tris[(lcg(&mut s) * 199.0) as usize];
        let n = (tri.v[1] - tri.v[0]).cross(tri.v[2] - tri.v[0]);
        let denom = n.dot(d);
        let expected = if denom.abs() < 1e-9 {
            None
        } else {
            let t = n.dot(tri.v[0] - o) / denom;
            let p = o + d * t;
            let inside = (0..3).all(|k| {
                let (a, b) = (tri.v[k], tri.v[(k + 1) % 3]);
                (b - a).cross(p - a).dot(n) >= 0.0
            });
            (t > 0.0 && inside).then_some(t)
        };
        let got = intersect(&Ray { origin: o, dir: d }, tri, 0.0, f32::INFINITY).map(|h| h.0);
        match (expected, got) {
            (Some(a), Some(b)) => assert!((a - b).abs() < 1e-3 * (1.0 + a.abs()), "t {a} vs {b}"),
            (None, None) => {}
            // Rays grazing an edge may fall either way within rounding.
            (a, b) => {
                let t = a.or(b).unwrap();
                let p = o + d * t;
                let near_edge = (0..3).any(|k| {
                    let (a, b) = (tri.v[k], tri.v[(k + 1) % 3]);
                    (b - a).cross(p - a).length() / (b - a).length() < 1e-3
                });
                assert!(near_edge, "disagreement away from an edge: {a:?} vs {b:?}");
            }
        }
        checked += 1;
    }
    assert_eq!(checked, 20000);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn bvh_finds_exactly_the_brute_force_closest_hits(seed in 0u64..1_000_000, n in 1usize..400) {
        let tris = random_triangles(n, seed);
        let bvh = Bvh::build(tris.clone());
        let mut s = seed ^ 0xABCD;
        for _ in 0..200 {
            let o = Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)) * 20.0 - 10.0;
            let d = (Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)) - 0.5).normalize();
            let ray = Ray { origin: o, dir: d };
            let fast = bvh.closest(&ray, f32::INFINITY, u32::MAX);
            let slow = brute_force_closest(&tris, &ray, f32::INFINITY, u32::MAX);
            match (fast, slow) {
                (Some(a), Some(b)) => {
                    prop_assert!((a.t - b.t).abs() <= 1e-6 * (1.0 + b.t), "t {} vs {}", a.t, b.t);
                    prop_assert_eq!(bvh.original[a.triangle as usize] == b.triangle || a.t == b.t, true);
                }
                (None, None) => {}
                (a, b) => prop_assert!(false, "bvh {:?} vs brute force {:?}", a, b),
            }
            prop_assert_eq!(bvh.occluded(&ray, f32::INFINITY, u32::MAX), slow.is_some());
        }
    }

    #[test]
    fn rays_leaving_a_hit_do_not_rehit_their_triangle(seed in 0u64..1_000_000) {
        let tris = random_triangles(50, seed);
        let bvh = Bvh::build(tris);
        let mut s = seed ^ 77;
        for _ in 0..200 {
            let o = Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)) * 20.0 - 10.0;
            let d = (Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)) - 0.5).normalize();
            if let Some(hit) = bvh.closest(&Ray { origin: o, dir: d }, f32::INFINITY, u32::MAX) {
                let p = o + d * hit.t;
                let n = bvh.triangles[hit.triangle as usize].normal();
                // Leave on the side the ray came from, in random directions.
                let side = if n.dot(d) > 0.0 { -n } else { n };
                let mut out = (Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)) - 0.5).normalize();
                if out.dot(side) < 0.0 { out = -out; }
                let again = bvh.closest(&Ray { origin: p, dir: out }, f32::INFINITY, hit.triangle);
                prop_assert!(again.is_none_or(|h| h.triangle != hit.triangle));
            }
        }
    }
}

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

/// Diffuse random triangles under a point light and a spot, grey sky.
fn lit_scene(camera: CameraConfig) -> Scene {
    let mut triangles = random_triangles(300, 5);
    for (i, t) in triangles.iter_mut().enumerate() {
        t.material = (i % 3) as u32;
    }
    Scene {
        triangles,
        materials: vec![
            Material {
                kd: Vec3::new(0.6, 0.5, 0.4),
                ke: Vec3::ZERO,
            },
            Material {
                kd: Vec3::new(0.2, 0.7, 0.3),
                ke: Vec3::ZERO,
            },
            Material {
                kd: Vec3::ZERO,
                ke: Vec3::new(500.0, 400.0, 300.0),
            },
        ],
        lights: vec![
            Light {
                kind: LightKind::Point,
                position: [2.0, 6.0, 3.0],
                intensity_cd: 3000.0,
                colour: [1.0, 0.9, 0.8],
                direction: [0.0, -1.0, 0.0],
                cone_deg: 30.0,
            },
            Light {
                kind: LightKind::Spot,
                position: [-3.0, 1.0, 8.0],
                intensity_cd: 20000.0,
                colour: [1.0, 1.0, 1.0],
                direction: [0.3, -0.1, -1.0],
                cone_deg: 25.0,
            },
        ],
        sky: Sky {
            radiance_cd_m2: 0.5,
            colour: [0.8, 0.9, 1.0],
        },
        camera,
    }
}

#[test]
fn packet_rendering_equals_the_ray_by_ray_radiance() {
    // Odd sizes leave partial tiles; 1, 4 and 9 samples fill packets with 16, 4 × 4 and 9 + 7 records.
    for (samples, aperture) in [(1, 0.0), (4, 40.0), (9, 80.0)] {
        let mut config = camera(13, aperture, samples, LensModel::ThinLens);
        config.eye = [0.5, 1.0, 14.0];
        config.look_at = [0.0, 0.0, 0.0];
        config.height = 7;
        config.vfov_deg = 50.0;
        let scene = lit_scene(config);
        let view = CameraView::at(&scene.camera, 0.0, None, None);
        let renderer = Renderer::new(scene);
        let mut image = HdrImage::new(1, 1);
        renderer.render(&view, 11, 3, &mut image);
        let (mut lit, mut shadowed) = (0, 0);
        for y in 0..7 {
            for x in 0..13 {
                let mut sum = Vec3::ZERO;
                for s in 0..samples {
                    let (px, py, lens) = sample_position(11, 3, 13, (x, y), s, samples);
                    sum += renderer.radiance(&view.ray(px, py, lens));
                }
                let expected = (sum / samples as f32).to_array();
                assert_eq!(
                    image.rgb[y * 13 + x],
                    expected,
                    "pixel ({x}, {y}), {samples} samples"
                );
                let l = expected[0];
                if l > 1.0 {
                    lit += 1
                } else if l > 0.0 {
                    shadowed += 1
                }
            }
        }
        // The scene exercises both the light terms and their shadows.
        assert!(lit > 5 && shadowed > 0, "lit {lit}, dim {shadowed}");
    }
}

/// A quad in the plane y = `y` over [x0, x1] × [z0, z1], facing up, with material `material`.
fn quad_y(y: f32, [x0, x1, z0, z1]: [f32; 4], material: u32) -> [Triangle; 2] {
    let (a, b, c, d) = (
        Vec3::new(x0, y, z0),
        Vec3::new(x1, y, z0),
        Vec3::new(x1, y, z1),
        Vec3::new(x0, y, z1),
    );
    [
        Triangle {
            v: [a, c, b],
            material,
        },
        Triangle {
            v: [a, d, c],
            material,
        },
    ]
}

#[test]
fn lights_on_a_lambertian_floor_give_rho_e_over_pi_with_cone_and_shadow() {
    // A floor of albedo 0.5 seen from 5 m straight above, black sky; a 100 cd point light 2 m above the
    // floor's centre, then a spot of 40° half-angle pointing down. A small emissive card at 1 m height,
    // over x in [2, 3], shadows the floor where the segment to the light crosses it (x in [4, 6]).
    let rho = 0.5;
    let mut triangles = quad_y(0.0, [-10.0, 10.0, -10.0, 10.0], 0).to_vec();
    triangles.extend(quad_y(1.0, [2.0, 3.0, -0.5, 0.5], 1));
    for (kind, cone) in [(LightKind::Point, 180.0f32), (LightKind::Spot, 40.0)] {
        let mut config = camera(41, 0.0, 1, LensModel::ThinLens);
        config.eye = [0.0, 5.0, 0.0];
        config.look_at = [0.0, 0.0, 0.0];
        config.up = [0.0, 0.0, -1.0];
        config.vfov_deg = 110.0;
        let scene = Scene {
            triangles: triangles.clone(),
            materials: vec![
                Material {
                    kd: Vec3::splat(rho),
                    ke: Vec3::ZERO,
                },
                Material {
                    kd: Vec3::ZERO,
                    ke: Vec3::splat(7.0),
                },
            ],
            lights: vec![Light {
                kind,
                position: [0.0, 2.0, 0.0],
                intensity_cd: 100.0,
                colour: [1.0, 1.0, 1.0],
                direction: [0.0, -1.0, 0.0],
                cone_deg: cone,
            }],
            sky: Sky {
                radiance_cd_m2: 0.0,
                colour: [1.0, 1.0, 1.0],
            },
            camera: config,
        };
        let (image, view) = render(scene);
        let light = Vec3::new(0.0, 2.0, 0.0);
        let (mut lit, mut shadowed, mut card, mut dark) = (0, 0, 0, 0);
        for y in 0..41 {
            for x in 0..41 {
                let ray = view.ray(x as f32 + 0.5, y as f32 + 0.5, (0.0, 0.0));
                let got = image.rgb[y * 41 + x][1];
                // The card, seen at 1 m height (0.8 of the way down), is emissive.
                let at_card = ray.origin + ray.dir * ((1.0 - ray.origin.y) / ray.dir.y);
                if (2.0..=3.0).contains(&at_card.x) && at_card.z.abs() <= 0.5 {
                    assert_eq!(got, 7.0, "pixel ({x}, {y}) sees the card");
                    card += 1;
                    continue;
                }
                let p = ray.origin + ray.dir * (-ray.origin.y / ray.dir.y);
                let mid = (p + light) / 2.0;
                let near_edge =
                    |v: f32, a: f32, b: f32| (v - a).abs() < 0.02 || (v - b).abs() < 0.02;
                let in_shadow = (2.0..=3.0).contains(&mid.x) && mid.z.abs() <= 0.5;
                if near_edge(mid.x, 2.0, 3.0) || near_edge(mid.z, -0.5, 0.5) {
                    continue;
                }
                // Lighting is evaluated where the shadow ray starts: 1e-4·(1 + max |p|) above the floor.
                let lifted = p + Vec3::Y * (1e-4 * (1.0 + p.abs().max_element()));
                let to = light - lifted;
                let r = to.length();
                let cos = to.y / r;
                // The spot's smooth fall-off between 80 % and 100 % of its half-angle.
                let angle = cos.acos().to_degrees();
                let fall = if kind == LightKind::Spot {
                    let (outer, inner) = (cone.to_radians().cos(), (0.8 * cone).to_radians().cos());
                    let t = ((cos - outer) / (inner - outer)).clamp(0.0, 1.0);
                    t * t * (3.0 - 2.0 * t)
                } else {
                    1.0
                };
                let expected = if in_shadow {
                    0.0
                } else {
                    rho / std::f32::consts::PI * 100.0 * fall * cos / (r * r)
                };
                assert!(
                    (got - expected).abs() <= 1e-4 * expected + 1e-7,
                    "{kind:?} pixel ({x}, {y}) at {p:?} ({angle:.1}° off the axis): {got} vs {expected}"
                );
                match (in_shadow, expected > 0.0) {
                    (true, _) => shadowed += 1,
                    (false, true) => lit += 1,
                    (false, false) => dark += 1,
                }
            }
        }
        assert!(lit > 40 && card > 4, "{kind:?}: lit {lit}, card {card}");
        if kind == LightKind::Spot {
            // The 40° cone reaches 1.7 m on the floor: most of the view is outside it, and so is the shadow.
            assert!(dark > 500, "spot: {dark} pixels outside the cone");
        } else {
            assert!(shadowed > 4, "point: {shadowed} shadowed pixels");
        }
    }
}

/// A black scene with one emissive square of side `side` m facing +z at `centre`.
fn emitter_scene(centre: Vec3, side: f32, camera: CameraConfig) -> Scene {
    let h = side / 2.0;
    let c = |x: f32, y: f32| centre + Vec3::new(x, y, 0.0);
    let triangles = vec![
        Triangle {
            v: [c(-h, -h), c(h, -h), c(h, h)],
            material: 0,
        },
        Triangle {
            v: [c(-h, -h), c(h, h), c(-h, h)],
            material: 0,
        },
    ];
    Scene {
        triangles,
        materials: vec![Material {
            kd: Vec3::ZERO,
            ke: Vec3::splat(1000.0),
        }],
        lights: vec![],
        sky: Sky {
            radiance_cd_m2: 0.0,
            colour: [1.0, 1.0, 1.0],
        },
        camera,
    }
}

fn camera(size: u32, aperture_mm: f32, samples: u32, model: LensModel) -> CameraConfig {
    CameraConfig {
        eye: [0.0, 0.0, 0.0],
        look_at: [0.0, 0.0, -1.0],
        up: [0.0, 1.0, 0.0],
        vfov_deg: 30.0,
        width: size,
        height: size,
        camera_constant_mm: 1000.0,
        aperture_mm,
        focus_distance_m: 2.0,
        lens_samples: samples,
        lens_model: model,
        eye_mode: false,
        keyframes: vec![],
    }
}

fn render(scene: Scene) -> (HdrImage, CameraView) {
    let view = CameraView::at(&scene.camera, 0.0, None, None);
    let renderer = Renderer::new(scene);
    let mut image = HdrImage::new(1, 1);
    renderer.render(&view, 1, 0, &mut image);
    (image, view)
}

/// Centroid and second central moment Σ w r² / Σ w of the red channel, pixels.
fn moments(image: &HdrImage) -> (f32, f32, f32) {
    let (mut w, mut x, mut y) = (0.0f64, 0.0f64, 0.0f64);
    for (i, p) in image.rgb.iter().enumerate() {
        let v = f64::from(p[0]);
        w += v;
        x += v * ((i % image.width) as f64 + 0.5);
        y += v * ((i / image.width) as f64 + 0.5);
    }
    let (cx, cy) = (x / w, y / w);
    let m2: f64 = image
        .rgb
        .iter()
        .enumerate()
        .map(|(i, p)| {
            f64::from(p[0])
                * (((i % image.width) as f64 + 0.5 - cx).powi(2)
                    + ((i / image.width) as f64 + 0.5 - cy).powi(2))
        })
        .sum::<f64>()
        / w;
    (cx as f32, cy as f32, m2 as f32)
}

#[test]
fn a_known_point_projects_to_the_expected_pixel() {
    // vfov 30°, 128², point at (x, y, −z): pixel = ((x/(z tan 15°) + 1)·64, (1 − y/(z tan 15°))·64).
    let p = Vec3::new(0.3, -0.2, -3.0);
    let (image, view) = render(emitter_scene(
        p,
        0.05,
        camera(128, 0.0, 1, LensModel::ThinLens),
    ));
    let t = 15f32.to_radians().tan();
    let expected = (
        (0.3 / (3.0 * t) + 1.0) * 64.0,
        (1.0 + 0.2 / (3.0 * t)) * 64.0,
    );
    let (cx, cy, _) = moments(&image);
    assert!(
        (cx - expected.0).abs() < 0.75 && (cy - expected.1).abs() < 0.75,
        "lit at ({cx}, {cy}), expected {expected:?}"
    );
    let projected = view.project(p).unwrap();
    assert!((projected.0 - expected.0).abs() < 1e-3 && (projected.1 - expected.1).abs() < 1e-3);
}

#[test]
fn a_zero_aperture_is_the_pinhole_image() {
    let scene = eyeglare::camera::scene::demo::demo();
    let mut pinhole = scene.camera.clone();
    pinhole.width = 96;
    pinhole.height = 54;
    pinhole.lens_samples = 4;
    pinhole.aperture_mm = 0.0;
    let mut thin = pinhole.clone();
    thin.focus_distance_m = 3.0; // irrelevant without an aperture
    let mut lecture = thin.clone();
    lecture.lens_model = LensModel::Lecture;
    let renderer = Renderer::new(scene);
    let mut a = HdrImage::new(1, 1);
    let mut b = HdrImage::new(1, 1);
    let mut c = HdrImage::new(1, 1);
    renderer.render(&CameraView::at(&pinhole, 0.0, None, None), 3, 0, &mut a);
    renderer.render(&CameraView::at(&thin, 0.0, None, None), 3, 0, &mut b);
    renderer.render(&CameraView::at(&lecture, 0.0, None, None), 3, 0, &mut c);
    assert!(a == b && b == c);
}

#[test]
fn depth_of_field_follows_the_circle_of_confusion() {
    for model in [LensModel::ThinLens, LensModel::Lecture] {
        for z in [1.0f32, 4.0, 8.0] {
            let side = 0.02 * z; // the same few pixels at every depth
            let (image, view) = render(emitter_scene(
                Vec3::new(0.0, 0.0, -z),
                side,
                camera(160, 200.0, 256, model),
            ));
            let (_, _, m2) = moments(&image);
            // Square emitter of side a px: E[r²] = a²/6; a uniform blur disc of diameter C: C²/8; they add.
            let a_px = side / (2.0 * z * view.tan_half) * 160.0;
            let measured = (8.0 * (m2 - a_px * a_px / 6.0 - 1.0 / 6.0)).max(0.0).sqrt();
            let expected = view.blur_px(z);
            let err = (measured - expected).abs() / expected;
            println!(
                "{model:?} z = {z} m: measured {measured:.2} px, formula {expected:.2} px ({:+.2} %)",
                100.0 * (measured / expected - 1.0)
            );
            assert!(
                err < 0.05,
                "{model:?}, z = {z} m: blur {measured:.2} px, formula {expected:.2} px ({:.1} %)",
                100.0 * err
            );
        }
    }
    // Sanity of the thin-lens formula itself: δ = |z_d/z − 1| fℓ/(z_d − f) on the image plane at d.
    let view = CameraView::at(&camera(160, 200.0, 2, LensModel::ThinLens), 0.0, None, None);
    let (f, l, zd, z) = (view.focal_length_m(), view.aperture_m, view.focus_m, 4.0f32);
    let delta = (zd / z - 1.0).abs() * f * l / (zd - f);
    let d_image = f * zd / (zd - f);
    let px = delta / (2.0 * d_image * view.tan_half) * 160.0;
    assert!(
        (px - view.blur_px(z)).abs() < 1e-3 * px,
        "{px} vs {}",
        view.blur_px(z)
    );
}

fn scene_error(files: &[(&str, &str)], scene: &str) -> String {
    let dir = std::env::temp_dir().join(format!(
        "eyeglare-scene-{}-{}",
        std::process::id(),
        files.len() + scene.len()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    std::fs::write(dir.join("scene.toml"), scene).unwrap();
    let err = Scene::load(dir.join("scene.toml").to_str().unwrap())
        .err()
        .expect("the scene must be refused")
        .to_string();
    let _ = std::fs::remove_dir_all(&dir);
    err
}

#[test]
fn binary_scene_and_obj_files_are_refused() {
    use std::path::Path;
    let serve = |scene: &'static [u8], obj: &'static [u8]| {
        move |p: &Path| -> std::io::Result<Vec<u8>> {
            Ok(if p.extension().is_some_and(|e| e == "obj") {
                obj
            } else {
                scene
            }
            .to_vec())
        }
    };
    let mesh = b"[[mesh]]\npath = \"m.obj\"\n";
    for (scene, obj, fragment) in [
        (
            &b"\xff\xfe\x00binary"[..],
            &b""[..],
            "scene.toml: not a text scene file",
        ),
        (
            &mesh[..],
            &b"v 0 0 0\n\xc3\x28\xa0\xa1"[..],
            "m.obj: not a text OBJ file",
        ),
    ] {
        let err = Scene::load_from(Path::new("scene.toml"), &serve(scene, obj))
            .err()
            .expect("refused")
            .to_string();
        assert!(err.contains(fragment), "{fragment:?} not in {err}");
        assert_eq!(err.lines().count(), 1);
    }
}

#[test]
fn bad_scene_files_are_refused_naming_file_and_line() {
    let mesh = "[[mesh]]\npath = \"m.obj\"\n";
    let cases: &[(&[(&str, &str)], &str, &[&str])] = &[
        (
            &[],
            "[[mesh]]\npath = \"missing.obj\"\n",
            &["missing.obj", "cannot read"],
        ),
        (
            &[("m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n")],
            mesh,
            &["m.obj:4:", "face index \"7\"", "1..=3"],
        ),
        (
            &[("m.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n")],
            mesh,
            &["m.obj:2:", "\"nan\"", "finite"],
        ),
        (
            &[("m.obj", "v 0 0 0\nv 1 0\n")],
            mesh,
            &["m.obj:2:", "2 coordinates"],
        ),
        (
            &[(
                "m.obj",
                "mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
            )],
            mesh,
            &["m.obj:1:", "gone.mtl", "cannot load"],
        ),
        (
            &[("m.obj", "\u{0}\u{1}\u{ff}garbage")],
            mesh,
            &["m.obj", "no faces"],
        ),
        (
            &[("m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2")],
            mesh,
            &["m.obj:4:", "face with 2 corners"],
        ),
        (
            &[
                (
                    "m.obj",
                    "mtllib m.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
                ),
                ("m.mtl", "newmtl a\nKe 1 -5 1\n"),
            ],
            mesh,
            &["m.obj", "material \"a\"", "Ke allowed finite values >= 0"],
        ),
        (&[], "[camera]\nvfov_deg = ", &["scene.toml:2:"]),
        (
            // Found by the scene fuzz target: tobj panicked on a colour with two numbers.
            &[
                (
                    "m.obj",
                    "mtllib m.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
                ),
                ("m.mtl", "newmtl a\nKd 0.8 080\n"),
            ],
            mesh,
            &["m.mtl:2:", "Kd 0.8 080", "three numbers"],
        ),
        (
            &[],
            "[camera]\nvfov_deg = 400.0\n",
            &["scene.toml", "camera.vfov_deg = 400", "1..=170"],
        ),
        (
            &[],
            "[camera]\nfocus = 3\n",
            &["scene.toml:2:", "unknown field `focus`"],
        ),
        (
            &[],
            "[[light]]\nkind = \"laser\"\nposition = [0, 0, 0]\nintensity_cd = 1\n",
            &["scene.toml:2:", "unknown variant `laser`"],
        ),
        (
            &[],
            "[[light]]\nkind = \"point\"\nposition = [0, 0, 0]\nintensity_cd = -5\n",
            &["light[0]", "-5"],
        ),
        (
            &[],
            "[camera]\neye = [0, 0, 0]\nlook_at = [0, 0, 0]\n",
            &["camera.look_at equals camera.eye"],
        ),
    ];
    for (files, scene, fragments) in cases {
        let err = scene_error(files, scene);
        for f in *fragments {
            assert!(err.contains(f), "{f:?} not in {err:?}");
        }
        assert_eq!(err.lines().count(), 1, "{err}");
    }
}

#[test]
fn an_obj_scene_with_mtl_loads_and_renders_its_emission() {
    let dir = std::env::temp_dir().join(format!("eyeglare-obj-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("quad.mtl"), "newmtl glow\nKd 0 0 0\nKe 10 20 30\n").unwrap();
    std::fs::write(
        dir.join("quad.obj"),
        "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nusemtl glow\nf 1 2 3 4\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("scene.toml"),
        "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nwidth = 32\nheight = 32\n[[mesh]]\npath = \"quad.obj\"\nemission_scale = 2.0\n[sky]\nradiance_cd_m2 = 0.0\n",
    )
    .unwrap();
    let scene = Scene::load(dir.join("scene.toml").to_str().unwrap()).unwrap();
    assert_eq!(scene.triangles.len(), 2);
    let (image, _) = render(scene);
    assert_eq!(
        image.rgb[16 * 32 + 16],
        [20.0, 40.0, 60.0],
        "Ke × emission_scale at the centre"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn eye_mode_closes_the_loop_scene_to_pupil() {
    use eyeglare::camera::render::RenderTarget;
    let mut scene = eyeglare::camera::scene::demo::demo();
    scene.camera.eye_mode = true;
    scene.camera.width = 64;
    scene.camera.height = 36;
    scene.camera.lens_samples = 4;
    let config = eyeglare::Config::default();
    let mut sim = eyeglare::Simulation::new(&config);
    sim.world
        .remove_resource::<eyeglare::eye::resources::LuminanceSchedule>();
    sim.world
        .insert_resource(RenderTarget::new(Renderer::new(scene), 1));
    sim.world
        .insert_resource(eyeglare::glare::composite::SourceFrame {
            image: HdrImage::new(1, 1),
            margin: 0,
        });
    for _ in 0..3 {
        sim.step();
        let pupil = sim
            .world
            .query::<&eyeglare::eye::components::Pupil>()
            .single(&sim.world)
            .unwrap()
            .diameter_mm;
        let target = sim.world.resource::<RenderTarget>();
        let view = target.view.unwrap();
        // The camera's aperture is the pupil; d is the pupil–retina distance.
        assert!((f64::from(view.aperture_m) * 1e3 - pupil).abs() < 1e-4);
        assert!((view.constant_m - 0.022).abs() < 1e-6);
        let input = sim
            .world
            .resource::<eyeglare::eye::resources::AdaptationInput>()
            .luminance_cd_m2;
        assert!(
            input > 0.0 && input < 1e6,
            "the probe set the adaptation input: {input}"
        );
    }
    // The pupil adapts toward the scene's luminance (the night street is darker than the 1 cd/m² start).
    let first = sim.state().pupil_mean_mm;
    sim.fast_forward_to(60);
    assert!(sim.state().pupil_mean_mm != first);
}

#[test]
fn keyframes_move_the_camera_linearly() {
    use eyeglare::camera::scene::Keyframe;
    let mut cam = camera(64, 0.0, 1, LensModel::ThinLens);
    cam.keyframes = vec![
        Keyframe {
            time_s: 1.0,
            eye: [0.0, 0.0, 0.0],
            look_at: [0.0, 0.0, -1.0],
        },
        Keyframe {
            time_s: 3.0,
            eye: [2.0, 0.0, 0.0],
            look_at: [2.0, 0.0, -1.0],
        },
    ];
    let at = |t: f64| CameraView::at(&cam, t, None, None).eye;
    assert_eq!(at(0.0), Vec3::ZERO, "clamped before the first key");
    assert!(
        (at(2.0) - Vec3::new(1.0, 0.0, 0.0)).length() < 1e-6,
        "halfway: {:?}",
        at(2.0)
    );
    assert_eq!(
        at(9.0),
        Vec3::new(2.0, 0.0, 0.0),
        "clamped after the last key"
    );
}
