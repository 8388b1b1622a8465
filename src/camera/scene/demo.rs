//! The built-in `demo` scene: a night street made of boxes, chosen so glare shows off.
//!
//! A road running away from the camera along −z between sidewalks and two rows of buildings with lit
//! windows (5–30 cd/m²); street lamps every 15 m whose bulbs are small boxes of 5·10⁴ cd/m² lighting the
//! street as 3000 cd point lights; an oncoming car whose headlights are 2·10⁵ cd/m² with 20 000 cd spots
//! aimed at the viewer; one more lamp 3 m ahead and 4.5 m to the right, just outside the frame, whose glare
//! reaches in. Sky 0.005 cd/m². The camera is the eye (eye mode: the pupil adapts to the street).
//! Units: metres, cd/m², cd.

use glam::Vec3;

use crate::camera::geometry::Triangle;
use crate::camera::scene::types::{CameraConfig, Light, LightKind, Material, Scene, Sky};

struct Builder {
    triangles: Vec<Triangle>,
    materials: Vec<Material>,
}

impl Builder {
    fn material(&mut self, kd: [f32; 3], ke: [f32; 3]) -> u32 {
        self.materials.push(Material {
            kd: Vec3::from(kd),
            ke: Vec3::from(ke),
            ..Material::default()
        });
        self.materials.len() as u32 - 1
    }

    /// An axis-aligned box from `min` to `max`, outward-facing triangles.
    fn cuboid(&mut self, min: [f32; 3], max: [f32; 3], material: u32) {
        let (a, b) = (Vec3::from(min), Vec3::from(max));
        let p = |x: bool, y: bool, z: bool| {
            Vec3::new(
                if x { b.x } else { a.x },
                if y { b.y } else { a.y },
                if z { b.z } else { a.z },
            )
        };
        // Each face as (corner order counter-clockwise seen from outside).
        let faces = [
            [
                p(false, false, true),
                p(true, false, true),
                p(true, true, true),
                p(false, true, true),
            ], // +z
            [
                p(true, false, false),
                p(false, false, false),
                p(false, true, false),
                p(true, true, false),
            ], // −z
            [
                p(true, false, true),
                p(true, false, false),
                p(true, true, false),
                p(true, true, true),
            ], // +x
            [
                p(false, false, false),
                p(false, false, true),
                p(false, true, true),
                p(false, true, false),
            ], // −x
            [
                p(false, true, true),
                p(true, true, true),
                p(true, true, false),
                p(false, true, false),
            ], // +y
            [
                p(false, false, false),
                p(true, false, false),
                p(true, false, true),
                p(false, false, true),
            ], // −y
        ];
        for q in faces {
            self.triangles.push(Triangle {
                v: [q[0], q[1], q[2]],
                material,
            });
            self.triangles.push(Triangle {
                v: [q[0], q[2], q[3]],
                material,
            });
        }
    }
}

/// The street lamps' luminous intensity, cd.
const LAMP_CD: f32 = 3000.0;

