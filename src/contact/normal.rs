//! Normal contact force laws, each a pure function of the contact geometry.
//!
//! Sign conventions used throughout: the overlap `ξ = R_i + R_j − |r_j − r_i|` (m) is
//! positive in contact; the overlap rate `ξ̇` (m/s) is positive while the grains approach.
//! A returned normal force (N) is the magnitude of the repulsion; positive pushes apart.
//!
//! Two conventions for the elastic constant coexist in the literature and are kept
//! apart by the types here:
//! - the thesis writes `f = E sqrt(R_eff) ξ^{3/2}` (eq. 4.13) with `E = (2/3) Y/(1 − ν²)`
//!   the *coefficient of the law itself* ([`HertzCoefficient`]);
//! - Hertz/Johnson and LIGGGHTS write `f = (4/3) Y* sqrt(R*) ξ^{3/2}` with the effective
//!   modulus `1/Y* = (1 − ν_i²)/Y_i + (1 − ν_j²)/Y_j` ([`EffectiveModulus`]).
//!
//! For equal materials `E = (4/3) Y*`. See `docs/model.md` for the full mapping.

use serde::{Deserialize, Serialize};

/// The thesis' elastic coefficient `E` of eq. 4.13 (Pa): the Hertz law is `f = E sqrt(R_eff) ξ^{3/2}`.
///
/// Not Young's modulus: for two grains of one material `E = (2/3) Y/(1 − ν²) = (4/3) Y*`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HertzCoefficient(pub f64);

/// The effective Young's modulus `Y*` of a contact (Pa), `1/Y* = (1 − ν_i²)/Y_i + (1 − ν_j²)/Y_j`
/// (Johnson, *Contact Mechanics*, eq. 4.22). The Hertz law is `f = (4/3) Y* sqrt(R*) ξ^{3/2}`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EffectiveModulus(pub f64);

impl EffectiveModulus {
    /// `Y*` of two materials with Young's moduli `y_i`, `y_j` (Pa) and Poisson ratios `nu_i`, `nu_j`.
    pub fn of_pair(y_i: f64, nu_i: f64, y_j: f64, nu_j: f64) -> Self {
        Self(1.0 / ((1.0 - nu_i * nu_i) / y_i + (1.0 - nu_j * nu_j) / y_j))
    }

    /// The thesis coefficient of eq. 4.13 that gives the same elastic force: `E = (4/3) Y*`.
    pub fn to_thesis(self) -> HertzCoefficient {
        HertzCoefficient(4.0 / 3.0 * self.0)
    }
}

impl HertzCoefficient {
    /// The effective modulus that gives the same elastic force: `Y* = (3/4) E`.
    pub fn to_effective_modulus(self) -> EffectiveModulus {
        EffectiveModulus(0.75 * self.0)
    }

    /// The thesis coefficient for two grains of one material, `E = (2/3) Y/(1 − ν²)` (thesis 4.2.1),
    /// from Young's modulus `y` (Pa) and Poisson ratio `nu`.
    pub fn from_young(y: f64, nu: f64) -> Self {
        Self(2.0 / 3.0 * y / (1.0 - nu * nu))
    }
}

/// Elastic Hertz force (N), thesis eq. 4.13: `f_n = E R_eff^{1/2} ξ^{3/2}`.
///
/// `e`: the thesis coefficient (Pa); `r_eff`: effective radius (m); `overlap`: ξ (m).
/// Returns 0 for ξ ≤ 0.
#[inline]
pub fn hertz_elastic(e: HertzCoefficient, r_eff: f64, overlap: f64) -> f64 {
    if overlap <= 0.0 {
        return 0.0;
    }
    hertz_elastic_lanes(e, r_eff, overlap)
}

/// The elastic energy of eq. 4.13 (J): `∫₀^ξ E √R s^{3/2} ds = (2/5) E R_eff^{1/2} ξ^{5/2}`; 0 for
/// ξ ≤ 0. `e` (Pa), `r_eff` (m), `overlap` ξ (m).
#[inline]
pub fn hertz_potential(e: HertzCoefficient, r_eff: f64, overlap: f64) -> f64 {
    if overlap <= 0.0 {
        return 0.0;
    }
    0.4 * hertz_elastic(e, r_eff, overlap) * overlap
}

/// [`hertz_elastic`] over lanes, the one body of eq. 4.13 (lanes apart carry garbage that the
/// caller discards).
#[inline(always)]
pub fn hertz_elastic_lanes<T: crate::contact::lanes::Lane>(e: HertzCoefficient, r_eff: T, overlap: T) -> T {
    T::splat(e.0) * (r_eff * overlap).sqrt() * overlap
}

