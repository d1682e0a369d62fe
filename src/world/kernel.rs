//! The per-contact kernels of the sweep: a group of grain-grain pair slots in lanes
//! ([`pair_lanes`]: geometry, law, torques, history reset where apart) and one grain-wall slot
//! ([`wall_contact`], its geometry [`wall_geometry`], which the energy ledger reads too).

use super::*;
pub(super) use crate::contact::geometry::{self, LaneBody};

/// What a group of pair slots gives: force on `i` (N), torques on `i` and `j` (N m), per lane.
pub(super) struct LaneOutput<T> {
    pub(super) force: V3<T>,
    pub(super) torque_i: V3<T>,
    pub(super) torque_j: V3<T>,
}

/// Whether the grains of views `a` and `b` touch: [`geometry::touching`] on one lane, computed
/// with the operations of [`geometry::sphere_sphere`] (the same bits, so the same decision).
#[inline(always)]
pub(super) fn touching(a: &GrainView, b: &GrainView) -> bool {
    let v = |x: &Vec3| V3::new(x.x, x.y, x.z);
    geometry::touching((v(&b.x) - v(&a.x)).norm_squared(), a.r + b.r)
}

/// The contacts between the grains `a` and `b` (one pair per lane): the contact geometry
/// ([`geometry::sphere_sphere`]), the law's [`ContactLaw::force_lanes`], the torques, and per lane
/// a zero result and a fresh history where the grains are apart (or coincide). No branches, so
/// four lanes make vector code.
#[inline(always)]
pub(super) fn pair_lanes<T: Lane, L: ContactLaw>(
    law: &L,
    a: &LaneBody<T>,
    b: &LaneBody<T>,
    h: &mut LaneHistory<T>,
    dt: f64,
) -> LaneOutput<T> {
    let c = geometry::sphere_sphere(a, b, law.reads_contact_point_velocity());
    let (g, touching, lever_i, lever_j) = (c.geometry, c.touching, c.lever_i, c.lever_j);
    let normal = g.normal;
    let mut hist = *h;
    let (fn_, ft) = law.force_lanes(&g, &mut hist, dt);
    let force = ft - normal.scale(fn_);
    let arm = normal.cross(&ft);
    let z = V3::zero();
    if L::HAS_HISTORY {
        h.spring = V3::select(touching, &hist.spring, &z);
        h.sliding = touching & hist.sliding;
    }
    LaneOutput {
        force: V3::select(touching, &force, &z),
        torque_i: V3::select(touching, &arm.scale(lever_i), &z),
        torque_j: V3::select(touching, &arm.scale(lever_j), &z),
    }
}

/// The contact between a grain (its packed view) and a static wall, if any; resets the history
/// when apart.
#[inline]
pub(super) fn wall_contact<L: ContactLaw>(
    law: &L,
    a: &GrainView,
    wall: &Option<PreparedShape>,
    hist: &mut TangentialHistory,
    dt: f64,
) -> SlotOut {
    let Some((g, lever)) = wall_geometry(law, a, wall) else {
        if L::HAS_HISTORY {
            *hist = TangentialHistory::NEW;
        }
        return SlotOut::default();
    };
    let cf = law.force(&g, hist, dt);
    SlotOut { force: cf.on_i(&g.normal), torque_i: g.normal.cross(&cf.tangential) * lever, torque_j: Vec3::zeros() }
}

/// The geometry of the contact between a grain (its packed view) and a static wall, and the
/// lever `R − ξ/2` (m) from the grain's centre to the contact point; `None` when apart.
#[inline(always)]
pub(super) fn wall_geometry<L: ContactLaw>(
    law: &L,
    a: &GrainView,
    wall: &Option<PreparedShape>,
) -> Option<(ContactGeometry, f64)> {
    let (shape, c) = wall.and_then(|w| w.contact(&a.x, a.r).map(|c| (w, c)))?;
    let lever = a.r - 0.5 * c.overlap;
    let zero = Vec3::zeros();
    let (rate, vt) = relative_kinematics(&c.normal, lever, 0.0, &a.v, &zero, &a.w, &zero);
    // The grain's material point at the contact relative to the contact point (thesis Fig. 9):
    // its spin about the centre, less the turning of the normal. Only read under that reading.
    let contact_point_velocity = if law.reads_contact_point_velocity() {
        let u = (a.w.cross(&c.normal) - shape.normal_rate(&a.x, &a.v, &c.normal)) * lever;
        u - c.normal * c.normal.dot(&u)
    } else {
        zero
    };
    let g = ContactGeometry {
        normal: c.normal,
        overlap: c.overlap,
        overlap_rate: rate,
        tangential_velocity: vt,
        contact_point_velocity,
        r_eff: c.r_eff,
        m_eff: a.m,
    };
    Some((g, lever))
}