/// The demo night street.
pub fn demo() -> Scene {
    let mut b = Builder {
        triangles: Vec::new(),
        materials: Vec::new(),
    };
    let asphalt = b.material([0.06, 0.06, 0.065], [0.0; 3]);
    let kerb = b.material([0.2, 0.2, 0.2], [0.0; 3]);
    let pole = b.material([0.08, 0.08, 0.09], [0.0; 3]);
    let bulb = b.material([0.9, 0.9, 0.9], [5.0e4 * 1.1, 5.0e4 * 0.97, 5.0e4 * 0.75]);
    let headlight = b.material([0.9, 0.9, 0.9], [2.0e5 * 0.95, 2.0e5, 2.0e5 * 1.08]);
    let car = b.material([0.15, 0.02, 0.02], [0.0; 3]);
    let walls = [
        b.material([0.30, 0.25, 0.20], [0.0; 3]),
        b.material([0.22, 0.22, 0.25], [0.0; 3]),
    ];
    let window = b.material([0.1, 0.1, 0.1], [22.0, 16.0, 8.0]);
    let dim_window = b.material([0.1, 0.1, 0.1], [4.0, 4.5, 6.0]);

    // Road and sidewalks, 120 m long.
    b.cuboid([-4.0, -0.1, -120.0], [4.0, 0.0, 5.0], asphalt);
    b.cuboid([-7.0, -0.1, -120.0], [-4.0, 0.15, 5.0], kerb);
    b.cuboid([4.0, -0.1, -120.0], [7.0, 0.15, 5.0], kerb);
    // Buildings with windows on the street side.
    for (k, z0) in (0..7).map(|k| (k, -8.0 - 16.0 * k as f32)) {
        for side in [-1.0f32, 1.0] {
            let height = 9.0 + 4.0 * ((k * 7 + (side > 0.0) as usize * 3) % 4) as f32;
            let (x_near, x_far) = (7.5 * side, 16.0 * side);
            b.cuboid(
                [x_near.min(x_far), 0.0, z0 - 14.0],
                [x_near.max(x_far), height, z0],
                walls[k % 2],
            );
            for floor in 0..((height - 2.0) / 3.0) as usize {
                for w in 0..4 {
                    if (k + floor * 3 + w) % 3 == 0 {
                        continue;
                    }
                    let z = z0 - 2.0 - 3.2 * w as f32;
                    let y = 2.0 + 3.0 * floor as f32;
                    let x = x_near - 0.05 * side;
                    let m = if (k + floor + w) % 2 == 0 {
                        window
                    } else {
                        dim_window
                    };
                    b.cuboid(
                        [x.min(x + 0.02 * side), y, z - 1.2],
                        [x.max(x + 0.02 * side), y + 1.4, z],
                        m,
                    );
                }
            }
        }
    }
    // Street lamps: a pole, an arm over the road, a small very bright bulb; plus one just outside the frame.
    let mut lights = Vec::new();
    let lamp_positions: Vec<(f32, f32)> = [(4.6, -3.0)]
        .into_iter()
        .chain((0..6).flat_map(|k| {
            [
                (-4.6, -12.0 - 15.0 * k as f32),
                (4.6, -19.5 - 15.0 * k as f32),
            ]
        }))
        .collect();
    for (x, z) in lamp_positions {
        let inward = -x.signum();
        b.cuboid([x - 0.08, 0.0, z - 0.08], [x + 0.08, 6.2, z + 0.08], pole);
        let arm_end = x + inward * 1.2;
        b.cuboid(
            [x.min(arm_end), 6.1, z - 0.05],
            [x.max(arm_end), 6.2, z + 0.05],
            pole,
        );
        b.cuboid(
            [arm_end - 0.09, 5.92, z - 0.09],
            [arm_end + 0.09, 6.08, z + 0.09],
            bulb,
        );
        lights.push(Light {
            kind: LightKind::Spot,
            position: [arm_end, 5.8, z],
            intensity_cd: LAMP_CD,
            colour: [1.1, 0.97, 0.75],
            direction: [0.0, -1.0, 0.0],
            cone_deg: 75.0,
        });
    }
    // The oncoming car with its headlights aimed at the viewer.
    let (cx, cz) = (-2.0f32, -28.0f32);
    b.cuboid([cx - 0.9, 0.3, cz - 4.2], [cx + 0.9, 1.4, cz], car);
    b.cuboid([cx - 0.7, 1.4, cz - 3.0], [cx + 0.7, 1.9, cz - 1.2], car);
    for dx in [-0.62f32, 0.62] {
        b.cuboid(
            [cx + dx - 0.09, 0.62, cz],
            [cx + dx + 0.09, 0.76, cz + 0.03],
            headlight,
        );
        lights.push(Light {
            kind: LightKind::Spot,
            position: [cx + dx, 0.69, cz + 0.1],
            intensity_cd: 20000.0,
            colour: [0.95, 1.0, 1.08],
            direction: [0.05, -0.03, 1.0],
            cone_deg: 25.0,
        });
    }
    Scene {
        triangles: b.triangles,
        materials: b.materials,
        lights,
        sky: Sky {
            radiance_cd_m2: 0.005,
            colour: [0.5, 0.6, 1.0],
        },
        camera: CameraConfig {
            eye: [0.6, 1.6, 2.0],
            look_at: [-0.3, 1.9, -40.0],
            focus_distance_m: 30.0,
            eye_mode: true,
            ..CameraConfig::default()
        },
        ..Scene::default()
    }
}
