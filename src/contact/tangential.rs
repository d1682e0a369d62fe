//! Tangential (friction) force laws with their history, each a pure function.
//!
//! The tangential spring `ζ` (m) is kept in the **world frame** and carried from step to step in a
//! [`TangentialHistory`]; a spring stored in a rotating basis would silently rotate the friction
//! force. Each law first brings the spring into the current tangent plane, then integrates the
//! relative tangential velocity at the contact point, then applies the Coulomb limit.
//!
//! Conventions: `normal` is the unit vector from grain `i` towards grain `j` (or the wall);
//! `tangential_velocity` is the velocity of `i`'s surface relative to `j`'s at the contact point,
//! projected on the tangent plane (m/s); the returned force (N) acts on `i` (and `−F` on `j`).

use crate::Vec3;
use crate::contact::lanes::{Lane, LaneHistory, SLIDING_WORD, V3};
use serde::{Deserialize, Serialize};

/// What a tangential law remembers between steps for one contact.
///
/// Laid out as four 8-byte words, `[ζx, ζy, ζz, sliding]`, the last one the flag's byte and seven
/// zero bytes, so that the contact sweep loads and stores four histories with one 4×4 transpose
/// in vector registers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[repr(C, align(32))]
pub struct TangentialHistory {
    /// The tangential spring elongation `ζ` in the world frame (m).
    pub spring: Vec3,
    /// True while the contact slides (dynamic regime); it then stays sliding as long as the
    /// trial force exceeds the dynamic limit `μ_d F_n`.
    pub sliding: bool,
    /// Always zero: makes the four words initialised (not serialised).
    #[serde(skip)]
    pad: [u8; 7],
}

// Four words: repr(C), Vec3 is repr(C) [f64; 3], then the flag and its seven zero bytes.
const _: () = assert!(std::mem::size_of::<TangentialHistory>() == 32);

impl TangentialHistory {
    /// A fresh history, as created on first touch.
    pub const NEW: Self = Self::new(Vec3::new(0.0, 0.0, 0.0), false);

    /// The history of spring `spring` (m, world frame) and sliding state `sliding`.
    pub const fn new(spring: Vec3, sliding: bool) -> Self {
        Self { spring, sliding, pad: [0; 7] }
    }

    /// The four words: the spring's components, then the flag as the bits of an `f64`
    /// ([`SLIDING_WORD`] or 0).
    #[inline(always)]
    pub(crate) fn words(&self) -> &[f64; 4] {
        // SAFETY: 32 initialised bytes (the padding is a zero field), 32-aligned; any bits are an f64.
        unsafe { &*(self as *const Self as *const [f64; 4]) }
    }

    /// Set from four words as [`Self::words`] gives them.
    ///
    /// # Safety
    /// The last word's bits are [`SLIDING_WORD`] or 0 (they become the flag's byte and its zero
    /// padding).
    #[inline(always)]
    pub(crate) unsafe fn set_words(&mut self, w: [f64; 4]) {
        debug_assert!(matches!(w[3].to_bits(), 0 | SLIDING_WORD), "a sliding word {:#x}", w[3].to_bits());
        // SAFETY: as for `words`; the flag byte is 0 or 1 and the padding 0 (the caller's word).
        unsafe { *(self as *mut Self as *mut [f64; 4]) = w };
    }
}

/// Parameters of the Cundall-Strack tangential spring with static and dynamic friction after
/// Luding (thesis eq. 4.16-4.18; Luding, Granular Matter 10, 235, 2008).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CundallStrackLuding {
    /// Static friction coefficient `μ_s` (dimensionless).
    pub mu_static: f64,
    /// Dynamic friction coefficient `μ_d ≤ μ_s` (dimensionless).
    pub mu_dynamic: f64,
    /// Spring stiffness `k_t` (N/m); the thesis uses 100 N/m and 1e5 N/m.
    pub stiffness: f64,
    /// Tangential damping `γ_t` (kg/s); the thesis uses 0.1 kg/s.
    pub damping: f64,
    /// When a sliding contact sticks again and where its spring is held while it slides: the
    /// thesis' eq. 4.18 leaves both open ([`SlipRule`]).
    pub slip: SlipRule,
    /// How the spring is brought into the current tangent plane ([`SpringRotation`]).
    pub rotation: SpringRotation,
    /// Which two points the spring joins, so which velocity it integrates ([`SpringReference`]).
    pub reference: SpringReference,
}

