//! Contact laws: the normal and tangential forces of one contact, as pure functions.
//!
//! A contact law is a small `Copy` value that implements [`ContactLaw`]; the step is generic over
//! it, so the law is chosen once when a world is built and inlined in the hot loop (no dynamic
//! dispatch per contact). Pair contacts, wall contacts and the analytic tests all call the same
//! [`ContactLaw::force`].
//!
//! This module owns the force arithmetic only. It never sees the particle arrays: the caller
//! builds a [`ContactGeometry`] for the contact and applies the returned [`ContactForce`].

pub mod normal;
pub mod tangential;

pub use normal::{EffectiveModulus, HertzCoefficient};
pub use tangential::{CundallStrackLuding, SlipRule, SpringReference, SpringRotation, TangentialHistory};

pub mod lanes;
use lanes::{Lane, LaneGeometry, LaneHistory, V3};

use crate::Vec3;
use serde::{Deserialize, Serialize};

/// Everything a contact law needs to know about one contact, in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactGeometry {
    /// Unit normal from grain `i` towards grain `j` (or towards the wall).
    pub normal: Vec3,
    /// Overlap `ξ > 0` (m).
    pub overlap: f64,
    /// Overlap rate `ξ̇` (m/s), positive while approaching: `ξ̇ = (v_i − v_j)·n`.
    pub overlap_rate: f64,
    /// Velocity of `i`'s surface relative to `j`'s at the contact point, tangential part (m/s).
    pub tangential_velocity: Vec3,
    /// The rate of the spring of thesis Fig. 9 ([`SpringReference::ContactPoint`]), tangential part
    /// (m/s): at a wall, the velocity of `i`'s material point at the contact relative to the
    /// contact point, `a_i (ω_i × n − ṅ)`; for a pair, the mean of the two grains' such springs,
    /// `v_t/2` ([`ContactGeometry::pair`]).
    pub contact_point_velocity: Vec3,
    /// Effective radius `R* = (1/R_i + 1/R_j)^{-1}` (m); `R_i` at a plane wall.
    pub r_eff: f64,
    /// Effective mass `m* = (1/m_i + 1/m_j)^{-1}` (kg); `m_i` at a wall.
    pub m_eff: f64,
}

impl ContactGeometry {
    /// The geometry of a contact between two grains: normal, overlap (m), overlap rate (m/s),
    /// relative tangential velocity `v_t` (m/s), `R*` (m), `m*` (kg); the contact-point spring rate
    /// is `v_t/2` ([`SpringReference::ContactPoint`]).
    #[inline]
    pub fn pair(
        normal: Vec3,
        overlap: f64,
        overlap_rate: f64,
        tangential_velocity: Vec3,
        r_eff: f64,
        m_eff: f64,
    ) -> Self {
        let contact_point_velocity = tangential_velocity * 0.5;
        Self { normal, overlap, overlap_rate, tangential_velocity, contact_point_velocity, r_eff, m_eff }
    }
}

/// The force of one contact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactForce {
    /// Normal force magnitude (N), positive when repulsive. Acts on `i` along `−n`.
    pub normal: f64,
    /// Tangential force on `i` (N), in the tangent plane.
    pub tangential: Vec3,
}

impl ContactForce {
    /// Total force on grain `i` (N): `−F_n n + F_t`.
    #[inline]
    pub fn on_i(&self, normal: &Vec3) -> Vec3 {
        self.tangential - normal * self.normal
    }
}

