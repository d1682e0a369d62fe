//! The LIGGGHTS 3.8 `pair_style gran model hertz tangential history` law and its scene keys:
//! `[model] kind = "liggghts"`, the law of the side-by-side validation (docs/validation.md).

use super::lanes::{Lane, LaneGeometry, LaneHistory, V3};
use super::{
    ContactForce, ContactGeometry, ContactLaw, EffectiveModulus, LawKeys, Linearise, StoredEnergy, TangentialHistory,
};
use super::{normal, tangential};
use crate::Error;
use crate::error::{non_negative, positive};
use serde::{Deserialize, Serialize};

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
    /// [`normal::liggghts_hertz`] and [`tangential::liggghts_history_lanes`] with their square
    /// roots shared: `√(R*δ)` once for `k_n`, `s_n` and `k_t`, and `√(√(R*δ) m*)` once for both
    /// dampings (`γ = −2√(5/6) β √(s m*)` with `s_n = 2Y*√(R*δ)`, `k_t = 8G*√(R*δ)`). Equal to the
    /// plain composition [`LiggghtsHertzHistory::force_reference`] to rounding (tested).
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

    /// `k_n = (4/3) Y* √(R* δ)`, the Hertz spring of LIGGGHTS' `hertz` model over δ.
    #[inline(always)]
    fn normal_stiffness_lanes<T: Lane>(&self, r_eff: T, overlap: T) -> T {
        T::splat(4.0 / 3.0 * self.y_star.0) * (r_eff * overlap).sqrt()
    }

    /// `k_t = 8 G* √(R* δ)`, the Mindlin spring of LIGGGHTS' `tangential history`.
    #[inline(always)]
    fn tangential_stiffness_lanes<T: Lane>(&self, r_eff: T, overlap: T) -> T {
        T::splat(8.0 * self.g_star) * (r_eff * overlap).sqrt()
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

/// The elastic part of the LIGGGHTS `hertz` force is `k_n δ = (4/3) Y* √(R*) δ^{3/2}`, potential
/// `(8/15) Y* √(R*) δ^{5/2}`; its history spring stores `½ k_t |ζ|²` with `k_t = 8 G* √(R* δ)`,
/// which changes with the overlap at a fixed ζ: energy the law gives or takes without work, which
/// the ledger books with the tangential dissipation (it can make that entry negative).
impl StoredEnergy for LiggghtsHertzHistory {
    fn elastic_normal(&self, r_eff: f64, overlap: f64) -> f64 {
        if overlap <= 0.0 {
            return 0.0;
        }
        4.0 / 3.0 * self.y_star.0 * (r_eff * overlap).sqrt() * overlap
    }
    fn normal_potential(&self, r_eff: f64, overlap: f64) -> f64 {
        0.4 * self.elastic_normal(r_eff, overlap) * overlap
    }
    fn spring_energy(&self, r_eff: f64, overlap: f64, spring: &crate::Vec3) -> f64 {
        if overlap <= 0.0 {
            return 0.0;
        }
        0.5 * 8.0 * self.g_star * (r_eff * overlap).sqrt() * spring.norm_squared()
    }
}

impl Linearise for LiggghtsHertzHistory {
    fn linearise(&self, r_eff: f64, m_eff: f64, overlap: f64) -> (f64, f64) {
        // F = (4/3) Y* sqrt(R δ) δ + γ_n δ̇: dF/dδ = 2 Y* sqrt(R δ) = S_n; γ_n = −2 sqrt(5/6) β sqrt(S_n m*).
        let s_n = 2.0 * self.y_star.0 * (r_eff * overlap).sqrt();
        (s_n, -2.0 * (5.0f64 / 6.0).sqrt() * self.beta * (s_n * m_eff).sqrt())
    }
    fn modulus(&self) -> EffectiveModulus {
        self.y_star
    }
    fn linearise_tangential(&self, r_eff: f64, m_eff: f64, overlap: f64) -> Option<(f64, f64)> {
        let s_t = 8.0 * self.g_star * (r_eff * overlap).sqrt();
        Some((s_t, -2.0 * (5.0f64 / 6.0).sqrt() * self.beta * (s_t * m_eff).sqrt()))
    }
}

/// The keys of `[model] kind = "liggghts"`: one material for all grains; defaults Y = 1.485e8 Pa
/// (the Young's modulus that gives the thesis' E = 1e8 Pa at ν = 0.1, Y = (3/2)(1 − ν²) E),
/// ν = 0.1, e = 0.5, μ = 0.6.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LiggghtsKeys {
    /// Young's modulus Y (Pa).
    pub young: f64,
    /// Poisson ratio ν.
    pub poisson: f64,
    /// Coefficient of restitution e in (0, 1].
    pub restitution: f64,
    /// Friction coefficient μ.
    pub friction: f64,
    /// Clip the normal force at zero (`limitForce on`); LIGGGHTS' default is off.
    pub limit_force: bool,
    /// Friction coefficient of grain-wall contacts; unset: `friction`.
    pub wall_friction: Option<f64>,
}

impl Default for LiggghtsKeys {
    fn default() -> Self {
        Self { young: 1.485e8, poisson: 0.1, restitution: 0.5, friction: 0.6, limit_force: false, wall_friction: None }
    }
}

impl LawKeys for LiggghtsKeys {
    type Law = LiggghtsHertzHistory;

    fn laws(&self) -> (LiggghtsHertzHistory, LiggghtsHertzHistory) {
        let law = LiggghtsHertzHistory {
            limit_force: self.limit_force,
            ..LiggghtsHertzHistory::from_material(self.young, self.poisson, self.restitution, self.friction)
        };
        let mu = self.wall_friction.unwrap_or(self.friction);
        (law, law.with_friction(mu, mu))
    }

    fn validate(&self) -> Result<(), Error> {
        positive("model.young", self.young, "Pa")?;
        if !(self.poisson > -1.0 && self.poisson < 0.5) {
            return Err(Error::invalid("model.poisson", self.poisson, "-1 < poisson < 0.5"));
        }
        if !(self.restitution > 0.0 && self.restitution <= 1.0) {
            return Err(Error::invalid("model.restitution", self.restitution, "0 < restitution <= 1"));
        }
        non_negative("model.friction", self.friction, "")?;
        non_negative("model.wall_friction", self.wall_friction.unwrap_or(self.friction), "")
    }
}
