//! The ray-cast camera: intersection and BVH against brute force, projection, pinhole, depth of field
//! against the circle-of-confusion formulas, and scene-file errors; one module per part, shared helpers
//! here.

#[path = "../common/mod.rs"]
mod common;

mod bvh;
mod gltf;
mod packets;
mod scenes;
mod shading;
mod views;
mod watertight;

use common::lcg;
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
            ..Material::default()
        }],
        lights: vec![],
        sky: Sky {
            radiance_cd_m2: 0.0,
            colour: [1.0, 1.0, 1.0],
        },
        camera,
        ..Scene::default()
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
        from_gltf: false,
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
