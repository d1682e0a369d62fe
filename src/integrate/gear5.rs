//! Fifth-order Gear predictor-corrector (thesis section 4.1).
//!
//! Translation: Taylor predictor of `r, r', r'', r''', r''''` (eq. 4.1), then the corrector
//! (eq. 4.2) driven by `Δr'' = r''(forces at the predicted state) − r''_p`.
//!
//! Rotation, two variants:
//! - spheres without orientation: the world-frame `ω` is the first derivative of a rotation angle
//!   that is never needed, so `ω, ω', ω'', ω'''` go through the same scheme with `Δω' = T/I − ω'_p`;
//! - tracked orientation: the quaternion and its four derivatives go through the scheme on their four
//!   components (eq. 4.8-4.12): `ω_body = 2 vec(q* q')` (eq. 4.9), Euler's equations in the body frame
//!   (eq. 4.11), `q'' = ½ q (−2|q'|², ω'_body)` (eq. 4.12), and `q` renormalised after every step.

use super::GearCoefficients;
use crate::{Particles, ParticlesChunk, Quat, Vec3};
use nalgebra::UnitQuaternion;
use rayon::prelude::*;

const PAR_MIN: usize = 512;

/// Taylor predictor (eq. 4.1) for one value and its four derivatives.
#[inline]
fn taylor<T>(x: &mut T, x1: &mut T, x2: &mut T, x3: &mut T, x4: &T, dt: f64)
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Mul<f64, Output = T>,
{
    let (h, h2, h3, h4) = (dt, dt * dt / 2.0, dt * dt * dt / 6.0, dt * dt * dt * dt / 24.0);
    *x = *x + *x1 * h + *x2 * h2 + *x3 * h3 + *x4 * h4;
    *x1 = *x1 + *x2 * h + *x3 * h2 + *x4 * h3;
    *x2 = *x2 + *x3 * h + *x4 * h2;
    *x3 = *x3 + *x4 * h;
}

/// Predict every grain's state at `t + dt` (eq. 4.1); with tracked orientation also the quaternion,
/// and `ω` (world) recomputed from the predicted quaternion (eq. 4.9) for the force evaluation.
pub fn predict(p: &mut Particles, dt: f64) {
    p.chunks_mut(PAR_MIN).for_each(|mut c| predict_chunk(&mut c, dt));
}

/// [`predict`] for the grains of one chunk.
#[inline(always)]
pub fn predict_chunk(c: &mut ParticlesChunk, dt: f64) {
    for i in 0..c.len() {
        taylor(&mut c.position[i], &mut c.velocity[i], &mut c.acceleration[i], &mut c.jerk[i], &c.snap[i], dt);
    }
    match &mut c.orientation {
        None => {
            // ω is the first derivative of an unused angle: predict ω, ω', ω'' with ω''' as the top value.
            let (h, h2, h3) = (dt, dt * dt / 2.0, dt * dt * dt / 6.0);
            for i in 0..c.omega.len() {
                let (w, w1, w2, w3) = (&mut c.omega[i], &mut c.omega_d1[i], &mut c.omega_d2[i], &c.omega_d3[i]);
                *w += *w1 * h + *w2 * h2 + *w3 * h3;
                *w1 += *w2 * h + *w3 * h2;
                *w2 += *w3 * h;
            }
        }
        Some(o) => {
            for i in 0..o.q.len() {
                taylor(&mut o.q[i], &mut o.q1[i], &mut o.q2[i], &mut o.q3[i], &o.q4[i], dt);
                c.omega[i] = world_omega(&o.q[i], &o.q1[i]);
            }
        }
    }
}

/// World-frame angular velocity from a quaternion and its derivative: `ω_body = 2 vec(q* q')`
/// (eq. 4.9), rotated to the world frame by `q` (eq. 4.7). `q` need not be exactly unit.
#[inline]
pub fn world_omega(q: &Quat, q1: &Quat) -> Vec3 {
    let n2 = q.norm_squared();
    let wb = (q.conjugate() * q1).vector() * (2.0 / n2);
    UnitQuaternion::new_unchecked(*q / n2.sqrt()).transform_vector(&wb)
}

