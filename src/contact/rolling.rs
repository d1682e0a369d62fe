//! Rolling resistance: a torque that opposes the relative rolling of two bodies in contact, an
//! option of every contact law (the scene's `[rolling]` table). Two models of Ai, Chen, Rotter &
//! Ooi (Powder Technol. 206, 269, 2011), the ones LIGGGHTS offers as `rolling_friction cdt` and
//! `epsd` and that Rocky and Lethe recommend for piles and silos, and LIGGGHTS' variant `epsd2`:
//!
//! - **CDT** (constant directional torque, Ai's type A, eq. 9): `M_r = −μ_r R* F_n ω̂_r`, where
//!   `ω_r = ω_i − ω_j` less its part along the normal (the twist is not resisted) and `ω̂_r` its
//!   direction; zero while `ω_r = 0`. It has no memory, so a body at rest under a torque below the
//!   limit rocks about the contact instead of standing still (Ai et al. §4.1).
//! - **EPSD** (elastic-plastic spring-dashpot, Ai's type C, eq. 12-18): a spring torque
//!   `M_k ← M_k − k_r ω_r Δt`, `k_r = c_k k_n μ_r² R*²` (`c_k` = 2.25 in 3D, `k_n` the secant
//!   stiffness of the law's elastic normal force, `F_el/ξ`), capped at `|M_k| ≤ M_m = μ_r R* F_n`;
//!   and a dashpot `M_d = −C_r ω_r`, `C_r = η_r · 2 √(I_r k_r)`, with the moment of inertia about the
//!   contact point `1/I_r = 1/(I_i + m_i R_i²) + 1/(I_j + m_j R_j²)` (solid spheres:
//!   `I + m R² = 1.4 m R²`), switched off while the spring is at its cap (Ai's f = 0). The torque
//!   `M_r = M_k + M_d` acts on `i`, `−M_r` on `j`. The spring lives in the contact's history (it
//!   is carried by the neighbour list and the checkpoint) and is kept in the tangent plane by
//!   dropping its normal part each step.
//! - **EPSD2** (LIGGGHTS `rolling_friction epsd2`, after Iwashita & Oda, J. Eng. Mech. 124, 285,
//!   1998): EPSD's spring and cap with the rolling stiffness `k_r = k_t R*²`, `k_t` the law's
//!   tangential stiffness at the contact (Mindlin's `8 G* √(R* ξ)` for the LIGGGHTS and
//!   Hertz-Mindlin laws, the constant `k_t` of eq. 4.17 for the thesis law, zero for a frictionless
//!   law: no spring), and no dashpot ("the viscous damping torque M_rd is disabled at all",
//!   LIGGGHTS' `epsd2` page).
//!
//! `F_n` is, as LIGGGHTS documents each model, the elastic normal force `k_n ξ` for CDT (its `cdt`
//! torque is `μ_r k_n δ_n R*`) and the magnitude of the law's normal force, damping included, for
//! EPSD (its `epsd` cap is "determined by the normal force F_n", Ai et al.'s `f_n`); measured
//! against LIGGGHTS, each of these readings brings the other code's trajectory within rounding or
//! 1e-5, the other reading 1e-3 away (docs/validation.md §5). At a wall, `ω_j = 0`, `R* = R_i`
//! and `I_r = I_i + m_i R_i²`. The rolling torque is a couple: it changes no force, so momentum is
//! unchanged and the angular momentum about any point changes only through the walls.

use super::lanes::{Lane, V3};
use crate::error::non_negative;
use crate::{Error, Vec3};
use serde::{Deserialize, Serialize};

/// Which rolling-resistance model (`[rolling] model`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RollingModel {
    /// No rolling resistance (the default; the engine then computes nothing for it).
    #[default]
    None,
    /// Constant directional torque (Ai et al. type A).
    Cdt,
    /// Elastic-plastic spring-dashpot (Ai et al. type C).
    Epsd,
    /// EPSD with the rolling stiffness `k_t R*²` and no dashpot (LIGGGHTS `epsd2`).
    Epsd2,
}

