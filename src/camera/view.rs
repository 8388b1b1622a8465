//! The lectures' camera model with a thin lens (DTU 02941 lecture "Camera and Eye Models", Frisvad
//! 2018; Cook, Porter & Carpenter 1984).
//!
//! Extrinsic: eye e, view point p, up u; basis w = (p − e)/|p − e|, x̂ = w × u normalised, ŷ = x̂ × w.
//! Intrinsic: vertical field of view φ, resolution W × H. The ray through image point (s, t) in [−1, 1]²
//! (s right, t up) has direction w + s·tan(φ/2)·(W/H)·x̂ + t·tan(φ/2)·ŷ. Pixel (i, j) (j down) is
//! s = 2(i + ξ₁)/W − 1, t = 1 − 2(j + ξ₂)/H with jitter ξ in [0, 1)² (½ for pixel centres).
//!
//! Thin lens: the camera constant d and focus distance z_d give 1/f = 1/z_d + 1/d. A lens sample o on the
//! disc of diameter ℓ (concentric mapping of a stratified square sample) starts the ray at e + o and aims it
//! at the pinhole ray's point on the plane of focus (distance z_d along w). A point at depth z blurs into a
//! disc of diameter C = ℓ|z − z_d|/z on the plane of focus: C·H/(2 z_d tan(φ/2)) pixels, i.e. the
//! image-plane circle of confusion δ = |z_d/z − 1|·fℓ/(z_d − f).
//!
//! The lectures' variant: the eye point itself is displaced by o in a disc of diameter δ∞ = fℓ/(z_d − f),
//! each displaced camera sheared so the plane of focus maps to the same pixels (the same aim as above),
//! images averaged. By the same similar triangles its blur on the plane of focus is δ∞|z − z_d|/z, i.e.
//! δ∞|z − z_d|/z · H/(2 z_d tan(φ/2)) pixels: the thin-lens blur scaled by δ∞/ℓ = f/(z_d − f).
//! (The lecture notes quote δ_model = (z_d/z)·δ for this variant; the geometry as described gives the formula
//! above, which the tests check.)

use glam::Vec3;

use crate::camera::geometry::Ray;
use crate::camera::scene::{CameraConfig, LensModel};

/// The camera for one frame (keyframes resolved, eye mode applied).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraView {
    /// Eye point, m.
    pub eye: Vec3,
    /// Forward unit vector w.
    pub w: Vec3,
    /// Right unit vector.
    pub right: Vec3,
    /// Up unit vector.
    pub up: Vec3,
    /// tan(φ/2).
    pub tan_half: f32,
    /// W / H.
    pub aspect: f32,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Aperture diameter ℓ, m.
    pub aperture_m: f32,
    /// Focus distance z_d, m.
    pub focus_m: f32,
    /// Camera constant d, m.
    pub constant_m: f32,
    /// Samples per pixel.
    pub samples: u32,
    /// Depth-of-field model.
    pub model: LensModel,
}

impl CameraView {
    /// The view of `camera` at time `t_s`, with an aperture override in mm (eye mode) and a camera
    /// constant override in mm.
    pub fn at(
        camera: &CameraConfig,
        t_s: f64,
        aperture_mm: Option<f32>,
        constant_mm: Option<f32>,
    ) -> Self {
        let (eye, look) = interpolate(camera, t_s);
        let w = (look - eye).normalize();
        let right = w.cross(Vec3::from(camera.up)).normalize();
        let up = right.cross(w);
        Self {
            eye,
            w,
            right,
            up,
            tan_half: (camera.vfov_deg.to_radians() * 0.5).tan(),
            aspect: camera.width as f32 / camera.height as f32,
            width: camera.width,
            height: camera.height,
            // One sample per pixel goes through the lens centre: a pinhole, whatever the aperture.
            aperture_m: if camera.lens_samples > 1 {
                aperture_mm.unwrap_or(camera.aperture_mm) * 1e-3
            } else {
                0.0
            },
            focus_m: camera.focus_distance_m,
            constant_m: constant_mm.unwrap_or(camera.camera_constant_mm) * 1e-3,
            samples: camera.lens_samples,
            model: camera.lens_model,
        }
    }

    /// The same camera widened by `margin` pixels on every side at the same pixel size (for glare from
    /// lights just outside the frame): W + 2m × H + 2m pixels, tan(φ'/2) = tan(φ/2)·(H + 2m)/H.
    pub fn with_margin(mut self, margin: u32) -> Self {
        let (w, h) = (self.width + 2 * margin, self.height + 2 * margin);
        self.tan_half *= h as f32 / self.height as f32;
        self.aspect = w as f32 / h as f32;
        self.width = w;
        self.height = h;
        self
    }

    /// Focal length f from 1/f = 1/z_d + 1/d, m.
    pub fn focal_length_m(&self) -> f32 {
        1.0 / (1.0 / self.focus_m + 1.0 / self.constant_m)
    }

    /// δ∞ = fℓ/(z_d − f), m: the lecture model's eye-displacement disc.
    pub fn delta_infinity_m(&self) -> f32 {
        let f = self.focal_length_m();
        f * self.aperture_m / (self.focus_m - f)
    }

    /// Pinhole direction (not normalised, forward component 1) for continuous pixel coordinates (x, y),
    /// x right and y down in pixels.
    #[inline(always)]
    pub fn direction(&self, x: f32, y: f32) -> Vec3 {
        let s = 2.0 * x / self.width as f32 - 1.0;
        let t = 1.0 - 2.0 * y / self.height as f32;
        self.w + s * self.tan_half * self.aspect * self.right + t * self.tan_half * self.up
    }

