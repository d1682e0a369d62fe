//! Contact geometry: where two bodies touch, and how fast their surfaces move there, as pure
//! functions shared by the pair sweep, the grain-wall contacts and the tests.
//!
//! - sphere-sphere, over lanes ([`super::lanes`]): the pair sweep runs four pairs at a time, the
//!   tests one `f64` lane ([`sphere_sphere`], [`touching`]);
//! - sphere-wall ([`wall`]): plane, disc, cone frustum, the orifice edge and the cylinder, each a
//!   prepared shape with its `contact`, `gap` and `normal_rate`;
//! - the kinematics at the contact point, for both: [`relative_kinematics`].
//!
//! The contact point lies at `a_i = R_i − ξ/2` from `i` and `a_j = R_j − ξ/2` from `j`, so that
//! `a_i + a_j` equals the centre distance and the torques conserve angular momentum exactly.

pub mod wall;

use super::lanes::{Lane, LaneGeometry, V3};
use crate::Vec3;

/// A sphere in lanes: centre (m), radius (m), velocity (m/s), mass (kg), angular velocity (rad/s).
#[derive(Clone, Copy, Default)]
pub struct LaneBody<T> {
    /// Centre (m).
    pub x: V3<T>,
    /// Radius (m).
    pub r: T,
    /// Velocity (m/s).
    pub v: V3<T>,
    /// Mass (kg).
    pub m: T,
    /// Angular velocity (rad/s).
    pub w: V3<T>,
}

/// The contact of two spheres in lanes ([`sphere_sphere`]).
pub struct PairContact<T: Lane> {
    /// What the law reads: normal from `i` towards `j`, overlap, rates, `R*`, `m*`.
    pub geometry: LaneGeometry<T>,
    /// The spheres touch ([`touching`]); elsewhere the geometry is garbage to discard.
    pub touching: T::Mask,
    /// Distance from `i`'s centre to the contact point, `R_i − ξ/2` (m).
    pub lever_i: T,
    /// Distance from `j`'s centre to the contact point, `R_j − ξ/2` (m).
    pub lever_j: T,
}

/// Whether spheres whose centres are `dist2` (m²) apart and whose radii sum to `sum` (m) touch,
/// per lane: closer than the sum of the radii and not at the same point. One formula for the
/// sweep's sorting of slots and for [`sphere_sphere`], so that both decide alike.
#[inline(always)]
pub fn touching<T: Lane>(dist2: T, sum: T) -> T::Mask {
    dist2.lt(sum * sum) & !dist2.eq(T::splat(0.0))
}

/// The contact of spheres `a` and `b`, one pair per lane, without branches: the unit normal from
/// a reciprocal of the distance, the overlap `ξ = R_a + R_b − |x_b − x_a|`, the levers
/// `R − ξ/2`, the overlap rate and the tangential velocity of [`relative_kinematics`], `R*`, `m*`,
/// and the contact-point spring rate `v_t/2` (the mean of the two grains' one-sided springs,
/// [`super::ContactGeometry::pair`]) when `contact_point_rate` (else `v_t`, unread).
#[inline(always)]
pub fn sphere_sphere<T: Lane>(a: &LaneBody<T>, b: &LaneBody<T>, contact_point_rate: bool) -> PairContact<T> {
    let d = b.x - a.x;
    let ri = a.r;
    let sum = ri + b.r;
    let dist2 = d.norm_squared();
    let touching = touching(dist2, sum);
    let dist = dist2.sqrt();
    let normal = d.scale(T::splat(1.0) / dist);
    let overlap = sum - dist;
    let half = T::splat(0.5) * overlap;
    let (lever_i, lever_j) = (ri - half, b.r - half);
    let (vi, wi) = (a.v, a.w);
    let v_rel = (vi - b.v) + (wi.scale(lever_i) + b.w.scale(lever_j)).cross(&normal);
    let rate = v_rel.dot(&normal);
    let vt = v_rel - normal.scale(rate);
    let mi = a.m;
    let geometry = LaneGeometry {
        normal,
        overlap,
        overlap_rate: rate,
        tangential_velocity: vt,
        contact_point_velocity: if contact_point_rate { vt.scale(T::splat(0.5)) } else { vt },
        r_eff: ri * b.r / sum,
        m_eff: mi * b.m / (mi + b.m),
    };
    PairContact { geometry, touching, lever_i, lever_j }
}

/// The relative kinematics of a contact between `i` and `j` along the unit `normal` (from `i`
/// towards `j`), with the contact point `lever_i` (m) from `i`'s centre and `lever_j` (m) from
/// `j`'s: overlap rate `ξ̇ = (v_i − v_j)·n` (m/s) and the tangential velocity of `i`'s surface
/// relative to `j`'s there (m/s). A wall is a `j` at rest with lever 0.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn relative_kinematics(
    normal: &Vec3,
    lever_i: f64,
    lever_j: f64,
    v_i: &Vec3,
    v_j: &Vec3,
    omega_i: &Vec3,
    omega_j: &Vec3,
) -> (f64, Vec3) {
    let v_rel = (v_i - v_j) + (omega_i * lever_i + omega_j * lever_j).cross(normal);
    let vn = v_rel.dot(normal);
    (vn, v_rel - normal * vn)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`sphere_sphere`] on one lane gives the overlap, levers, normal and the rates of
    /// [`relative_kinematics`] for two spheres at known positions (to 1e-15 relative), and two
    /// coincident or separated spheres are not touching.
    #[test]
    fn sphere_sphere_matches_the_scalar_kinematics() {
        let body = |x: Vec3, r: f64, v: Vec3, w: Vec3| LaneBody::<f64> {
            x: V3::splat(&x),
            r,
            v: V3::splat(&v),
            m: 4e-3,
            w: V3::splat(&w),
        };
        let (xa, xb) = (Vec3::new(0.0, 0.0, 0.0), Vec3::new(6e-3, 8e-3, 0.0));
        let (va, vb, wa, wb) =
            (Vec3::new(0.1, -0.2, 0.3), Vec3::new(-0.3, 0.1, 0.0), Vec3::new(5.0, 0.0, -2.0), Vec3::new(1.0, 3.0, 4.0));
        let c = sphere_sphere(&body(xa, 5.1e-3, va, wa), &body(xb, 5.0e-3, vb, wb), true);
        assert!(c.touching);
        let overlap = 10.1e-3 - 10e-3;
        assert!((c.geometry.overlap - overlap).abs() < 1e-15);
        let n = Vec3::new(0.6, 0.8, 0.0);
        assert!((c.geometry.normal.get(0) - n).norm() < 1e-15);
        let (li, lj) = (5.1e-3 - overlap / 2.0, 5.0e-3 - overlap / 2.0);
        assert!((c.lever_i - li).abs() < 1e-17 && (c.lever_j - lj).abs() < 1e-17);
        let (rate, vt) = relative_kinematics(&n, li, lj, &va, &vb, &wa, &wb);
        assert!((c.geometry.overlap_rate - rate).abs() < 1e-15);
        assert!((c.geometry.tangential_velocity.get(0) - vt).norm() < 1e-15);
        assert!((c.geometry.contact_point_velocity.get(0) - vt * 0.5).norm() < 1e-15);
        let apart = sphere_sphere(&body(xa, 4e-3, va, wa), &body(xb, 4e-3, vb, wb), false);
        assert!(!apart.touching);
        let same = sphere_sphere(&body(xa, 4e-3, va, wa), &body(xa, 4e-3, vb, wb), false);
        assert!(!same.touching, "coincident centres are no contact");
    }
}