impl RollingModel {
    /// The rolling stiffness `k_r` (N m/rad) of a model with a spring, at normal stiffness `k_n`
    /// and tangential stiffness `k_t` (N/m) and `R*` `r_eff` (m); zero for a model without one.
    pub fn spring_stiffness(self, p: &RollingParams, k_n: f64, k_t: f64, r_eff: f64) -> f64 {
        match self {
            RollingModel::None | RollingModel::Cdt => 0.0,
            RollingModel::Epsd => ElasticPlastic::stiffness(p, k_n, k_t, r_eff),
            RollingModel::Epsd2 => TangentialElasticPlastic::stiffness(p, k_n, k_t, r_eff),
        }
    }
}

/// The parameters of one contact kind (grain-grain or grain-wall).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RollingParams {
    /// Coefficient of rolling friction μ_r (dimensionless): the largest torque is `μ_r R* F_n`.
    pub mu: f64,
    /// EPSD viscous damping ratio η_r (dimensionless), in [0, 1].
    pub damping: f64,
    /// EPSD stiffness prefactor `c_k` (dimensionless): `k_r = c_k k_n μ_r² R*²`.
    pub stiffness: f64,
}

/// The rolling resistance of a world: the model, and its parameters for grain-grain and for
/// grain-wall contacts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Rolling {
    /// The model.
    pub model: RollingModel,
    /// Grain-grain contacts.
    pub pair: RollingParams,
    /// Grain-wall contacts.
    pub wall: RollingParams,
}

impl Rolling {
    /// No rolling resistance.
    pub const NONE: Rolling = Rolling {
        model: RollingModel::None,
        pair: RollingParams { mu: 0.0, damping: 0.0, stiffness: 0.0 },
        wall: RollingParams { mu: 0.0, damping: 0.0, stiffness: 0.0 },
    };

    /// Whether the model keeps a spring per contact (EPSD, EPSD2).
    pub fn has_spring(&self) -> bool {
        matches!(self.model, RollingModel::Epsd | RollingModel::Epsd2)
    }
}

/// The scene's `[rolling]` table: the model, μ_r (grain-grain) and the grain-wall μ_r, and the EPSD
/// damping ratio and stiffness prefactor. Defaults: no rolling resistance; with a model, μ_r = 0,
/// the wall's μ_r equal to the grains', η_r = 0.3 (Ai et al.'s value for their pile tests) and
/// c_k = 2.25 (Ai et al.'s 3D prefactor, LIGGGHTS' `epsd`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RollingKeys {
    /// `"none"`, `"cdt"`, `"epsd"` or `"epsd2"`.
    pub model: RollingModel,
    /// Coefficient of rolling friction of grain-grain contacts (dimensionless, ≥ 0).
    pub mu: f64,
    /// Coefficient of rolling friction of grain-wall contacts; unset: `mu`.
    pub wall_mu: Option<f64>,
    /// EPSD viscous damping ratio η_r, in [0, 1] (EPSD2 has no dashpot and does not read it).
    pub damping: f64,
    /// EPSD stiffness prefactor c_k (> 0; EPSD2 does not read it).
    pub stiffness: f64,
}

impl Default for RollingKeys {
    fn default() -> Self {
        Self { model: RollingModel::None, mu: 0.0, wall_mu: None, damping: 0.3, stiffness: 2.25 }
    }
}

impl RollingKeys {
    /// Every key against its allowed range, named `rolling.KEY` in the error.
    pub fn validate(&self) -> Result<(), Error> {
        non_negative("rolling.mu", self.mu, "")?;
        non_negative("rolling.wall_mu", self.wall_mu.unwrap_or(self.mu), "")?;
        if !(0.0..=1.0).contains(&self.damping) {
            return Err(Error::invalid("rolling.damping", self.damping, "0 <= damping <= 1"));
        }
        if !(self.stiffness > 0.0 && self.stiffness.is_finite()) {
            return Err(Error::invalid("rolling.stiffness", self.stiffness, "a finite prefactor > 0"));
        }
        Ok(())
    }