/// Viscoelastic Hertz force of Kuwabara & Kono (1987) and Brilliantov et al. (PRE 53, 5382, 1996),
/// clipped at zero, thesis eq. 4.14-4.15 (N):
///
/// `f_n = max(0, E R_eff^{1/2} (ξ^{3/2} + A ξ^{1/2} ξ̇))`.
///
/// `damping` is the thesis' `A` (s). Brilliantov et al. write the same law as
/// `ρ ξ^{3/2} + (3/2) A_B ρ ξ^{1/2} ξ̇`, so `A = (3/2) A_B` (see `docs/model.md`).
/// The clip of eq. 4.15 removes the attraction the damping term would give at the end of
/// a collision.
#[inline]
pub fn kuwabara_kono(e: HertzCoefficient, damping: f64, r_eff: f64, overlap: f64, overlap_rate: f64) -> f64 {
    if overlap <= 0.0 {
        return 0.0;
    }
    kuwabara_kono_lanes(e, damping, r_eff, overlap, overlap_rate)
}

/// [`kuwabara_kono`] over lanes, the one body of eq. 4.14-4.15 (`E √(R ξ)`, times `ξ + A ξ̇`,
/// clipped at zero), without the branch on the overlap: lanes apart carry garbage that the caller
/// discards.
#[inline(always)]
pub fn kuwabara_kono_lanes<T: crate::contact::lanes::Lane>(
    e: HertzCoefficient,
    damping: f64,
    r_eff: T,
    overlap: T,
    overlap_rate: T,
) -> T {
    let root = (r_eff * overlap).sqrt();
    let f = T::splat(e.0) * root * (overlap + T::splat(damping) * overlap_rate);
    f.max(T::splat(0.0))
}

/// The damping parameter `β` of the LIGGGHTS Hertz law from a restitution coefficient `e`:
/// `β = ln e / sqrt(ln² e + π²)` (LIGGGHTS 3.8 documentation of `pair gran`, model `hertz`; the
/// mapping is the one of the linear spring-dashpot, Tsuji, Tanaka & Ishida, Powder Technol. 71,
/// 239, 1992). `β < 0` for `e < 1`, and `β = 0` for `e = 1`.
pub fn liggghts_beta(restitution: f64) -> f64 {
    let l = restitution.ln();
    l / (l * l + std::f64::consts::PI * std::f64::consts::PI).sqrt()
}

/// The LIGGGHTS 3.8 `hertz` normal force (N), from its documentation of `pair gran model hertz`:
///
/// `k_n = (4/3) Y* sqrt(R* δ)`, `S_n = 2 Y* sqrt(R* δ)`, `γ_n = −2 sqrt(5/6) β sqrt(S_n m*)`,
/// `F_n = k_n δ + γ_n δ̇` (LIGGGHTS writes `− γ_n v_n` with `v_n = −δ̇`).
///
/// `y_star`: effective modulus (Pa); `beta` from [`liggghts_beta`]; `r_eff` (m), `m_eff` (kg);
/// `overlap` δ (m) and `overlap_rate` δ̇ (m/s, positive approaching). The factor `2 sqrt(5/6)`
/// comes from Tsuji et al. (1992). When `limit_force` is false (the LIGGGHTS default,
/// `limitForce off`) the force may become attractive at the end of a collision.
#[inline]
pub fn liggghts_hertz(
    y_star: EffectiveModulus,
    beta: f64,
    r_eff: f64,
    m_eff: f64,
    overlap: f64,
    overlap_rate: f64,
    limit_force: bool,
) -> f64 {
    if overlap <= 0.0 {
        return 0.0;
    }
    let root = (r_eff * overlap).sqrt();
    let k_n = 4.0 / 3.0 * y_star.0 * root;
    let s_n = 2.0 * y_star.0 * root;
    let gamma_n = -2.0 * (5.0f64 / 6.0).sqrt() * beta * (s_n * m_eff).sqrt();
    let f = k_n * overlap + gamma_n * overlap_rate;
    if limit_force { f.max(0.0) } else { f }
}

/// `2 sqrt(π) Γ(7/5) / Γ(9/10)`: the duration of an elastic Hertz collision in units of
/// `δ_max / v0` (Landau & Lifshitz, *Theory of Elasticity*, §9, problem; Johnson, *Contact
/// Mechanics*, §11.4).
pub const HERTZ_DURATION_FACTOR: f64 = 2.943_275;

/// Peak overlap of an elastic Hertz collision (m), `δ_max = (15 m* v0² / (16 Y* sqrt(R*)))^{2/5}`,
/// from energy conservation with `F = (4/3) Y* sqrt(R*) ξ^{3/2}`.
pub fn hertz_max_overlap(y_star: EffectiveModulus, r_eff: f64, m_eff: f64, impact_speed: f64) -> f64 {
    (15.0 * m_eff * impact_speed * impact_speed / (16.0 * y_star.0 * r_eff.sqrt())).powf(0.4)
}
