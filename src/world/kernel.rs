//! The per-contact kernels of the sweep: a group of grain-grain pair slots in lanes
//! ([`pair_lanes`]: geometry, law, torques, history reset where apart) and one grain-wall slot
//! ([`wall_contact`], its geometry [`wall_geometry`], which the energy ledger reads too).

use super::*;
pub(super) use crate::contact::geometry::{self, LaneBody};
use crate::contact::lanes::LaneGeometry;
use crate::contact::rolling::{RollingInput, RollingKind, RollingParams};

/// The moment of inertia about the contact point of two solid spheres, `1/I_r = Σ 1/(1.4 m R²)`
/// (kg m², `I + m R² = 1.4 m R²`), per lane ([`crate::contact::rolling`]).
#[inline(always)]
fn contact_inertia<T: Lane>(a: &LaneBody<T>, b: &LaneBody<T>) -> T {
    let ia = T::splat(1.4) * a.m * a.r * a.r;
    let ib = T::splat(1.4) * b.m * b.r * b.r;
    ia * ib / (ia + ib)
}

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
/// ([`geometry::sphere_sphere`]), the law's [`ContactLaw::force_lanes`], the torques (with the
/// rolling resistance `R` of parameters `rolling`, its spring `spring` in N m), and per lane a
/// zero result and a fresh history where the grains are apart (or coincide). No branches, so four
/// lanes make vector code.
#[inline(always)]
pub(super) fn pair_lanes<T: Lane, L: ContactLaw, R: RollingKind>(
    law: &L,
    rolling: &RollingParams,
    a: &LaneBody<T>,
    b: &LaneBody<T>,
    h: &mut LaneHistory<T>,
    spring: &mut V3<T>,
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
    let (mut torque_i, mut torque_j) = (arm.scale(lever_i), arm.scale(lever_j));
    if R::ACTIVE {
        let mut s = *spring;
        let m = pair_rolling::<T, L, R>(law, rolling, a, b, &g, fn_, &mut s, dt);
        torque_i = torque_i + m;
        torque_j = torque_j - m;
        if R::SPRING {
            *spring = V3::select(touching, &s, &z);
        }
    }
    LaneOutput {
        force: V3::select(touching, &force, &z),
        torque_i: V3::select(touching, &torque_i, &z),
        torque_j: V3::select(touching, &torque_j, &z),
    }
}

/// The rolling-resistance torque on `i` (N m) of the pair contact of `a` and `b` with geometry `g`
/// and normal force `fn_` (N), its spring `spring` (N m) updated ([`crate::contact::rolling`]).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn pair_rolling<T: Lane, L: ContactLaw, R: RollingKind>(
    law: &L,
    rolling: &RollingParams,
    a: &LaneBody<T>,
    b: &LaneBody<T>,
    g: &LaneGeometry<T>,
    fn_: T,
    spring: &mut V3<T>,
    dt: f64,
) -> V3<T> {
    let k_n = law.normal_stiffness_lanes(g.r_eff, g.overlap);
    let input = RollingInput {
        normal: &g.normal,
        omega: a.w - b.w,
        r_eff: g.r_eff,
        stiffness: k_n,
        tangential_stiffness: if R::SPRING {
            law.tangential_stiffness_lanes(g.r_eff, g.overlap)
        } else {
            T::splat(0.0)
        },
        elastic_force: k_n * g.overlap,
        normal_force: fn_,
        inertia: if R::SPRING { contact_inertia(a, b) } else { T::splat(0.0) },
    };
    R::torque(rolling, &input, spring, dt)
}

/// The rolling-resistance torque on grain `a` (N m) of its wall contact of geometry `g` and normal
/// force `fn_` (N): [`pair_rolling`] with `ω_j = 0` and `I_r = 1.4 m R²`.
#[inline]
pub(super) fn wall_rolling<L: ContactLaw, R: RollingKind>(
    law: &L,
    rolling: &RollingParams,
    a: &GrainView,
    g: &ContactGeometry,
    fn_: f64,
    spring: &mut Vec3,
    dt: f64,
) -> Vec3 {
    let k_n = law.normal_stiffness_lanes(g.r_eff, g.overlap);
    let inertia = 1.4 * a.m * a.r * a.r;
    crate::contact::rolling::torque::<R>(
        rolling,
        &g.normal,
        &a.w,
        g.r_eff,
        (k_n, if R::SPRING { law.tangential_stiffness_lanes(g.r_eff, g.overlap) } else { 0.0 }),
        (k_n * g.overlap, fn_),
        inertia,
        spring,
        dt,
    )
}

/// The contact between a grain (its packed view) and a static wall, if any, with the rolling
/// resistance `R` of parameters `rolling` (its spring `spring`, N m; `ω_j = 0`,
/// `I_r = 1.4 m R²`); resets the histories when apart.
#[inline]
pub(super) fn wall_contact<L: ContactLaw, R: RollingKind>(
    law: &L,
    rolling: &RollingParams,
    a: &GrainView,
    wall: &Option<PreparedShape>,
    hist: &mut TangentialHistory,
    spring: &mut Vec3,
    dt: f64,
) -> SlotOut {
    let Some((g, lever)) = wall_geometry(law, a, wall) else {
        if L::HAS_HISTORY {
            *hist = TangentialHistory::NEW;
        }
        if R::SPRING {
            *spring = Vec3::zeros();
        }
        return SlotOut::default();
    };
    let cf = law.force(&g, hist, dt);
    let mut torque_i = g.normal.cross(&cf.tangential) * lever;
    if R::ACTIVE {
        torque_i += wall_rolling::<L, R>(law, rolling, a, &g, cf.normal, spring, dt);
    }
    SlotOut { force: cf.on_i(&g.normal), torque_i, torque_j: Vec3::zeros() }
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