    /// The rolling resistance these keys give.
    pub fn rolling(&self) -> Rolling {
        let pair = RollingParams { mu: self.mu, damping: self.damping, stiffness: self.stiffness };
        Rolling { model: self.model, pair, wall: RollingParams { mu: self.wall_mu.unwrap_or(self.mu), ..pair } }
    }
}

/// What a rolling model needs of one contact, in lanes: the unit normal from `i` to `j`, the
/// relative angular velocity `ω_i − ω_j` (rad/s), `R*` (m), the secant normal stiffness `F_el/ξ`
/// and the tangential stiffness (N/m), the elastic normal force `F_el` and the law's normal force
/// (N), and the moment of inertia about the contact point `I_r` (kg m²).
pub struct RollingInput<'a, T: Lane> {
    /// Unit normal from `i` towards `j`.
    pub normal: &'a V3<T>,
    /// `ω_i − ω_j` (rad/s).
    pub omega: V3<T>,
    /// `R*` (m).
    pub r_eff: T,
    /// Secant stiffness of the elastic normal force, `k_n = F_el/ξ` (N/m).
    pub stiffness: T,
    /// The law's tangential stiffness `k_t` at this overlap (N/m).
    pub tangential_stiffness: T,
    /// The elastic normal force `F_el = k_n ξ` (N).
    pub elastic_force: T,
    /// The law's normal force, damping included (N).
    pub normal_force: T,
    /// Moment of inertia about the contact point, `1/I_r = Σ 1/(I + m R²)` (kg m²).
    pub inertia: T,
}

/// A rolling model as a type, so that the sweep is compiled once per model and chooses it once per
/// evaluation, not per contact ([`NoRolling`], [`ConstantTorque`], [`ElasticPlastic`]).
pub trait RollingKind {
    /// Whether the model keeps a spring per contact.
    const SPRING: bool;
    /// Whether the model adds any torque.
    const ACTIVE: bool;
    /// The torque on `i` (N m), per lane, the spring updated in place (unused without
    /// [`Self::SPRING`]). Branch-free over the lanes.
    fn torque<T: Lane>(p: &RollingParams, c: &RollingInput<T>, spring: &mut V3<T>, dt: f64) -> V3<T>;
}

/// No rolling resistance: no torque, nothing computed.
pub struct NoRolling;

impl RollingKind for NoRolling {
    const SPRING: bool = false;
    const ACTIVE: bool = false;
    #[inline(always)]
    fn torque<T: Lane>(_p: &RollingParams, _c: &RollingInput<T>, _s: &mut V3<T>, _dt: f64) -> V3<T> {
        V3::zero()
    }
}

/// The rolling part of `ω_i − ω_j`: less its component along the normal.
#[inline(always)]
fn rolling_part<T: Lane>(c: &RollingInput<T>) -> V3<T> {
    c.omega - c.normal.scale(c.normal.dot(&c.omega))
}

/// CDT, Ai et al. type A (module docs).
pub struct ConstantTorque;

impl RollingKind for ConstantTorque {
    const SPRING: bool = false;
    const ACTIVE: bool = true;
    #[inline(always)]
    fn torque<T: Lane>(p: &RollingParams, c: &RollingInput<T>, _s: &mut V3<T>, _dt: f64) -> V3<T> {
        let w = rolling_part(c);
        let len = w.norm_squared().sqrt();
        let zero = T::splat(0.0);
        let limit = T::splat(p.mu) * c.r_eff * c.elastic_force.max(zero);
        // −M_m ω̂; where ω_r = 0 the division gives NaN, replaced by no torque.
        let torque = w.scale(-(limit / len));
        V3::select(len.gt(zero), &torque, &V3::zero())
    }
}

/// EPSD, Ai et al. type C (module docs).
pub struct ElasticPlastic;