impl CundallStrackLuding {
    /// No friction (μ_s = μ_d = 0, k_t = 1 N/m, γ_t = 0), with the default readings: for tests
    /// against formulas for smooth spheres.
    pub const FRICTIONLESS: Self = Self {
        mu_static: 0.0,
        mu_dynamic: 0.0,
        stiffness: 1.0,
        damping: 0.0,
        slip: SlipRule::Hysteresis,
        rotation: SpringRotation::KeepLength,
        reference: SpringReference::Relative,
    };
}

/// Readings of the switch between the static and the dynamic regime of thesis eq. 4.18. The
/// thesis states the test `F_s > μ_s F_n` and the sliding force `μ_d F_n` (eq. 4.16), not which
/// test a contact already sliding passes, nor the spring's length while it slides.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SlipRule {
    /// Luding 2008 (sect. 2.2.2), the thesis' stated source: a contact slips when `|F_s| > μ_s F_n`,
    /// slides at `μ_d F_n` with the spring reset to that force, and sticks again once
    /// `|F_s| ≤ μ_d F_n`. The default.
    #[default]
    Hysteresis,
    /// Eq. 4.18 read literally at every step: the test is always `|F_s| ≤ μ_s F_n`; a slipping
    /// contact gets `μ_d F_n` and its spring reset to that force, so it sticks again at the next
    /// step and its force climbs back to `μ_s F_n` (a mean friction between `μ_d` and `μ_s`).
    ResetToDynamic,
    /// The test is always `|F_s| ≤ μ_s F_n`; a slipping contact gets `μ_d F_n`, and its spring is held
    /// at the static limit, `|ζ| = μ_s F_n / k_t` (the cap of thesis sect. 4.3's estimate of k_t).
    CapAtStatic,
}

/// How the spring of the last step is brought into the current tangent plane.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpringRotation {
    /// Rotated with the contact, its length kept (Luding 2008, sect. 2.2). The default.
    #[default]
    KeepLength,
    /// Projected on the plane, its normal part dropped (as LIGGGHTS does): the spring shortens as
    /// the contact rolls.
    Project,
}

/// Which two points the tangential spring joins (thesis §4.2.2, Fig. 9), so which velocity it
/// integrates. The damping term of eq. 4.17 always uses the relative tangential velocity `v_t`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpringReference {
    /// Luding 2008 (sect. 2.2), the thesis' stated source: the spring joins the material points of
    /// the two bodies that touched first, so it integrates the relative tangential velocity at the
    /// contact, `v_t = (v_i − v_j + a_i ω_i × n + a_j ω_j × n)_t`. The default.
    #[default]
    Relative,
    /// Thesis Fig. 9 read literally: the spring joins the material point A of the grain that touched
    /// first to the current contact point B. It integrates
    /// `u_i = a_i (ω_i × n − ṅ)_t` (A moves with the grain's spin about its centre, B with the normal),
    /// so a grain that slides without turning does not stretch it and a grain that rolls does.
    /// At a static wall the grain's `u_i` is used as it is (the wall takes the reaction). Between two
    /// grains, each sees its own spring, `u_i` and `u_j`, and two forces from them would not be
    /// equal and opposite; the pair gets the mean of the two, whose rate is
    /// `(u_i − u_j)/2 = v_t/2` (because `a_i + a_j = |x_j − x_i|`), the only single force per
    /// contact that keeps Newton's third law.
    ContactPoint,
}

/// Bring a world-frame spring into the tangent plane of `normal`, keeping its length
/// (the rotation of the spring with the contact, Luding 2008, sect. 2.2).
#[inline]
pub fn rotate_into_plane(spring: Vec3, normal: &Vec3) -> Vec3 {
    rotate_into_plane_lanes(V3::<f64>::splat(&spring), &V3::splat(normal)).get(0)
}

/// A contact's history as one `f64` lane.
#[inline(always)]
pub fn one_lane(h: &TangentialHistory) -> LaneHistory<f64> {
    LaneHistory { spring: V3::splat(&h.spring), sliding: h.sliding }
}

/// Store one `f64` lane of history back into a contact's history.
#[inline(always)]
pub fn store_lane(lane: &LaneHistory<f64>, h: &mut TangentialHistory) {
    h.spring = lane.spring.get(0);
    h.sliding = lane.sliding;
}

