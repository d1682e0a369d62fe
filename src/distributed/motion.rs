//! What a ghost receives from its owner every step: the arrays the integrator's first half reads.

use crate::{Particles, Vec3};
use std::ops::Range;

/// The translational and rotational arrays the integrator's first half reads: position, velocity,
/// acceleration, ω and dω/dt for Verlet; with Gear-5 also the third and fourth derivatives of the
/// position and the second and third of ω.
fn motion_vectors(p: &Particles, gear: bool) -> Vec<&Vec<Vec3>> {
    let mut v = vec![&p.position, &p.velocity, &p.acceleration, &p.omega, &p.omega_d1];
    if gear {
        v.extend([&p.jerk, &p.snap, &p.omega_d2, &p.omega_d3]);
    }
    v
}

/// [`motion_vectors`], writable.
fn motion_vectors_mut(p: &mut Particles, gear: bool) -> Vec<&mut Vec<Vec3>> {
    let Particles { position, velocity, acceleration, omega, omega_d1, jerk, snap, omega_d2, omega_d3, .. } = p;
    let mut v = vec![position, velocity, acceleration, omega, omega_d1];
    if gear {
        v.extend([jerk, snap, omega_d2, omega_d3]);
    }
    v
}

/// The quaternion arrays the first half reads, when orientation is tracked: `q` for Verlet, `q`
/// and its four derivatives for Gear-5.
fn motion_quats(p: &Particles, gear: bool) -> Vec<&Vec<crate::Quat>> {
    p.orientation
        .as_ref()
        .map_or(Vec::new(), |o| if gear { vec![&o.q, &o.q1, &o.q2, &o.q3, &o.q4] } else { vec![&o.q] })
}

/// Values per grain in a motion message.
pub(super) fn motion_len(p: &Particles, gear: bool) -> usize {
    3 * motion_vectors(p, gear).len() + 4 * motion_quats(p, gear).len()
}

/// The motion of grains `idx` ([`motion_vectors`], [`motion_quats`]), array by array, each value
/// as its 8 little-endian bytes (a copy, not a serialisation: the halo's message is read back at
/// memory speed, bit for bit).
pub(super) fn write_motion(p: &Particles, idx: &[usize], gear: bool) -> Vec<u8> {
    let mut out = Vec::with_capacity(8 * idx.len() * motion_len(p, gear));
    for a in motion_vectors(p, gear) {
        for &i in idx {
            for v in [a[i].x, a[i].y, a[i].z] {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    for a in motion_quats(p, gear) {
        for &i in idx {
            for v in [a[i].i, a[i].j, a[i].k, a[i].w] {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    out
}

/// Overwrite the motion of grains `range` with `bytes` ([`write_motion`]'s layout, whose length
/// the caller checked: 8 [`motion_len`] bytes a grain).
pub(super) fn read_motion(p: &mut Particles, range: Range<usize>, gear: bool, bytes: &[u8]) {
    let mut values = bytes.chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")));
    let mut next = || values.next().expect("the length was checked");
    for a in motion_vectors_mut(p, gear) {
        for i in range.clone() {
            a[i] = Vec3::new(next(), next(), next());
        }
    }
    if let Some(o) = &mut p.orientation {
        let quats: Vec<&mut Vec<crate::Quat>> =
            if gear { vec![&mut o.q, &mut o.q1, &mut o.q2, &mut o.q3, &mut o.q4] } else { vec![&mut o.q] };
        for a in quats {
            for i in range.clone() {
                let (x, y, z, w) = (next(), next(), next(), next());
                a[i] = crate::Quat::new(w, x, y, z);
            }
        }
    }
}
