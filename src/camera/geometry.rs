//! Rays, triangles and boxes, and their intersection tests, with the brute-force oracle.
//!
//! - Ray–triangle: Möller & Trumbore 1997 in f32, accepting hits with t in (t_min, t_max). Secondary rays
//!   pass the triangle they leave as `ignore`, so a shadow ray never re-hits its own triangle whatever the
//!   rounding (no acne), and start a relative epsilon off the surface.
//! - Oracle: [`brute_force_closest`] tests every triangle.

use glam::{Vec3, Vec3A};

/// A ray: origin and direction (not necessarily unit), in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Origin, m.
    pub origin: Vec3,
    /// Direction.
    pub dir: Vec3,
}

/// A triangle with its material index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// Vertices, m.
    pub v: [Vec3; 3],
    /// Index into the scene's materials.
    pub material: u32,
}

impl Triangle {
    /// Unit geometric normal (right-handed winding v0 → v1 → v2).
    pub fn normal(&self) -> Vec3 {
        (self.v[1] - self.v[0])
            .cross(self.v[2] - self.v[0])
            .normalize_or_zero()
    }

    /// Centroid.
    pub fn centroid(&self) -> Vec3 {
        (self.v[0] + self.v[1] + self.v[2]) / 3.0
    }
}

/// A closest hit: distance along the ray (in units of |dir|), triangle index, barycentrics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter t.
    pub t: f32,
    /// Triangle index.
    pub triangle: u32,
    /// Barycentric coordinates (u, v) of the hit.
    pub uv: (f32, f32),
}

/// Möller–Trumbore: the ray parameter of the hit with `tri`, if any, in (t_min, t_max).
#[inline]
pub fn intersect(ray: &Ray, tri: &Triangle, t_min: f32, t_max: f32) -> Option<(f32, f32, f32)> {
    let e1 = tri.v[1] - tri.v[0];
    let e2 = tri.v[2] - tri.v[0];
    let p = ray.dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let inv = 1.0 / det;
    let s = ray.origin - tri.v[0];
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = ray.dir.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > t_min && t < t_max).then_some((t, u, v))
}

/// The oracle: the closest hit over all triangles (skipping `ignore`).
pub fn brute_force_closest(tris: &[Triangle], ray: &Ray, t_max: f32, ignore: u32) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    for (i, tri) in tris.iter().enumerate() {
        if i as u32 == ignore {
            continue;
        }
        let limit = best.map_or(t_max, |h| h.t);
        if let Some((t, u, v)) = intersect(ray, tri, 0.0, limit) {
            best = Some(Hit {
                t,
                triangle: i as u32,
                uv: (u, v),
            });
        }
    }
    best
}

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Minimum corner.
    pub min: Vec3,
    /// Maximum corner.
    pub max: Vec3,
}

impl Aabb {
    /// The empty box.
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    /// Grows to include `p`.
    pub fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    /// Union with another box.
    pub fn union(&self, o: &Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    /// Surface area (0 for an empty box).
    pub fn area(&self) -> f32 {
        let d = (self.max - self.min).max(Vec3::ZERO);
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }
}

/// A box in SIMD layout for traversal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimdBox {
    /// Minimum corner.
    pub min: Vec3A,
    /// Maximum corner.
    pub max: Vec3A,
}

impl From<Aabb> for SimdBox {
    fn from(b: Aabb) -> Self {
        Self {
            min: b.min.into(),
            max: b.max.into(),
        }
    }
}

impl SimdBox {
    /// Slab test: entry distance if the ray meets the box within (0, t_max).
    #[inline(always)]
    pub fn hit(&self, origin: Vec3A, inv_dir: Vec3A, t_max: f32) -> Option<f32> {
        let t0 = (self.min - origin) * inv_dir;
        let t1 = (self.max - origin) * inv_dir;
        let near = t0.min(t1).max_element().max(0.0);
        let far = t0.max(t1).min_element().min(t_max);
        (near <= far).then_some(near)
    }
}

/// A triangle prepared for Möller–Trumbore: first vertex and the two edges from it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreparedTriangle {
    /// v0.
    pub v0: Vec3A,
    /// v1 − v0.
    pub e1: Vec3A,
    /// v2 − v0.
    pub e2: Vec3A,
}

impl From<&Triangle> for PreparedTriangle {
    fn from(t: &Triangle) -> Self {
        Self {
            v0: t.v[0].into(),
            e1: (t.v[1] - t.v[0]).into(),
            e2: (t.v[2] - t.v[0]).into(),
        }
    }
}

impl PreparedTriangle {
    /// Möller–Trumbore on the prepared form (same arithmetic as [`intersect`]).
    #[inline(always)]
    pub fn intersect(
        &self,
        origin: Vec3A,
        dir: Vec3A,
        t_min: f32,
        t_max: f32,
    ) -> Option<(f32, f32, f32)> {
        let p = dir.cross(self.e2);
        let det = self.e1.dot(p);
        if det.abs() < 1e-12 {
            return None;
        }
        let inv = 1.0 / det;
        let s = origin - self.v0;
        let u = s.dot(p) * inv;
        if !(0.0..=1.0).contains(&u) {
            return None;
        }
        let q = s.cross(self.e1);
        let v = dir.dot(q) * inv;
        if v < 0.0 || u + v > 1.0 {
            return None;
        }
        let t = self.e2.dot(q) * inv;
        (t > t_min && t < t_max).then_some((t, u, v))
    }
}