/// Cundall-Strack tangential force after Luding with static and dynamic friction (N), thesis
/// eq. 4.16-4.18.
///
/// - trial static force `F_s = −k_t ζ − γ_t v_t` (eq. 4.17), with `ζ ← rot(ζ) + v_t Δt` (`rot` per
///   [`SpringRotation`]);
/// - sticking (`|F_s| ≤ μ F_n`, eq. 4.18): `F_t = F_s`;
/// - sliding: `F_t = μ_d F_n t̂` with `t̂ = F_s/|F_s|` (eq. 4.16), and the spring set to the length
///   consistent with the force `μ' F_n t̂`, `ζ = −(μ' F_n t̂ + γ_t v_t)/k_t` (Luding 2008, eq. 21).
///
/// With the default [`SlipRule::Hysteresis`], `μ = μ_s` while sticking and `μ_d` while sliding, and
/// `μ' = μ_d`: a sliding contact stays sliding while `|F_s| > μ_d F_n`, and without this
/// hysteresis the reset spring would re-stick at once and a steadily sliding contact would feel a
/// mean friction between `μ_d` and `μ_s` instead of `μ_d` (see `docs/model.md`).
/// [`SlipRule::ResetToDynamic`] is that reading (`μ = μ_s`, `μ' = μ_d`), [`SlipRule::CapAtStatic`]
/// holds the spring at the static limit (`μ = μ' = μ_s`).
///
/// `spring_rate`: the velocity the spring integrates (m/s), `tangential_velocity` under
/// [`SpringReference::Relative`] (the caller picks it, [`crate::contact::ThesisContact`]);
/// `normal_force`: `F_n ≥ 0` (N); `dt`: time step (s); `history` is updated in place.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn cundall_strack_luding(
    p: &CundallStrackLuding,
    normal: &Vec3,
    tangential_velocity: &Vec3,
    spring_rate: &Vec3,
    normal_force: f64,
    dt: f64,
    history: &mut TangentialHistory,
) -> Vec3 {
    let mut h = one_lane(history);
    let (n, vt, rate) = (V3::splat(normal), V3::splat(tangential_velocity), V3::splat(spring_rate));
    let force = cundall_strack_luding_lanes(p, &n, &vt, &rate, normal_force, dt, &mut h);
    store_lane(&h, history);
    force.get(0)
}

/// The LIGGGHTS 3.8 `tangential history` force (N), from its documentation of `pair gran`:
///
/// - the shear spring integrates the tangential velocity, `s ← s + v_t Δt`, and is then projected on
///   the tangent plane **without** restoring its length, `s ← s − n (n·s)`;
/// - `F_t = −k_t s − γ_t v_t`;
/// - if `|k_t s| > μ |F_n|` the force is capped, `F_t = −μ |F_n| s/|s|` (no damping while sliding),
///   and the spring shortened to `s = −F_t/k_t`.
///
/// `stiffness` `k_t = 8 G* sqrt(R* δ)` (N/m) and `damping` `γ_t = −2 sqrt(5/6) β sqrt(k_t m*)` (kg/s)
/// are computed by the caller from the overlap (see [`crate::contact::LiggghtsHertzHistory`]).
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn liggghts_history(
    stiffness: f64,
    damping: f64,
    mu: f64,
    normal: &Vec3,
    tangential_velocity: &Vec3,
    normal_force: f64,
    dt: f64,
    history: &mut TangentialHistory,
) -> Vec3 {
    let mut h = one_lane(history);
    let (n, vt) = (V3::splat(normal), V3::splat(tangential_velocity));
    let force = liggghts_history_lanes(stiffness, damping, mu, &n, &vt, normal_force, dt, &mut h);
    store_lane(&h, history);
    force.get(0)
}

/// [`rotate_into_plane`] over lanes, both special cases selected instead of branched to.
#[inline(always)]
pub fn rotate_into_plane_lanes<T: Lane>(spring: V3<T>, normal: &V3<T>) -> V3<T> {
    let zero = T::splat(0.0);
    let len2 = spring.norm_squared();
    // One lane (walls, tests): a fresh spring needs no rotation. The lanes select the same value.
    if T::LANES == 1 && T::mask_get(len2.eq(zero), 0) {
        return spring;
    }
    let projected = spring - normal.scale(normal.dot(&spring));
    let plen2 = projected.norm_squared();
    let rotated = projected.scale((len2 / plen2).sqrt());
    let rotated = V3::select(plen2.eq(zero), &V3::zero(), &rotated);
    V3::select(len2.eq(zero), &spring, &rotated)
}