impl ElasticPlastic {
    /// `k_r = c_k k_n μ_r² R*²` (N m/rad; Ai et al. eq. 13) at normal stiffness `k_n` (N/m), `R*`
    /// `r_eff` (m).
    #[inline(always)]
    fn stiffness<T: Lane>(p: &RollingParams, k_n: T, _k_t: T, r_eff: T) -> T {
        let mu = T::splat(p.mu);
        T::splat(p.stiffness) * k_n * mu * mu * r_eff * r_eff
    }
}

impl RollingKind for ElasticPlastic {
    const SPRING: bool = true;
    const ACTIVE: bool = true;
    #[inline(always)]
    fn torque<T: Lane>(p: &RollingParams, c: &RollingInput<T>, spring: &mut V3<T>, dt: f64) -> V3<T> {
        let k_r = Self::stiffness(p, c.stiffness, c.tangential_stiffness, c.r_eff);
        elastic_plastic(p, c, k_r, T::splat(2.0 * p.damping), spring, dt)
    }
}

/// EPSD2, LIGGGHTS' variant after Iwashita & Oda (module docs).
pub struct TangentialElasticPlastic;

impl TangentialElasticPlastic {
    /// `k_r = k_t R*²` (N m/rad; LIGGGHTS' `epsd2` page, Iwashita & Oda 1998) at tangential
    /// stiffness `k_t` (N/m), `R*` `r_eff` (m).
    #[inline(always)]
    fn stiffness<T: Lane>(_p: &RollingParams, _k_n: T, k_t: T, r_eff: T) -> T {
        k_t * r_eff * r_eff
    }
}

impl RollingKind for TangentialElasticPlastic {
    const SPRING: bool = true;
    const ACTIVE: bool = true;
    #[inline(always)]
    fn torque<T: Lane>(p: &RollingParams, c: &RollingInput<T>, spring: &mut V3<T>, dt: f64) -> V3<T> {
        let k_r = Self::stiffness(p, c.stiffness, c.tangential_stiffness, c.r_eff);
        elastic_plastic(p, c, k_r, T::splat(0.0), spring, dt)
    }
}

/// The spring and dashpot of EPSD (Ai et al. eq. 12-18) at rolling stiffness `k_r` (N m/rad) and
/// twice the damping ratio `two_eta` (0: no dashpot): the torque on `i` (N m), the spring updated.
#[inline(always)]
fn elastic_plastic<T: Lane>(
    p: &RollingParams,
    c: &RollingInput<T>,
    k_r: T,
    two_eta: T,
    spring: &mut V3<T>,
    dt: f64,
) -> V3<T> {
    let zero = T::splat(0.0);
    let w = rolling_part(c);
    let mu = T::splat(p.mu);
    // The spring kept in the tangent plane, then its increment (Ai eq. 13).
    let kept = *spring - c.normal.scale(c.normal.dot(spring));
    let trial = kept - w.scale(k_r * T::splat(dt));
    // The cap M_m = μ_r R* |F_n| (Ai eq. 14); a zero cap (no normal force, or μ_r = 0) gives no
    // spring.
    let cap = mu * c.r_eff * c.normal_force.abs();
    let len = trial.norm_squared().sqrt();
    let full = len.gt(cap);
    let capped = trial.scale(cap / len);
    let m_k = V3::select(full, &capped, &trial);
    let m_k = V3::select(cap.gt(zero), &m_k, &V3::zero());
    // The dashpot (Ai eq. 15-18), off at full mobilisation (f = 0).
    let c_r = two_eta * (c.inertia * k_r).sqrt();
    let m_d = V3::select(full, &V3::zero(), &w.scale(-c_r));
    *spring = m_k;
    m_k + m_d
}

/// The energy stored in a rolling spring of `model` (J): `|M_k|² / (2 k_r)`, `k_r` the model's
/// ([`RollingModel::spring_stiffness`]) at normal and tangential stiffnesses `k_n`, `k_t` (N/m) and
/// `R*` `r_eff` (m); zero where `k_r` is (no contact, μ_r = 0, no spring).
pub fn spring_energy(model: RollingModel, p: &RollingParams, (k_n, k_t): (f64, f64), r_eff: f64, spring: &Vec3) -> f64 {
    let k_r = model.spring_stiffness(p, k_n, k_t, r_eff);
    if k_r > 0.0 { 0.5 * spring.norm_squared() / k_r } else { 0.0 }
}

