//! The per-contact kernels of the sweep: a group of grain-grain pair slots in lanes
//! ([`pair_lanes`]: geometry, law, torques, history reset where apart) and one grain-wall slot
//! ([`wall_contact`]).

use super::*;

/// The other grains of a group of pair slots, in lanes.
#[derive(Clone, Copy, Default)]
pub(super) struct LaneInput<T> {
    pub(super) x: V3<T>,
    pub(super) r: T,
    pub(super) v: V3<T>,
    pub(super) m: T,
    pub(super) w: V3<T>,
}

/// What a group of pair slots gives: force on `i` (N), torques on `i` and `j` (N m), per lane.
pub(super) struct LaneOutput<T> {
    pub(super) force: V3<T>,
    pub(super) torque_i: V3<T>,
    pub(super) torque_j: V3<T>,
}

/// Whether grains whose centres are `dist2` (m²) apart and whose radii sum to `sum` (m) touch,
/// per lane: closer than the sum of the radii and not at the same point. One formula for the
/// sweep's sorting of slots and the kernel, so that both decide alike.
#[inline(always)]
pub(super) fn touching_lanes<T: Lane>(dist2: T, sum: T) -> T::Mask {
    dist2.lt(sum * sum) & !dist2.eq(T::splat(0.0))
}

/// Whether the grains of views `a` and `b` touch: [`touching_lanes`] on one lane, computed with
/// the operations of [`pair_lanes`] (the same bits, so the same decision).
#[inline(always)]
pub(super) fn touching(a: &GrainView, b: &GrainView) -> bool {
    let v = |x: &Vec3| V3::new(x.x, x.y, x.z);
    touching_lanes((v(&b.x) - v(&a.x)).norm_squared(), a.r + b.r)
}

/// The contacts between the grains `a` and `b` (one pair per lane): the contact
/// geometry (normal from a reciprocal of the distance, the contact point at `R − ξ/2` from
/// each centre), the law's [`ContactLaw::force_lanes`], and per lane a zero result and a fresh
/// history where the grains are apart (or coincide). No branches, so four lanes make vector code.
#[inline(always)]
pub(super) fn pair_lanes<T: Lane, L: ContactLaw>(
    law: &L,
    a: &LaneInput<T>,
    b: &LaneInput<T>,
    h: &mut LaneHistory<T>,
    dt: f64,
) -> LaneOutput<T> {
    let d = b.x - a.x;
    let ri = a.r;
    let sum = ri + b.r;
    let dist2 = d.norm_squared();
    let touching = touching_lanes(dist2, sum);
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
    let g = LaneGeometry {
        normal,
        overlap,
        overlap_rate: rate,
        tangential_velocity: vt,
        // The pair's contact-point spring rate is v_t/2 (ContactGeometry::pair).
        contact_point_velocity: if law.reads_contact_point_velocity() { vt.scale(T::splat(0.5)) } else { vt },
        r_eff: ri * b.r / sum,
        m_eff: mi * b.m / (mi + b.m),
    };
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
    let Some((shape, c)) = wall.and_then(|w| w.contact(&a.x, a.r).map(|c| (w, c))) else {
        if L::HAS_HISTORY {
            *hist = TangentialHistory::NEW;
        }
        return SlotOut::default();
    };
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
    let cf = law.force(&g, hist, dt);
    SlotOut { force: cf.on_i(&c.normal), torque_i: c.normal.cross(&cf.tangential) * lever, torque_j: zero }
}