    /// The ray for pixel position (x, y) and lens sample `lens` in the unit disc.
    #[inline(always)]
    pub fn ray(&self, x: f32, y: f32, lens: (f32, f32)) -> Ray {
        let dir = self.direction(x, y);
        if self.aperture_m <= 0.0 {
            return Ray {
                origin: self.eye,
                dir,
            };
        }
        self.lens_ray(dir, lens, self.lens_radius_m())
    }

    /// Radius of the disc the rays leave from, m: ℓ/2 for the thin lens, δ∞/2 for the lectures' model.
    #[inline(always)]
    fn lens_radius_m(&self) -> f32 {
        0.5 * match self.model {
            LensModel::ThinLens => self.aperture_m,
            LensModel::Lecture => self.delta_infinity_m(),
        }
    }

    /// The ray from lens sample `lens` (unit disc, scaled to `radius` m) towards the point where the
    /// pinhole direction `dir` (forward component 1) meets the plane of focus.
    #[inline(always)]
    fn lens_ray(&self, dir: Vec3, lens: (f32, f32), radius: f32) -> Ray {
        let origin = self.eye + radius * (lens.0 * self.right + lens.1 * self.up);
        let focus = self.eye + dir * self.focus_m;
        Ray {
            origin,
            dir: focus - origin,
        }
    }

    /// Pixel coordinates (x right, y down) of a world point, if in front of the camera.
    pub fn project(&self, p: Vec3) -> Option<(f32, f32)> {
        let d = p - self.eye;
        let z = d.dot(self.w);
        if z <= 0.0 {
            return None;
        }
        let s = d.dot(self.right) / (z * self.tan_half * self.aspect);
        let t = d.dot(self.up) / (z * self.tan_half);
        Some((
            (s + 1.0) * 0.5 * self.width as f32,
            (1.0 - t) * 0.5 * self.height as f32,
        ))
    }

    /// The expected blur diameter in pixels of a point at depth `z_m` for this camera's lens model.
    pub fn blur_px(&self, z_m: f32) -> f32 {
        let diameter = match self.model {
            LensModel::ThinLens => self.aperture_m,
            LensModel::Lecture => self.delta_infinity_m(),
        };
        diameter * (z_m - self.focus_m).abs() / z_m * self.height as f32
            / (2.0 * self.focus_m * self.tan_half)
    }
}

fn interpolate(camera: &CameraConfig, t_s: f64) -> (Vec3, Vec3) {
    let keys = &camera.keyframes;
    if keys.is_empty() {
        return (Vec3::from(camera.eye), Vec3::from(camera.look_at));
    }
    let at = |k: &crate::camera::scene::Keyframe| (Vec3::from(k.eye), Vec3::from(k.look_at));
    if t_s <= keys[0].time_s {
        return at(&keys[0]);
    }
    for pair in keys.windows(2) {
        if t_s <= pair[1].time_s {
            let span = (pair[1].time_s - pair[0].time_s).max(1e-12);
            let f = ((t_s - pair[0].time_s) / span) as f32;
            let (a, b) = (at(&pair[0]), at(&pair[1]));
            return (a.0.lerp(b.0, f), a.1.lerp(b.1, f));
        }
    }
    at(keys.last().expect("non-empty"))
}

/// Shirley & Chiu's concentric mapping of the unit square to the unit disc: the square's concentric
/// squares go to circles, (a, b) = (2u − 1, 2v − 1) to radius r = a, angle φ = (π/4)(b/a) where |a| > |b|,
/// and r = b, φ = π/2 − (π/4)(a/b) elsewhere. Written without branches (both halves computed, one
/// selected) and with [`sin_cos_quarter`] for φ's functions, so that a loop over a packet's lanes
/// vectorises; one definition serves one ray and sixteen alike.
#[inline(always)]
pub fn concentric_disc(u: f32, v: f32) -> (f32, f32) {
    let (a, b) = (2.0 * u - 1.0, 2.0 * v - 1.0);
    let wide = a.abs() > b.abs();
    let (r, q) = if wide { (a, b / a) } else { (b, a / b) };
    // wide: (r cos φ, r sin φ) with φ = (π/4)q; tall: φ = π/2 − (π/4)q, so cos φ and sin φ swap.
    let (sin, cos) = sin_cos_quarter(std::f32::consts::FRAC_PI_4 * q);
    let (x, y) = if wide {
        (r * cos, r * sin)
    } else {
        (r * sin, r * cos)
    };
    if a == 0.0 && b == 0.0 {
        (0.0, 0.0)
    } else {
        (x, y)
    }
}

/// sin x and cos x for |x| ≤ π/4 by Taylor-form polynomials with minimax coefficients (those of the
/// Cephes library's single-precision sinf/cosf kernels): within 1e-7 of the true values there (tested
/// against f64 sin and cos), in f32, without a branch or a table.
#[inline(always)]
pub fn sin_cos_quarter(x: f32) -> (f32, f32) {
    let z = x * x;
    let sin = x + x * z * (-1.666_665_5e-1 + z * (8.332_161e-3 + z * -1.951_529_6e-4));
    let cos = 1.0 - 0.5 * z + z * z * (4.166_664_6e-2 + z * (-1.388_731_6e-3 + z * 2.443_315_7e-5));
    (sin, cos)
}
