//! Ray casting a scene into a scene-linear HDR image in cd/m².
//!
//! Shading at a hit point with albedo ρ (Kd), emission Lₑ (Ke) and geometric normal n facing the ray:
//!   L = Lₑ + ρ·L_sky + Σ_lights (ρ/π)·I_light(ω)·max(0, n·ω)/r² · V,
//! i.e. emission, the uniform sky's irradiance π·L_sky reflected by a Lambertian surface (unshadowed), and
//! direct light from point and spot lights (illuminance I cos θ / r² in lux, reflected as ρE/π) with a
//! shadow ray for the visibility V. A miss sees the sky. Spots fall off smoothly between 80 % and 100 % of
//! their cone angle. Each pixel averages its samples; sample positions come from a hash of (seed, frame,
//! pixel, sample), so the image does not depend on the thread count.

use glam::Vec3;
use rayon::prelude::*;

use crate::bvh::{Bvh, Ray};
use crate::camera::{CameraView, concentric_disc};
use crate::noise::splitmix64;
use crate::scene::{LightKind, Scene, luminance, unit_luminance};

/// A scene-linear RGB image, row-major, row 0 at the top, in cd/m².
#[derive(Clone, Debug, PartialEq)]
pub struct HdrImage {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Pixels.
    pub rgb: Vec<[f32; 3]>,
}

impl HdrImage {
    /// A black image.
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            rgb: vec![[0.0; 3]; width * height],
        }
    }

    /// Log-average luminance exp(mean ln(10⁻⁴ + Y)), cd/m² (the adaptation luminance of the field).
    pub fn log_average_luminance(&self) -> f64 {
        let sum: f64 = self
            .rgb
            .iter()
            .map(|p| (1e-4 + f64::from(luminance(Vec3::from(*p)))).ln())
            .sum();
        (sum / self.rgb.len().max(1) as f64).exp()
    }
}

/// A scene ready to render: its BVH and shading data.
pub struct Renderer {
    /// The acceleration structure.
    pub bvh: Bvh,
    /// The scene (materials, lights, sky, camera).
    pub scene: Scene,
}

impl Renderer {
    /// Builds the BVH for `scene`.
    pub fn new(scene: Scene) -> Self {
        let bvh = Bvh::build(scene.triangles.clone());
        Self { bvh, scene }
    }

    /// Radiance along `ray`, cd/m² per channel.
    pub fn radiance(&self, ray: &Ray) -> Vec3 {
        let sky = self.scene.sky.radiance_cd_m2 * unit_luminance(self.scene.sky.colour);
        let Some(hit) = self.bvh.closest(ray, f32::INFINITY, u32::MAX) else {
            return sky;
        };
        let tri = &self.bvh.triangles[hit.triangle as usize];
        let material = self.scene.materials[tri.material as usize];
        let p = ray.origin + ray.dir * hit.t;
        let mut n = tri.normal();
        if n.dot(ray.dir) > 0.0 {
            n = -n;
        }
        // Emission and the unshadowed sky term.
        let mut l = material.ke + material.kd * sky;
        if material.kd == Vec3::ZERO {
            return l;
        }
        // Start shadow rays a relative epsilon off the surface, skipping the triangle itself.
        let origin = p + n * (1e-4 * (1.0 + p.abs().max_element()));
        for light in &self.scene.lights {
            let to = Vec3::from(light.position) - origin;
            let r2 = to.length_squared();
            if r2 <= 0.0 {
                continue;
            }
            let omega = to / r2.sqrt();
            let cos = n.dot(omega);
            if cos <= 0.0 {
                continue;
            }
            let mut intensity = light.intensity_cd;
            if light.kind == LightKind::Spot {
                let axis = Vec3::from(light.direction).normalize_or_zero();
                let c = (-omega).dot(axis);
                let (outer, inner) = (
                    light.cone_deg.to_radians().cos(),
                    (0.8 * light.cone_deg).to_radians().cos(),
                );
                let x = ((c - outer) / (inner - outer)).clamp(0.0, 1.0);
                intensity *= x * x * (3.0 - 2.0 * x);
                if intensity <= 0.0 {
                    continue;
                }
            }
            if self
                .bvh
                .occluded(&Ray { origin, dir: to }, 1.0, hit.triangle)
            {
                continue;
            }
            let illuminance = intensity * cos / r2;
            l += material.kd / std::f32::consts::PI * illuminance * unit_luminance(light.colour);
        }
        l
    }