/// A complete contact law: normal and tangential parts.
pub trait ContactLaw: Copy + Send + Sync + std::fmt::Debug + Serialize + serde::de::DeserializeOwned + 'static {
    /// Whether the law keeps a tangential spring; a law without one never touches the history
    /// store, so frictionless contacts carry no history.
    const HAS_HISTORY: bool;
    /// The force of one contact. `history` is the contact's tangential history (unused when
    /// `HAS_HISTORY` is false); `dt` the time step (s).
    fn force(&self, g: &ContactGeometry, history: &mut TangentialHistory, dt: f64) -> ContactForce;

    /// The force of contacts in lanes ([`lanes`]): normal force magnitude (N) and tangential force
    /// on `i` (N) per lane, history updated in place. Lanes not in contact may carry any geometry
    /// (the caller discards their result and history); nothing may panic on it. The default runs
    /// [`Self::force`] lane by lane; the laws of the hot loop override it with a branch-free kernel
    /// whose every lane performs the same operations for any number of lanes (so the bits do not
    /// depend on how contacts are grouped), equal to [`Self::force`] to rounding (tested).
    #[inline(always)]
    fn force_lanes<T: Lane>(&self, g: &LaneGeometry<T>, h: &mut LaneHistory<T>, dt: f64) -> (T, V3<T>) {
        let mut fn_ = T::splat(0.0);
        let mut ft = V3::<T>::zero();
        for k in 0..T::LANES {
            let one = ContactGeometry::pair(
                g.normal.get(k),
                g.overlap.get(k),
                g.overlap_rate.get(k),
                g.tangential_velocity.get(k),
                g.r_eff.get(k),
                g.m_eff.get(k),
            );
            let mut hist = TangentialHistory::new(h.spring.get(k), T::mask_get(h.sliding, k));
            let f = if one.overlap > 0.0 { self.force(&one, &mut hist, dt) } else { ContactForce::default() };
            fn_.set(k, f.normal);
            ft.set(k, &f.tangential);
            h.spring.set(k, &hist.spring);
            T::mask_set(&mut h.sliding, k, hist.sliding);
        }
        (fn_, ft)
    }

    /// Whether the law reads [`ContactGeometry::contact_point_velocity`]; the wall contacts compute
    /// it only then.
    #[inline]
    fn reads_contact_point_velocity(&self) -> bool {
        false
    }

    /// The same law with the friction coefficients `mu_static`, `mu_dynamic` (for a wall friction
    /// that differs from the grains'). A law with one coefficient takes `mu_static`; a frictionless
    /// law is returned unchanged.
    fn with_friction(self, _mu_static: f64, _mu_dynamic: f64) -> Self {
        self
    }
}

/// Elastic Hertz contact without friction (thesis eq. 4.13, no damping, no tangential force).
/// Used by the analytic tests and the elastic-gas conservation test.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HertzFrictionless {
    /// The thesis' elastic coefficient `E` (Pa), eq. 4.13.
    pub e: HertzCoefficient,
}

impl ContactLaw for HertzFrictionless {
    const HAS_HISTORY: bool = false;
    #[inline]
    fn force(&self, g: &ContactGeometry, _h: &mut TangentialHistory, _dt: f64) -> ContactForce {
        ContactForce { normal: normal::hertz_elastic(self.e, g.r_eff, g.overlap), tangential: Vec3::zeros() }
    }
}

/// The thesis contact model (chapter 4): Kuwabara-Kono viscoelastic Hertz clipped at zero
/// (eq. 4.14-4.15) and the Cundall-Strack spring with static/dynamic friction after Luding
/// (eq. 4.16-4.18).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ThesisContact {
    /// The thesis' elastic coefficient `E` (Pa), eq. 4.13; thesis value 1e8 Pa.
    pub e: HertzCoefficient,
    /// Normal damping constant `A` (s), eq. 4.14 (no factor 3/2); thesis value 0.01 s.
    pub damping: f64,
    /// Tangential spring and friction.
    pub tangential: CundallStrackLuding,
}

impl ThesisContact {
    /// The thesis parameters of section 4.3: E = 1e8 Pa, A = 0.01 s, μs = 0.8, μd = 0.6,
    /// k_t = 100 N/m, γ_t = 0.1 kg/s.
    pub const THESIS: Self = Self {
        e: HertzCoefficient(1.0e8),
        damping: 0.01,
        tangential: CundallStrackLuding {
            mu_static: 0.8,
            mu_dynamic: 0.6,
            stiffness: 100.0,
            damping: 0.1,
            slip: SlipRule::Hysteresis,
            rotation: SpringRotation::KeepLength,
            reference: SpringReference::Relative,
        },
    };
}