/// Correct every grain's state with the forces and torques at the predicted state (eq. 4.2).
/// `gravity` (m/s²) is added to `force/m`.
pub fn correct(p: &mut Particles, coefficients: &GearCoefficients, gravity: Vec3, dt: f64) {
    let m = coefficients.multipliers(dt);
    p.chunks_mut(PAR_MIN).for_each(|mut c| correct_chunk(&mut c, &m, gravity));
}

/// [`correct`] for the grains of one chunk, with the multipliers `m` of
/// [`GearCoefficients::multipliers`] at the step's `dt`.
#[inline(always)]
pub fn correct_chunk(c: &mut ParticlesChunk, m: &[f64; 5], gravity: Vec3) {
    for i in 0..c.len() {
        let delta = c.force[i] / c.mass[i] + gravity - c.acceleration[i];
        c.position[i] += delta * m[0];
        c.velocity[i] += delta * m[1];
        c.acceleration[i] += delta * m[2];
        c.jerk[i] += delta * m[3];
        c.snap[i] += delta * m[4];
    }
    match &mut c.orientation {
        None => {
            for i in 0..c.omega.len() {
                // Isotropic inertia: ω' = T/I in the world frame.
                let delta = c.torque[i] / c.inertia[i].x - c.omega_d1[i];
                c.omega[i] += delta * m[1];
                c.omega_d1[i] += delta * m[2];
                c.omega_d2[i] += delta * m[3];
                c.omega_d3[i] += delta * m[4];
            }
        }
        Some(o) => {
            for i in 0..o.q.len() {
                let (q, q1) = (&mut o.q[i], &mut o.q1[i]);
                let q2_target = quaternion_acceleration(q, q1, &c.torque[i], &c.inertia[i]);
                let delta = q2_target - o.q2[i];
                *q += delta * m[0];
                *q1 += delta * m[1];
                o.q2[i] += delta * m[2];
                o.q3[i] += delta * m[3];
                o.q4[i] += delta * m[4];
                // Renormalise (thesis 4.1.1) and keep q' tangent to the unit sphere (q·q' = 0).
                *q = q.normalize();
                *q1 -= *q * q.dot(q1);
                c.omega[i] = world_omega(q, q1);
            }
        }
    }
}

/// `q''` from the torque: Euler's equations in the body frame (eq. 4.10-4.11) turned into the
/// quaternion second derivative (eq. 4.12), `q'' = ½ q (−2|q'|², ω'_body)`.
/// `torque_world` (N m), `inertia` principal moments (kg m²).
#[inline]
pub fn quaternion_acceleration(q: &Quat, q1: &Quat, torque_world: &Vec3, inertia: &Vec3) -> Quat {
    let n2 = q.norm_squared();
    let unit = UnitQuaternion::new_unchecked(*q / n2.sqrt());
    let wb: Vec3 = (q.conjugate() * q1).vector() * (2.0 / n2);
    let tb = unit.inverse_transform_vector(torque_world);
    let wdot = Vec3::new(
        (tb.x + (inertia.y - inertia.z) * wb.y * wb.z) / inertia.x,
        (tb.y + (inertia.z - inertia.x) * wb.z * wb.x) / inertia.y,
        (tb.z + (inertia.x - inertia.y) * wb.x * wb.y) / inertia.z,
    );
    q * Quat::from_parts(-2.0 * q1.norm_squared(), wdot) * 0.5
}

/// Set the second derivatives from the current forces (used once before the first step so that
/// the predictor starts from the true acceleration).
pub fn initialise_accelerations(p: &mut Particles, gravity: Vec3) {
    for i in 0..p.len() {
        p.acceleration[i] = p.force[i] / p.mass[i] + gravity;
        match &mut p.orientation {
            None => p.omega_d1[i] = p.torque[i] / p.inertia[i].x,
            Some(o) => o.q2[i] = quaternion_acceleration(&o.q[i], &o.q1[i], &p.torque[i], &p.inertia[i]),
        }
    }
}