/// The torque on `i` (N m) of one contact under model `R` at normal and tangential stiffnesses
/// `stiffnesses` (k_n, k_t; N/m) and normal forces `forces` (elastic, total; N), with the spring
/// `spring` (N m) updated: [`RollingKind::torque`] on one lane, for the wall contacts and the tests.
#[allow(clippy::too_many_arguments)]
pub fn torque<R: RollingKind>(
    p: &RollingParams,
    normal: &Vec3,
    omega: &Vec3,
    r_eff: f64,
    stiffnesses: (f64, f64),
    forces: (f64, f64),
    inertia: f64,
    spring: &mut Vec3,
    dt: f64,
) -> Vec3 {
    let n = V3::splat(normal);
    let ((stiffness, tangential_stiffness), (elastic_force, normal_force)) = (stiffnesses, forces);
    let c = RollingInput {
        normal: &n,
        omega: V3::splat(omega),
        r_eff,
        stiffness,
        tangential_stiffness,
        elastic_force,
        normal_force,
        inertia,
    };
    let mut s = V3::splat(spring);
    let t = R::torque(p, &c, &mut s, dt);
    *spring = s.get(0);
    t.get(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: RollingParams = RollingParams { mu: 0.1, damping: 0.3, stiffness: 2.25 };

    /// CDT: the torque is μ_r R* F_n against the rolling part of ω (the twist about the normal is
    /// not resisted), zero without rolling.
    #[test]
    fn cdt_opposes_the_rolling_part() {
        let n = Vec3::z();
        let omega = Vec3::new(3.0, -4.0, 7.0);
        let mut s = Vec3::zeros();
        // F_el = 2 N (the law's force, 3 N with its damping, is not read).
        let t = torque::<ConstantTorque>(&P, &n, &omega, 5e-3, (1e5, 0.0), (2.0, 3.0), 1e-7, &mut s, 1e-6);
        let expect = Vec3::new(3.0, -4.0, 0.0) / 5.0 * (-0.1 * 5e-3 * 2.0);
        assert!((t - expect).norm() < 1e-18, "{t:?} against {expect:?}");
        let twist = torque::<ConstantTorque>(
            &P,
            &n,
            &Vec3::new(0.0, 0.0, 9.0),
            5e-3,
            (1e5, 0.0),
            (2.0, 3.0),
            1e-7,
            &mut s,
            1e-6,
        );
        assert_eq!(twist, Vec3::zeros());
    }

    /// EPSD: below its cap the spring grows by −k_r ω_r Δt with k_r = 2.25 k_n μ_r² R*², plus
    /// the dashpot 2 η_r √(I_r k_r) against ω_r; once the spring reaches μ_r R* |F_n| it stays
    /// there and the dashpot is off; without a normal force there is no torque and no spring.
    #[test]
    fn epsd_spring_cap_and_dashpot() {
        let n = Vec3::z();
        // The cap reads the law's force with its damping, 2 N (its elastic part, 1.5 N, is not read).
        let (r, k_n, f_n, inertia, dt) = (5e-3, 1e5, 2.0, 1e-7, 1e-6);
        let forces = (1.5, f_n);
        let k_r = 2.25 * k_n * 0.01 * r * r;
        let omega = Vec3::new(0.0, 1.0, 0.0);
        let mut s = Vec3::zeros();
        let t = torque::<ElasticPlastic>(&P, &n, &omega, r, (k_n, 0.0), forces, inertia, &mut s, dt);
        let spring = -k_r * dt;
        let dashpot = -2.0 * 0.3 * (inertia * k_r).sqrt();
        assert!((s.y - spring).abs() < 1e-20, "{s:?}");
        assert!((t.y - (spring + dashpot)).abs() < 1e-18, "{t:?}");
        let cap = 0.1 * r * f_n;
        let mut steps = 0;
        while s.norm() < cap * (1.0 - 1e-12) {
            torque::<ElasticPlastic>(&P, &n, &omega, r, (k_n, 0.0), forces, inertia, &mut s, dt);
            steps += 1;
        }
        assert!((steps as f64 - cap / (k_r * dt)).abs() < 2.0, "{steps} steps to the cap");
        let t = torque::<ElasticPlastic>(&P, &n, &omega, r, (k_n, 0.0), forces, inertia, &mut s, dt);
        assert!((s.y + cap).abs() < 1e-15 * cap && (t.y + cap).abs() < 1e-15 * cap, "{s:?} {t:?}");
        let t = torque::<ElasticPlastic>(&P, &n, &omega, r, (k_n, 0.0), (0.0, 0.0), inertia, &mut s, dt);
        assert_eq!((t, s), (Vec3::zeros(), Vec3::zeros()));
    }

    /// EPSD2: the spring grows by −k_r ω_r Δt with k_r = k_t R*² (the law's tangential stiffness,
    /// not the normal one, and not μ_r), with no dashpot whatever η_r says, up to the same cap
    /// μ_r R* |F_n|; a law without a tangential spring (k_t = 0) gives no torque; the spring's
    /// energy is |M_k|²/(2 k_r) at that k_r.
    #[test]
    fn epsd2_spring_follows_the_tangential_stiffness_without_dashpot() {
        let n = Vec3::z();
        let (r, k_n, k_t, f_n, inertia, dt) = (5e-3, 1e5, 7e4, 2.0, 1e-7, 1e-6);
        let forces = (1.5, f_n);
        let k_r = k_t * r * r;
        let omega = Vec3::new(0.0, 1.0, 0.0);
        let mut s = Vec3::zeros();
        let t = torque::<TangentialElasticPlastic>(&P, &n, &omega, r, (k_n, k_t), forces, inertia, &mut s, dt);
        assert!((s.y + k_r * dt).abs() < 1e-20 && t == s, "spring {s:?}, torque {t:?}: no dashpot");
        assert_eq!(RollingModel::Epsd2.spring_stiffness(&P, k_n, k_t, r), k_r);
        let u = spring_energy(RollingModel::Epsd2, &P, (k_n, k_t), r, &s);
        assert!((u - 0.5 * (k_r * dt).powi(2) / k_r).abs() < 1e-30, "{u}");
        let cap = 0.1 * r * f_n;
        let mut steps = 0;
        while s.norm() < cap * (1.0 - 1e-12) {
            torque::<TangentialElasticPlastic>(&P, &n, &omega, r, (k_n, k_t), forces, inertia, &mut s, dt);
            steps += 1;
        }
        assert!((steps as f64 - cap / (k_r * dt)).abs() < 2.0, "{steps} steps to the cap");
        let mut s = Vec3::zeros();
        let t = torque::<TangentialElasticPlastic>(&P, &n, &omega, r, (k_n, 0.0), forces, inertia, &mut s, dt);
        assert_eq!((t, s), (Vec3::zeros(), Vec3::zeros()), "no tangential spring, no rolling spring");
    }

    /// The keys: ranges named, the wall's μ_r defaults to the grains'.
    #[test]
    fn keys_validate_and_give_the_wall_value() {
        let k = RollingKeys { model: RollingModel::Epsd, mu: 0.2, ..RollingKeys::default() };
        k.validate().unwrap();
        assert_eq!(k.rolling().wall.mu, 0.2);
        let k = RollingKeys { wall_mu: Some(0.05), ..k };
        assert_eq!(k.rolling().wall.mu, 0.05);
        let bad = RollingKeys { damping: 1.5, ..k.clone() };
        assert!(bad.validate().unwrap_err().to_string().contains("rolling.damping"));
        let bad = RollingKeys { mu: -1.0, ..k };
        assert!(bad.validate().unwrap_err().to_string().contains("rolling.mu"));
    }
}