/// The thesis' parameters ([`ThesisContact::THESIS`]).
impl Default for ThesisContact {
    fn default() -> Self {
        Self::THESIS
    }
}

impl ContactLaw for ThesisContact {
    const HAS_HISTORY: bool = true;
    #[inline(always)]
    fn force(&self, g: &ContactGeometry, h: &mut TangentialHistory, dt: f64) -> ContactForce {
        let fn_ = normal::kuwabara_kono(self.e, self.damping, g.r_eff, g.overlap, g.overlap_rate);
        let rate = match self.tangential.reference {
            SpringReference::Relative => &g.tangential_velocity,
            SpringReference::ContactPoint => &g.contact_point_velocity,
        };
        let ft =
            tangential::cundall_strack_luding(&self.tangential, &g.normal, &g.tangential_velocity, rate, fn_, dt, h);
        ContactForce { normal: fn_, tangential: ft }
    }

    /// [`normal::kuwabara_kono`] and [`tangential::cundall_strack_luding`] without branches.
    #[inline(always)]
    fn force_lanes<T: Lane>(&self, g: &LaneGeometry<T>, h: &mut LaneHistory<T>, dt: f64) -> (T, V3<T>) {
        let fn_ = normal::kuwabara_kono_lanes(self.e, self.damping, g.r_eff, g.overlap, g.overlap_rate);
        // Lanes hold pairs only: the contact-point rate of a pair is v_t/2 (ContactGeometry::pair).
        let vt = &g.tangential_velocity;
        let rate = match self.tangential.reference {
            SpringReference::Relative => *vt,
            SpringReference::ContactPoint => vt.scale(T::splat(0.5)),
        };
        let ft = tangential::cundall_strack_luding_lanes(&self.tangential, &g.normal, vt, &rate, fn_, dt, h);
        (fn_, ft)
    }

    #[inline]
    fn reads_contact_point_velocity(&self) -> bool {
        self.tangential.reference == SpringReference::ContactPoint
    }

    fn with_friction(mut self, mu_static: f64, mu_dynamic: f64) -> Self {
        self.tangential.mu_static = mu_static;
        self.tangential.mu_dynamic = mu_dynamic;
        self
    }
}

/// The LIGGGHTS 3.8 `pair_style gran model hertz tangential history` law (its documentation):
/// see [`normal::liggghts_hertz`] and [`tangential::liggghts_history`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LiggghtsHertzHistory {
    /// Effective Young's modulus `Y*` (Pa).
    pub y_star: EffectiveModulus,
    /// Effective shear modulus `G*` (Pa), `1/G* = 2(2−ν_i)(1+ν_i)/Y_i + 2(2−ν_j)(1+ν_j)/Y_j`.
    pub g_star: f64,
    /// Damping parameter `β = ln e / sqrt(ln² e + π²)` (dimensionless, ≤ 0).
    pub beta: f64,
    /// Coulomb friction coefficient `μ` (dimensionless).
    pub mu: f64,
    /// Clip the normal force at zero (LIGGGHTS `limitForce on`); LIGGGHTS' default is off.
    pub limit_force: bool,
}

impl LiggghtsHertzHistory {
    /// The law for two grains of one material: Young's modulus `young` (Pa), Poisson ratio `nu`,
    /// restitution `restitution` in (0, 1], friction `mu`.
    pub fn from_material(young: f64, nu: f64, restitution: f64, mu: f64) -> Self {
        let y_star = EffectiveModulus::of_pair(young, nu, young, nu);
        let g_inv = 2.0 * 2.0 * (2.0 - nu) * (1.0 + nu) / young;
        Self { y_star, g_star: 1.0 / g_inv, beta: normal::liggghts_beta(restitution), mu, limit_force: false }
    }
}

