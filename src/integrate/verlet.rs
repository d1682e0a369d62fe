//! Velocity Verlet (kick-drift-kick), as LIGGGHTS' `fix nve/sphere`:
//! `v ← v + ½Δt a; x ← x + Δt v; ω ← ω + ½Δt T/I`, forces at the new positions and half-step
//! velocities, then `v ← v + ½Δt a_new; ω ← ω + ½Δt T_new/I`.
//!
//! Rotation is for isotropic inertia (spheres); when orientation is tracked the quaternion is
//! advanced by the exact rotation of angle `|ω| Δt` about the half-step `ω`.

use crate::{Particles, ParticlesChunk, Quat, Vec3};
use nalgebra::UnitQuaternion;
use rayon::prelude::*;

const PAR_MIN: usize = 512;

/// The first half: kick by the stored accelerations, drift the positions (and orientations).
pub fn first_half(p: &mut Particles, dt: f64) {
    p.chunks_mut(PAR_MIN).for_each(|mut c| first_half_chunk(&mut c, dt));
}

/// [`first_half`] for the grains of one chunk.
#[inline(always)]
pub fn first_half_chunk(c: &mut ParticlesChunk, dt: f64) {
    let half = 0.5 * dt;
    for i in 0..c.len() {
        c.velocity[i] += c.acceleration[i] * half;
        c.position[i] += c.velocity[i] * dt;
        c.omega[i] += c.omega_d1[i] * half;
    }
    if let Some(o) = &mut c.orientation {
        for (q, w) in o.q.iter_mut().zip(c.omega.iter()) {
            let rot = UnitQuaternion::from_scaled_axis(w * dt);
            *q = (rot.into_inner() * *q).normalize();
        }
    }
}

/// The second half: new accelerations from the forces, second kick.
pub fn second_half(p: &mut Particles, gravity: Vec3, dt: f64) {
    p.chunks_mut(PAR_MIN).for_each(|mut c| second_half_chunk(&mut c, gravity, dt));
}

/// [`second_half`] for the grains of one chunk.
#[inline(always)]
pub fn second_half_chunk(c: &mut ParticlesChunk, gravity: Vec3, dt: f64) {
    let half = 0.5 * dt;
    for i in 0..c.len() {
        c.acceleration[i] = c.force[i] / c.mass[i] + gravity;
        c.velocity[i] += c.acceleration[i] * half;
        c.omega_d1[i] = c.torque[i] / c.inertia[i].x;
        c.omega[i] += c.omega_d1[i] * half;
    }
    if let Some(o) = &mut c.orientation {
        // Keep q' consistent for outputs: q' = ½ (0, ω_world) q.
        for ((q1, q), w) in o.q1.iter_mut().zip(o.q.iter()).zip(c.omega.iter()) {
            *q1 = Quat::from_imag(*w) * *q * 0.5;
        }
    }
}
