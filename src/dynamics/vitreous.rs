//! The vitreous humour: a damped rigid body kicked by saccades, carrying particles that shadow the pupil.
//!
//! Physics (Ritschel et al. 2009, *Temporal Glare*, §4.3):
//! - The vitreous is a rigid body with three angles θ = (tilt about x, tilt about y, roll about the optical
//!   axis), each a damped oscillator per unit inertia: θ̈ = −ω₀²θ − 2ζω₀θ̇, ω₀ = 2π·`natural_hz`, ζ ≥ 1
//!   (overdamped: after a push it creeps back without swinging through).
//! - Saccades are a Poisson process of rate `saccade_rate_hz`; each adds an angular-velocity kick
//!   Δθ̇ ~ N(0, σ²) per axis (σ = `impulse_rad_s`). Kicks land at their own times inside a frame.
//! - Integrator: symplectic Euler with implicit damping, substeps from the clock.
//! - Projection: a particle at body-frame offset q sits at P = c + R(θ)q, c = (0, 0, depth). A distant point
//!   source focused on the retina is a cone converging from the pupil to the retina at depth d; an obstacle at
//!   depth z and lateral offset (x, y) shadows the pupil-plane point (x, y)·d/(d − z), and its radius scales
//!   by d/(d − z) (similar triangles). d − z is floored at 1 mm.

use glam::{DMat3, DVec2, DVec3};
use rand_distr::{Distribution, Exp, Normal};

use crate::eye::components::VitreousBody;
use crate::eye::params::VitreousParams;

/// The body's rotation for angles (tilt about x, tilt about y, roll about z): R = R_z · R_y · R_x.
pub fn body_rotation(angles_rad: DVec3) -> DMat3 {
    DMat3::from_rotation_z(angles_rad.z)
        * DMat3::from_rotation_y(angles_rad.y)
        * DMat3::from_rotation_x(angles_rad.x)
}

/// Projects a point at `depth` z (mm behind the pupil) with lateral offset onto the pupil plane, returning
/// the projected offset and the magnification d/(d − z).
pub fn project_to_pupil(point_mm: DVec3, pupil_retina_mm: f64) -> (DVec2, f64) {
    let magnification = pupil_retina_mm / (pupil_retina_mm - point_mm.z).max(1.0);
    (point_mm.truncate() * magnification, magnification)
}

/// The waiting time to the next saccade in s (infinite when the rate is 0).
pub fn next_saccade_wait_s(rng: &mut impl rand::Rng, rate_hz: f64) -> f64 {
    match Exp::new(rate_hz) {
        Ok(exp) if rate_hz > 0.0 => exp.sample(rng),
        _ => f64::INFINITY,
    }
}

/// One substep of length `h` (s) of the body's damped rotation.
pub fn integrate_body(body: &mut VitreousBody, params: &VitreousParams, h: f64) {
    let omega = std::f64::consts::TAU * params.vitreous.natural_hz;
    let damping = 2.0 * params.vitreous.damping_ratio * omega;
    let acc = -omega * omega * body.angles_rad;
    body.angular_velocity_rad_s = (body.angular_velocity_rad_s + h * acc) / (1.0 + damping * h);
    body.angles_rad += h * body.angular_velocity_rad_s;
}

/// Steps the body over one frame of `step_s` seconds that began at `t0_s`, in `substeps` equal substeps,
/// applying every saccade kick that falls due (drawn from `rng`, the saccade stream).
pub fn step_body(
    body: &mut VitreousBody,
    params: &VitreousParams,
    rng: &mut impl rand::Rng,
    t0_s: f64,
    step_s: f64,
    substeps: u32,
) {
    if step_s > 0.0 {
        let h = step_s / f64::from(substeps);
        for s in 1..=substeps {
            let t = t0_s + h * f64::from(s);
            // Saccade kicks due by the end of this substep.
            while body.next_saccade_s <= t {
                let normal = Normal::new(0.0, params.vitreous.impulse_rad_s)
                    .expect("impulse SD is validated >= 0");
                let kick = DVec3::new(normal.sample(rng), normal.sample(rng), normal.sample(rng));
                body.angular_velocity_rad_s += kick;
                body.saccades += 1;
                let wait = next_saccade_wait_s(rng, params.vitreous.saccade_rate_hz);
                body.next_saccade_s += wait;
            }
            integrate_body(body, params, h);
        }
    }
}