/// The scene defaults of `model.kind = "liggghts"`: Y = 1.485e8 Pa, ν = 0.1, e = 0.5, μ = 0.6.
impl Default for LiggghtsHertzHistory {
    fn default() -> Self {
        Self::from_material(1.485e8, 0.1, 0.5, 0.6)
    }
}

impl ContactLaw for LiggghtsHertzHistory {
    const HAS_HISTORY: bool = true;
    /// [`normal::liggghts_hertz`] and [`tangential::liggghts_history`] with their square roots
    /// shared: `√(R*δ)` once for `k_n`, `s_n` and `k_t`, and `√(√(R*δ) m*)` once for both dampings
    /// (`γ = −2√(5/6) β √(s m*)` with `s_n = 2Y*√(R*δ)`, `k_t = 8G*√(R*δ)`). Equal to the plain
    /// composition to rounding (tested).
    #[inline(always)]
    fn force(&self, g: &ContactGeometry, h: &mut TangentialHistory, dt: f64) -> ContactForce {
        if g.overlap <= 0.0 {
            return self.force_reference(g, h, dt);
        }
        let root = (g.r_eff * g.overlap).sqrt();
        let q = (root * g.m_eff).sqrt();
        let damping = -2.0 * (5.0f64 / 6.0).sqrt() * self.beta * q;
        let k_n = 4.0 / 3.0 * self.y_star.0 * root;
        let gamma_n = damping * (2.0 * self.y_star.0).sqrt();
        let f = k_n * g.overlap + gamma_n * g.overlap_rate;
        let fn_ = if self.limit_force { f.max(0.0) } else { f };
        let s_t = 8.0 * self.g_star * root;
        let gamma_t = damping * (8.0 * self.g_star).sqrt();
        let ft = tangential::liggghts_history(s_t, gamma_t, self.mu, &g.normal, &g.tangential_velocity, fn_, dt, h);
        ContactForce { normal: fn_, tangential: ft }
    }

    /// [`Self::force`] without branches: the same shared square roots, then
    /// [`tangential::liggghts_history_lanes`].
    #[inline(always)]
    fn force_lanes<T: Lane>(&self, g: &LaneGeometry<T>, h: &mut LaneHistory<T>, dt: f64) -> (T, V3<T>) {
        let root = (g.r_eff * g.overlap).sqrt();
        let q = (root * g.m_eff).sqrt();
        let damping = T::splat(-2.0 * (5.0f64 / 6.0).sqrt() * self.beta) * q;
        let k_n = T::splat(4.0 / 3.0 * self.y_star.0) * root;
        let gamma_n = damping * T::splat((2.0 * self.y_star.0).sqrt());
        let f = k_n * g.overlap + gamma_n * g.overlap_rate;
        let fn_ = if self.limit_force { f.max(T::splat(0.0)) } else { f };
        let s_t = T::splat(8.0 * self.g_star) * root;
        let gamma_t = damping * T::splat((8.0 * self.g_star).sqrt());
        let ft =
            tangential::liggghts_history_lanes(s_t, gamma_t, self.mu, &g.normal, &g.tangential_velocity, fn_, dt, h);
        (fn_, ft)
    }

    fn with_friction(mut self, mu_static: f64, _mu_dynamic: f64) -> Self {
        self.mu = mu_static;
        self
    }
}

impl LiggghtsHertzHistory {
    /// The law as the plain composition of [`normal::liggghts_hertz`] and
    /// [`tangential::liggghts_history`]: the reference for [`ContactLaw::force`].
    pub fn force_reference(&self, g: &ContactGeometry, h: &mut TangentialHistory, dt: f64) -> ContactForce {
        let fn_ = normal::liggghts_hertz(
            self.y_star,
            self.beta,
            g.r_eff,
            g.m_eff,
            g.overlap,
            g.overlap_rate,
            self.limit_force,
        );
        let s_t = 8.0 * self.g_star * (g.r_eff * g.overlap).sqrt();
        let gamma_t = -2.0 * (5.0f64 / 6.0).sqrt() * self.beta * (s_t * g.m_eff).sqrt();
        let ft = tangential::liggghts_history(s_t, gamma_t, self.mu, &g.normal, &g.tangential_velocity, fn_, dt, h);
        ContactForce { normal: fn_, tangential: ft }
    }
}

