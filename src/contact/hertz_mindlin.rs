//! The Hertz-Mindlin law with materials (`[model] kind = "hertz_mindlin"`): the field's contact
//! law for elastic spheres (the one the benchmark tests of Chung & Ooi 2011 assume), with a
//! material for the grains and one for the walls, a rigid wall handled as the exact limit.
//!
//! - normal: Hertz, `F_n = (4/3) Y* √(R*) δ^{3/2}` (Johnson, *Contact Mechanics*, eq. 4.23), with
//!   the effective modulus of the two materials `1/Y* = (1 − ν_i²)/Y_i + (1 − ν_j²)/Y_j`
//!   (eq. 4.22), plus the damping of Tsuji, Tanaka & Ishida (Powder Technol. 71, 239, 1992) from a
//!   restitution coefficient: `γ_n = −2 √(5/6) β √(S_n m*)`, `S_n = 2 Y* √(R* δ)`,
//!   `β = ln e / √(ln² e + π²)` (e = 1: undamped);
//! - tangential: Mindlin's no-slip stiffness `k_t = 8 G* √(R* δ)` (Mindlin, J. Appl. Mech. 16, 259,
//!   1949), `1/G* = (2 − ν_i)/G_i + (2 − ν_j)/G_j` with `G = Y/(2(1 + ν))`, the same damping form
//!   with `S_t = k_t`, and the Coulomb limit `|F_t| ≤ μ |F_n|` on an incremental spring.
//!
//! This is the family of LIGGGHTS' `hertz tangential history`, whose documentation gives the same
//! expressions (docs/model.md §2 and §4): the force is [`LiggghtsHertzHistory`]'s body, run with the
//! pair's Y*, G*, β and μ. What this law adds is the pairing of materials. A rigid wall
//! (`wall_young` unset) contributes nothing to `1/Y*` and `1/G*`: `Y* = Y/(1 − ν²)` and
//! `G* = G/(2 − ν)` of the grain alone, exactly, not through a large modulus.

use super::lanes::{Lane, LaneGeometry, LaneHistory, V3};
use super::{ContactLaw, EffectiveModulus, LawKeys, LiggghtsHertzHistory, Linearise, StoredEnergy, normal};
use crate::error::{non_negative, positive};
use crate::{Error, Vec3};
use serde::{Deserialize, Serialize};

/// One elastic material: Young's modulus (Pa) and Poisson ratio.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Young's modulus Y (Pa).
    pub young: f64,
    /// Poisson ratio ν, in (−1, 0.5).
    pub poisson: f64,
}

impl Material {
    /// This material's share of `1/Y*`, `(1 − ν²)/Y` (1/Pa); `None` (a rigid body) shares nothing.
    fn normal_compliance(m: Option<Material>) -> f64 {
        m.map_or(0.0, |m| (1.0 - m.poisson * m.poisson) / m.young)
    }
    /// This material's share of `1/G*`, `(2 − ν)/G = 2 (2 − ν)(1 + ν)/Y` (1/Pa); rigid: nothing.
    fn shear_compliance(m: Option<Material>) -> f64 {
        m.map_or(0.0, |m| 2.0 * (2.0 - m.poisson) * (1.0 + m.poisson) / m.young)
    }
}

/// The Hertz-Mindlin law of one pair of materials (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HertzMindlin(pub LiggghtsHertzHistory);

impl HertzMindlin {
    /// The law between a body of material `a` and one of material `b` (`None`: rigid; not both),
    /// restitution `restitution` in (0, 1], friction `mu`, the normal force clipped at zero when
    /// `limit_force`.
    pub fn of_pair(a: Material, b: Option<Material>, restitution: f64, mu: f64, limit_force: bool) -> Self {
        let y_star = 1.0 / (Material::normal_compliance(Some(a)) + Material::normal_compliance(b));
        let g_star = 1.0 / (Material::shear_compliance(Some(a)) + Material::shear_compliance(b));
        Self(LiggghtsHertzHistory {
            y_star: EffectiveModulus(y_star),
            g_star,
            beta: normal::liggghts_beta(restitution),
            mu,
            limit_force,
        })
    }
}

/// The scene defaults ([`HertzMindlinKeys::default`]).
impl Default for HertzMindlin {
    fn default() -> Self {
        HertzMindlinKeys::default().laws().0
    }
}

impl ContactLaw for HertzMindlin {
    const HAS_HISTORY: bool = true;
    /// [`LiggghtsHertzHistory`]'s body with this pair's moduli.
    #[inline(always)]
    fn force_lanes<T: Lane>(&self, g: &LaneGeometry<T>, h: &mut LaneHistory<T>, dt: f64) -> (T, V3<T>) {
        self.0.force_lanes(g, h, dt)
    }
    #[inline(always)]
    fn normal_stiffness_lanes<T: Lane>(&self, r_eff: T, overlap: T) -> T {
        self.0.normal_stiffness_lanes(r_eff, overlap)
    }
    #[inline(always)]
    fn tangential_stiffness_lanes<T: Lane>(&self, r_eff: T, overlap: T) -> T {
        self.0.tangential_stiffness_lanes(r_eff, overlap)
    }
    fn with_friction(self, mu_static: f64, mu_dynamic: f64) -> Self {
        Self(self.0.with_friction(mu_static, mu_dynamic))
    }
}