/// [`cundall_strack_luding`] over lanes, the one body of eq. 4.16-4.18, without branches on the
/// lanes: both regimes computed, each lane's chosen by its own test. The readings ([`SlipRule`],
/// [`SpringRotation`]) are the same for every lane and branch once per call; `spring_rate` as for
/// [`cundall_strack_luding`]. On one lane (`T::LANES == 1`, a constant: the walls and the tests) a
/// sticking contact returns before the sliding regime, with the values the selects would keep.
#[inline(always)]
pub fn cundall_strack_luding_lanes<T: Lane>(
    p: &CundallStrackLuding,
    normal: &V3<T>,
    tangential_velocity: &V3<T>,
    spring_rate: &V3<T>,
    normal_force: T,
    dt: f64,
    history: &mut LaneHistory<T>,
) -> V3<T> {
    let zero = T::splat(0.0);
    let rotated = match p.rotation {
        SpringRotation::KeepLength => rotate_into_plane_lanes(history.spring, normal),
        SpringRotation::Project => history.spring - normal.scale(normal.dot(&history.spring)),
    };
    let spring = rotated + spring_rate.scale(T::splat(dt));
    let trial = (-spring).scale(T::splat(p.stiffness)) - tangential_velocity.scale(T::splat(p.damping));
    let trial_mag = trial.norm();
    let mu = match p.slip {
        SlipRule::Hysteresis => T::select(history.sliding, T::splat(p.mu_dynamic), T::splat(p.mu_static)),
        SlipRule::ResetToDynamic | SlipRule::CapAtStatic => T::splat(p.mu_static),
    };
    let fn_pos = normal_force.max(zero);
    let stick = trial_mag.le(mu * fn_pos);
    // One lane (walls, tests): a sticking contact skips the sliding regime, which the lanes compute
    // and discard; the values kept are the same expressions, so the same bits.
    if T::LANES == 1 && T::mask_get(stick, 0) {
        history.spring = spring;
        history.sliding = !stick;
        return trial;
    }
    let slide_force = trial.scale(T::splat(p.mu_dynamic) * fn_pos / trial_mag);
    let slide_force = V3::select(trial_mag.gt(zero), &slide_force, &V3::zero());
    let held = match p.slip {
        SlipRule::CapAtStatic => {
            let cap = trial.scale(T::splat(p.mu_static) * fn_pos / trial_mag);
            V3::select(trial_mag.gt(zero), &cap, &slide_force)
        }
        SlipRule::Hysteresis | SlipRule::ResetToDynamic => slide_force,
    };
    let slide_spring = (-(held + tangential_velocity.scale(T::splat(p.damping)))).over(T::splat(p.stiffness));
    history.spring = V3::select(stick, &spring, &slide_spring);
    history.sliding = !stick;
    V3::select(stick, &trial, &slide_force)
}