/// The relative kinematics of a contact between `i` and `j` at distance `distance` (m) along the
/// unit `normal` (from `i` towards `j`): overlap rate (m/s) and tangential velocity at the
/// contact point (m/s).
///
/// The contact point lies at `a_i = R_i − ξ/2` from `i` and `a_j = R_j − ξ/2` from `j`, so that
/// `a_i + a_j` equals the centre distance and the torques conserve angular momentum exactly.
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

    /// The pair rate of [`SpringReference::ContactPoint`] is the mean of the two grains' one-sided
    /// springs of thesis Fig. 9. Grain i's spring grows at `u_i = a_i (ω_i × n − ṅ)`, grain j's (its
    /// normal `−n`) at `u_j = a_j (ω_j × (−n) + ṅ)`, with `ṅ = (v_j − v_i)_⊥ / d`; their mean
    /// `(u_i − u_j)/2` is [`ContactGeometry::pair`]'s `v_t/2` because the levers `a = R − ξ/2` sum
    /// to the distance `d`. Checked on oblique kinematics and unequal radii to rounding (1e-15 m/s).
    #[test]
    fn pair_contact_point_rate_is_the_mean_of_the_two_one_sided_springs() {
        let (ri, rj, overlap) = (5.2e-3, 4.8e-3, 3e-5);
        let d = ri + rj - overlap;
        let n = Vec3::new(0.3, -0.5, 0.81).normalize();
        let (ai, aj) = (ri - overlap / 2.0, rj - overlap / 2.0);
        let (vi, vj) = (Vec3::new(0.3, -0.1, 0.2), Vec3::new(-0.2, 0.4, 0.05));
        let (wi, wj) = (Vec3::new(12.0, -30.0, 7.0), Vec3::new(-4.0, 9.0, 21.0));
        let (_, vt) = relative_kinematics(&n, ai, aj, &vi, &vj, &wi, &wj);
        let rel = vj - vi;
        let ndot = (rel - n * n.dot(&rel)) / d;
        let ui = (wi.cross(&n) - ndot) * ai;
        let uj = (wj.cross(&-n) + ndot) * aj;
        let mean = (ui - uj) * 0.5;
        let g = ContactGeometry::pair(n, overlap, 0.0, vt, 2.5e-3, 2e-3);
        assert!((g.contact_point_velocity - mean).norm() < 1e-15, "{:?} against {mean:?}", g.contact_point_velocity);
        // And each one-sided spring alone is not the mean: the reading is a choice.
        assert!((ui - mean).norm() > 1e-3);
    }

    /// Under [`SpringReference::ContactPoint`] a sticking pair's spring grows at half the relative
    /// rate: 100 steps of 1e-6 s at v_t = 0.01 m/s give 0.5 μm, against 1 μm for the relative spring.
    #[test]
    fn contact_point_pair_spring_grows_at_half_the_relative_rate() {
        let n = Vec3::z();
        let vt = Vec3::new(0.01, 0.0, 0.0);
        for (reference, expect) in [(SpringReference::Relative, 1e-6), (SpringReference::ContactPoint, 0.5e-6)] {
            let law = ThesisContact {
                tangential: CundallStrackLuding { reference, ..ThesisContact::THESIS.tangential },
                ..ThesisContact::THESIS
            };
            let g = ContactGeometry::pair(n, 1e-5, 0.0, vt, 2.5e-3, 2e-3);
            let mut h = TangentialHistory::NEW;
            for _ in 0..100 {
                law.force(&g, &mut h, 1e-6);
            }
            assert!(!h.sliding);
            assert!((h.spring.x - expect).abs() < 1e-18, "{reference:?}: {:?}", h.spring);
        }
    }
}