impl Linearise for HertzMindlin {
    fn linearise(&self, r_eff: f64, m_eff: f64, overlap: f64) -> (f64, f64) {
        self.0.linearise(r_eff, m_eff, overlap)
    }
    fn modulus(&self) -> EffectiveModulus {
        self.0.modulus()
    }
    fn linearise_tangential(&self, r_eff: f64, m_eff: f64, overlap: f64) -> Option<(f64, f64)> {
        self.0.linearise_tangential(r_eff, m_eff, overlap)
    }
}

impl StoredEnergy for HertzMindlin {
    fn elastic_normal(&self, r_eff: f64, overlap: f64) -> f64 {
        self.0.elastic_normal(r_eff, overlap)
    }
    fn normal_potential(&self, r_eff: f64, overlap: f64) -> f64 {
        self.0.normal_potential(r_eff, overlap)
    }
    fn spring_energy(&self, r_eff: f64, overlap: f64, spring: &Vec3) -> f64 {
        self.0.spring_energy(r_eff, overlap, spring)
    }
}

/// The keys of `[model] kind = "hertz_mindlin"`: the grains' material and their pair's
/// restitution and friction; the walls' material (unset: rigid) and the grain-wall pair's.
/// Defaults: the grains of the LIGGGHTS defaults (Y = 1.485e8 Pa, ν = 0.1, e = 0.5, μ = 0.6) and
/// rigid walls with the grains' e and μ.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HertzMindlinKeys {
    /// Young's modulus of the grains (Pa).
    pub young: f64,
    /// Poisson ratio of the grains, in (−1, 0.5).
    pub poisson: f64,
    /// Restitution of grain-grain impacts, in (0, 1].
    pub restitution: f64,
    /// Friction coefficient of grain-grain contacts.
    pub friction: f64,
    /// Young's modulus of the walls (Pa); unset: rigid walls.
    pub wall_young: Option<f64>,
    /// Poisson ratio of the walls (read only with `wall_young`), in (−1, 0.5).
    pub wall_poisson: f64,
    /// Restitution of grain-wall impacts; unset: `restitution`.
    pub wall_restitution: Option<f64>,
    /// Friction coefficient of grain-wall contacts; unset: `friction`.
    pub wall_friction: Option<f64>,
    /// Clip the normal force at zero (no attraction at the end of an impact); default off, as
    /// LIGGGHTS' `limitForce`.
    pub limit_force: bool,
}

impl Default for HertzMindlinKeys {
    fn default() -> Self {
        Self {
            young: 1.485e8,
            poisson: 0.1,
            restitution: 0.5,
            friction: 0.6,
            wall_young: None,
            wall_poisson: 0.3,
            wall_restitution: None,
            wall_friction: None,
            limit_force: false,
        }
    }
}

impl HertzMindlinKeys {
    /// The grains' material.
    pub fn grain_material(&self) -> Material {
        Material { young: self.young, poisson: self.poisson }
    }
    /// The walls' material, `None` for rigid walls.
    pub fn wall_material(&self) -> Option<Material> {
        self.wall_young.map(|young| Material { young, poisson: self.wall_poisson })
    }
}

impl LawKeys for HertzMindlinKeys {
    type Law = HertzMindlin;

    fn laws(&self) -> (HertzMindlin, HertzMindlin) {
        let grain = self.grain_material();
        let pair = HertzMindlin::of_pair(grain, Some(grain), self.restitution, self.friction, self.limit_force);
        let wall = HertzMindlin::of_pair(
            grain,
            self.wall_material(),
            self.wall_restitution.unwrap_or(self.restitution),
            self.wall_friction.unwrap_or(self.friction),
            self.limit_force,
        );
        (pair, wall)
    }