/// [`liggghts_history`] over lanes, its one body, without branches on the lanes (on one lane a
/// sticking contact returns before the cap, with the values the selects would keep).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn liggghts_history_lanes<T: Lane>(
    stiffness: T,
    damping: T,
    mu: f64,
    normal: &V3<T>,
    tangential_velocity: &V3<T>,
    normal_force: T,
    dt: f64,
    history: &mut LaneHistory<T>,
) -> V3<T> {
    let spring = history.spring + tangential_velocity.scale(T::splat(dt));
    let spring = spring - normal.scale(normal.dot(&spring));
    let spring_force = stiffness * spring.norm();
    let limit = T::splat(mu) * normal_force.abs();
    let slide = spring_force.gt(limit);
    if T::LANES == 1 && !T::mask_get(slide, 0) {
        // One lane: a sticking contact skips the cap (same expressions as the selects keep).
        history.spring = spring;
        history.sliding = slide;
        return (-spring).scale(stiffness) - tangential_velocity.scale(damping);
    }
    let capped = spring.scale(limit / spring_force);
    let slide_force = (-capped).scale(stiffness);
    // The scalar law returns zero when sliding with a zero spring force, which needs limit < 0:
    // not reached for μ ≥ 0, kept for equality.
    let slide_force = V3::select(spring_force.gt(T::splat(0.0)), &slide_force, &V3::zero());
    let slide_spring = V3::select(spring_force.gt(T::splat(0.0)), &capped, &spring);
    let stick_force = (-spring).scale(stiffness) - tangential_velocity.scale(damping);
    history.spring = V3::select(slide, &slide_spring, &spring);
    history.sliding = slide;
    V3::select(slide, &slide_force, &stick_force)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A contact pressed with F_n = 1 N and driven at v_t = 0.01 m/s along x for 0.1 s (dt 1e-5 s,
    /// k_t = 1e4 N/m, γ_t = 0.1 kg/s, μ_s = 0.8, μ_d = 0.6): the spring reaches the static limit
    /// after 8e-3 s, then each reading gives its analytic sliding force. Returns the tangential
    /// force magnitudes (N) and the last spring (m).
    fn drive(slip: SlipRule) -> (Vec<f64>, Vec3) {
        let p = CundallStrackLuding {
            mu_static: 0.8,
            mu_dynamic: 0.6,
            stiffness: 1e4,
            damping: 0.1,
            slip,
            rotation: SpringRotation::KeepLength,
            reference: SpringReference::Relative,
        };
        let (n, v) = (Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.01, 0.0, 0.0));
        let mut h = TangentialHistory::NEW;
        let f = (0..10_000).map(|_| cundall_strack_luding(&p, &n, &v, &v, 1.0, 1e-5, &mut h).norm()).collect();
        (f, h.spring)
    }

    /// Hysteresis (Luding): once sliding, the force is μ_d F_n = 0.6 N at every step (the reset
    /// spring plus one step's slip, 0.6 + k_t v dt = 0.601 N, stays above μ_d F_n).
    #[test]
    fn hysteresis_slides_at_the_dynamic_force() {
        let (f, _) = drive(SlipRule::Hysteresis);
        for x in &f[2_000..] {
            assert!((x - 0.6).abs() < 1e-12, "{x}");
        }
    }

    /// Reset to μ_d with the test against μ_s at every step: the force climbs from 0.6 N by
    /// k_t v dt = 1e-3 N a step to 0.8 N and drops back, a saw tooth of mean (0.6 + 0.8)/2 = 0.7 N
    /// (to 1 % from the discrete steps), never above μ_s F_n.
    #[test]
    fn reset_to_dynamic_saws_between_the_two_limits() {
        let (f, _) = drive(SlipRule::ResetToDynamic);
        let tail = &f[2_000..];
        let mean = tail.iter().sum::<f64>() / tail.len() as f64;
        assert!((mean - 0.7).abs() < 0.007, "mean {mean}");
        assert!(tail.iter().all(|&x| (0.6 - 1e-12..=0.8 + 1e-12).contains(&x)));
        assert!(tail.iter().any(|&x| (x - 0.6).abs() < 1e-12), "it slips");
    }

    /// Spring held at the static limit: the force while sliding is μ_d F_n = 0.6 N, and the
    /// spring's length is (μ_s F_n − γ_t v_t) / k_t = (0.8 − 0.001) / 1e4 m.
    #[test]
    fn cap_at_static_holds_the_spring_at_the_static_limit() {
        let (f, spring) = drive(SlipRule::CapAtStatic);
        for x in &f[2_000..] {
            assert!((x - 0.6).abs() < 1e-12, "{x}");
        }
        assert!((spring.norm() * 1e4 - 0.799).abs() < 1e-12, "{}", spring.norm() * 1e4);
    }

    /// A stuck spring of 1 mm along x when the normal tilts by 30° in the x-z plane: rotated, it
    /// keeps its length (force k_t × 1 mm); projected, it keeps cos 30° of it. Both lie in the new
    /// tangent plane.
    #[test]
    fn rotation_keeps_or_drops_the_normal_part() {
        let phi = 30f64.to_radians();
        let n = Vec3::new(phi.sin(), 0.0, phi.cos());
        for (rotation, expect) in [(SpringRotation::KeepLength, 1.0), (SpringRotation::Project, phi.cos())] {
            let p = CundallStrackLuding {
                mu_static: 0.8,
                mu_dynamic: 0.6,
                stiffness: 100.0,
                damping: 0.0,
                slip: SlipRule::Hysteresis,
                rotation,
                reference: SpringReference::Relative,
            };
            let mut h = TangentialHistory::new(Vec3::new(1e-3, 0.0, 0.0), false);
            let f = cundall_strack_luding(&p, &n, &Vec3::zeros(), &Vec3::zeros(), 10.0, 1e-6, &mut h);
            assert!((f.norm() - 0.1 * expect).abs() < 1e-15, "{rotation:?}: {}", f.norm());
            assert!(h.spring.dot(&n).abs() < 1e-18, "{rotation:?}: not in the plane");
        }
    }

    /// The serialised form of a history is the spring's three components and the flag, as before
    /// the padding field existed (checkpoints of format 4 written by earlier sessions read back):
    /// the bytes equal those of the plain tuple `(ζx, ζy, ζz, sliding)`, and they decode to the
    /// same history. Fails when the padding is serialised.
    #[test]
    fn the_padding_is_not_part_of_the_serialised_form() {
        let spring = Vec3::new(1e-6, -2e-6, 3e-6);
        for sliding in [false, true] {
            let h = TangentialHistory::new(spring, sliding);
            let bytes = bincode::serialize(&h).expect("serialises");
            let plain = bincode::serialize(&((spring.x, spring.y, spring.z), sliding)).expect("serialises");
            assert_eq!(bytes, plain);
            assert_eq!(bincode::deserialize::<TangentialHistory>(&plain).expect("decodes"), h);
        }
    }
}