    /// Renders `view` into `image` (resized to the view), rows in parallel.
    pub fn render(&self, view: &CameraView, seed: u64, frame: u64, image: &mut HdrImage) {
        let (w, h) = (view.width as usize, view.height as usize);
        if image.width != w || image.height != h {
            *image = HdrImage::new(w, h);
        }
        let samples = view.samples.max(1);
        let strata = (f64::from(samples).sqrt().ceil() as u32).max(1);
        image
            .rgb
            .par_chunks_mut(w)
            .enumerate()
            .for_each(|(y, row)| {
                for (x, out) in row.iter_mut().enumerate() {
                    let mut sum = Vec3::ZERO;
                    for s in 0..samples {
                        let (px, py, lens) = if samples == 1 {
                            ((x as f32 + 0.5), (y as f32 + 0.5), (0.0, 0.0))
                        } else {
                            let mut state = seed
                                ^ frame.wrapping_mul(0x9E37_79B9_7F4A_7C15)
                                ^ ((y * w + x) as u64).wrapping_mul(0xD6E8_FEB8_6659_FD93)
                                ^ u64::from(s);
                            let mut u =
                                || (splitmix64(&mut state) >> 40) as f32 / (1u64 << 24) as f32;
                            let (jx, jy) = (u(), u());
                            // Stratified lens sample: cell (s mod m, s div m) of an m × m grid, jittered.
                            let (cx, cy) = (s % strata, s / strata);
                            let lu = (cx as f32 + u()) / strata as f32;
                            let lv = ((cy as f32 + u()) / strata as f32).min(0.999_999);
                            (x as f32 + jx, y as f32 + jy, concentric_disc(lu, lv))
                        };
                        sum += self.radiance(&view.ray(px, py, lens));
                    }
                    *out = (sum / samples as f32).to_array();
                }
            });
    }
}

/// The camera stage's state (a resource): the renderer and the view last rendered.
#[derive(bevy_ecs::prelude::Resource)]
pub struct RenderTarget {
    /// The scene and its BVH.
    pub renderer: Renderer,
    /// The view the source frame was rendered with (a frame with the same view reuses the image).
    pub view: Option<CameraView>,
    /// Margin in pixels rendered around the frame.
    pub margin: u32,
    /// Seed of the sample positions.
    pub seed: u64,
    /// Frames actually rendered (the rest reused an identical view).
    pub renders: u64,
    /// The field probe's image, reused every frame.
    pub probe: HdrImage,
}

impl RenderTarget {
    /// A camera stage for `renderer` with sample seed `seed`, nothing rendered yet, no margin.
    pub fn new(renderer: Renderer, seed: u64) -> Self {
        Self {
            renderer,
            view: None,
            margin: 0,
            seed,
            renders: 0,
            probe: HdrImage::new(1, 1),
        }
    }
}

/// The eye's field luminance probe: a 1/8-resolution pinhole render of the frame's view (no margin),
/// whose log-average luminance is the adaptation input in eye mode. Cheap, so a resumed or sharded run
/// replays it for frames it skips and reaches the same pupil.
pub fn probe_luminance(
    renderer: &Renderer,
    view: &CameraView,
    seed: u64,
    frame: u64,
    image: &mut HdrImage,
) -> f64 {
    let mut probe = *view;
    probe.width = (view.width / 8).max(1);
    probe.height = (view.height / 8).max(1);
    probe.aperture_m = 0.0;
    probe.samples = 1;
    renderer.render(&probe, seed, frame, image);
    image.log_average_luminance()
}