    fn validate(&self) -> Result<(), Error> {
        let poisson = |key: &str, nu: f64| {
            if nu > -1.0 && nu < 0.5 { Ok(()) } else { Err(Error::invalid(key, nu, "-1 < poisson < 0.5")) }
        };
        let restitution = |key: &str, e: f64| {
            if e > 0.0 && e <= 1.0 { Ok(()) } else { Err(Error::invalid(key, e, "0 < restitution <= 1")) }
        };
        positive("model.young", self.young, "Pa")?;
        poisson("model.poisson", self.poisson)?;
        restitution("model.restitution", self.restitution)?;
        non_negative("model.friction", self.friction, "")?;
        if let Some(y) = self.wall_young {
            positive("model.wall_young", y, "Pa")?;
            poisson("model.wall_poisson", self.wall_poisson)?;
        }
        restitution("model.wall_restitution", self.wall_restitution.unwrap_or(self.restitution))?;
        non_negative("model.wall_friction", self.wall_friction.unwrap_or(self.friction), "")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{ContactGeometry, TangentialHistory};

    /// Two grains of one material get the moduli of the one-material LIGGGHTS law (the same
    /// expressions, to rounding), and so its forces.
    #[test]
    fn one_material_is_the_liggghts_law() {
        let (y, nu, e, mu) = (7.0e10, 0.33, 0.8, 0.4);
        let m = Material { young: y, poisson: nu };
        let hm = HertzMindlin::of_pair(m, Some(m), e, mu, false).0;
        let lg = LiggghtsHertzHistory::from_material(y, nu, e, mu);
        assert!((hm.y_star.0 / lg.y_star.0 - 1.0).abs() < 1e-15, "{hm:?} {lg:?}");
        assert!((hm.g_star / lg.g_star - 1.0).abs() < 1e-15, "{hm:?} {lg:?}");
        assert_eq!((hm.beta, hm.mu), (lg.beta, lg.mu));
    }

    /// A rigid wall is the exact limit: `Y* = Y/(1 − ν²)`, `G* = Y/(2 (2 − ν)(1 + ν))` of the grain,
    /// and a wall of modulus 1e6 × the grain's is within 1e-5 of it.
    #[test]
    fn a_rigid_wall_is_the_exact_limit() {
        let m = Material { young: 4.5e10, poisson: 0.35 };
        let rigid = HertzMindlin::of_pair(m, None, 1.0, 0.0, false).0;
        assert_eq!(rigid.y_star.0, 1.0 / ((1.0 - 0.35 * 0.35) / 4.5e10));
        assert_eq!(rigid.g_star, 1.0 / (2.0 * (2.0 - 0.35) * (1.35) / 4.5e10));
        let stiff = HertzMindlin::of_pair(m, Some(Material { young: 4.5e16, poisson: 0.2 }), 1.0, 0.0, false).0;
        assert!((stiff.y_star.0 / rigid.y_star.0 - 1.0).abs() < 1e-5);
        assert!((stiff.g_star / rigid.g_star - 1.0).abs() < 1e-5);
    }

    /// The scene keys: grain-grain from the grains' material, grain-wall from the pair with the
    /// wall's (rigid by default), each with its own e and μ; a bad key is named.
    #[test]
    fn keys_give_the_pair_and_the_wall_laws() {
        let k = HertzMindlinKeys {
            young: 2e11,
            poisson: 0.29,
            wall_young: Some(7e10),
            wall_poisson: 0.33,
            wall_restitution: Some(0.9),
            wall_friction: Some(0.2),
            ..HertzMindlinKeys::default()
        };
        k.validate().unwrap();
        let (pair, wall) = k.laws();
        let g = Material { young: 2e11, poisson: 0.29 };
        assert_eq!(pair, HertzMindlin::of_pair(g, Some(g), 0.5, 0.6, false));
        assert_eq!(wall, HertzMindlin::of_pair(g, Some(Material { young: 7e10, poisson: 0.33 }), 0.9, 0.2, false));
        let bad = HertzMindlinKeys { wall_young: Some(-1.0), ..k.clone() };
        assert!(bad.validate().unwrap_err().to_string().contains("model.wall_young"));
        let bad = HertzMindlinKeys { wall_restitution: Some(1.5), ..k };
        assert!(bad.validate().unwrap_err().to_string().contains("model.wall_restitution"));
    }

    /// The normal force at rest is Hertz's `(4/3) Y* √R δ^{3/2}` with the pair's modulus; the
    /// tangential force of a first small displacement is Mindlin's `k_t = 8 G* √(R δ)` times it.
    #[test]
    fn forces_are_hertz_and_mindlin() {
        let a = Material { young: 4.8e10, poisson: 0.2 };
        let b = Material { young: 2.0e11, poisson: 0.3 };
        let law = HertzMindlin::of_pair(a, Some(b), 1.0, 0.5, false);
        let y_star = 1.0 / ((1.0 - 0.04) / 4.8e10 + (1.0 - 0.09) / 2.0e11);
        let g_star = 1.0 / (2.0 * 1.8 * 1.2 / 4.8e10 + 2.0 * 1.7 * 1.3 / 2.0e11);
        let (r, delta, dt) = (5e-3, 1e-6, 1e-7);
        let vt = Vec3::new(1e-3, 0.0, 0.0);
        let g = ContactGeometry::pair(Vec3::z(), delta, 0.0, vt, r, 1e-3);
        let mut h = TangentialHistory::NEW;
        let f = law.force(&g, &mut h, dt);
        let hertz = 4.0 / 3.0 * y_star * r.sqrt() * delta.powf(1.5);
        assert!((f.normal / hertz - 1.0).abs() < 1e-12, "{} against {hertz}", f.normal);
        let mindlin = -8.0 * g_star * (r * delta).sqrt() * vt.x * dt;
        assert!((f.tangential.x / mindlin - 1.0).abs() < 1e-12, "{} against {mindlin}", f.tangential.x);
    }
}
