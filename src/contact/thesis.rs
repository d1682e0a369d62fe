//! The thesis contact law (chapter 4) and its scene keys: Kuwabara-Kono viscoelastic Hertz clipped
//! at zero (eq. 4.13-4.15) and the Cundall-Strack spring with static/dynamic friction after Luding
//! (eq. 4.16-4.18). `[model] kind = "thesis"` (the default).

use super::lanes::{Lane, LaneGeometry, LaneHistory, V3};
use super::{
    ContactLaw, CundallStrackLuding, EffectiveModulus, HertzCoefficient, LawKeys, Linearise, SlipRule, SpringReference,
    SpringRotation, StoredEnergy, normal, tangential,
};
use crate::Error;
use crate::Vec3;
use crate::error::{non_negative, positive};
use serde::{Deserialize, Serialize};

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

impl ThesisContact {
    /// [`ThesisContact::THESIS`] with the stiff spring of thesis §5.3, k_t = 1e5 N/m.
    pub const THESIS_STIFF: Self = {
        let mut law = Self::THESIS;
        law.tangential.stiffness = 1e5;
        law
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
    /// [`normal::kuwabara_kono_lanes`] (eq. 4.14-4.15), then
    /// [`tangential::cundall_strack_luding_lanes`] (eq. 4.16-4.18) integrating the spring at the
    /// rate its [`SpringReference`] names.
    #[inline(always)]
    fn force_lanes<T: Lane>(&self, g: &LaneGeometry<T>, h: &mut LaneHistory<T>, dt: f64) -> (T, V3<T>) {
        let fn_ = normal::kuwabara_kono_lanes(self.e, self.damping, g.r_eff, g.overlap, g.overlap_rate);
        let vt = &g.tangential_velocity;
        let rate = match self.tangential.reference {
            SpringReference::Relative => *vt,
            SpringReference::ContactPoint => g.contact_point_velocity,
        };
        let ft = tangential::cundall_strack_luding_lanes(&self.tangential, &g.normal, vt, &rate, fn_, dt, h);
        (fn_, ft)
    }

    /// `E √(R* ξ)`: the elastic part of eq. 4.14 (eq. 4.13) over ξ.
    #[inline(always)]
    fn normal_stiffness_lanes<T: Lane>(&self, r_eff: T, overlap: T) -> T {
        T::splat(self.e.0) * (r_eff * overlap).sqrt()
    }

    /// The constant `k_t` of eq. 4.17.
    #[inline(always)]
    fn tangential_stiffness_lanes<T: Lane>(&self, _r_eff: T, _overlap: T) -> T {
        T::splat(self.tangential.stiffness)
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

/// The elastic part of eq. 4.14 is eq. 4.13 (potential `(2/5) E √R ξ^{5/2}`); the spring of
/// eq. 4.17 stores `½ k_t |ζ|²`.
impl StoredEnergy for ThesisContact {
    fn elastic_normal(&self, r_eff: f64, overlap: f64) -> f64 {
        normal::hertz_elastic(self.e, r_eff, overlap)
    }
    fn normal_potential(&self, r_eff: f64, overlap: f64) -> f64 {
        normal::hertz_potential(self.e, r_eff, overlap)
    }
    fn spring_energy(&self, _r_eff: f64, _overlap: f64, spring: &Vec3) -> f64 {
        0.5 * self.tangential.stiffness * spring.norm_squared()
    }
}

impl Linearise for ThesisContact {
    fn linearise(&self, r_eff: f64, _m: f64, overlap: f64) -> (f64, f64) {
        // F = E sqrt(R) (ξ^{3/2} + A ξ^{1/2} ξ̇): dF/dξ = (3/2) E sqrt(R ξ), c = E A sqrt(R ξ) (eq. 4.14).
        let root = (r_eff * overlap).sqrt();
        (1.5 * self.e.0 * root, self.e.0 * self.damping * root)
    }
    fn modulus(&self) -> EffectiveModulus {
        self.e.to_effective_modulus()
    }
    fn peak_overlap(&self, r_eff: f64, m_eff: f64, impact_speed: f64) -> f64 {
        // The damping alone would stop the approach at m* v0 = (2/3) E sqrt(R) A ξ^{3/2} (integrate
        // m* dv = −E sqrt(R) A sqrt(ξ) dξ); the elastic term only shortens the approach, so the peak
        // overlap is below both this and the elastic bound. Over-damped contacts stop far earlier.
        let damped = (1.5 * m_eff * impact_speed / (self.e.0 * r_eff.sqrt() * self.damping)).powf(2.0 / 3.0);
        normal::hertz_max_overlap(self.modulus(), r_eff, m_eff, impact_speed).min(damped)
    }
    fn linearise_tangential(&self, _r: f64, _m: f64, _o: f64) -> Option<(f64, f64)> {
        Some((self.tangential.stiffness, self.tangential.damping))
    }
}

/// The keys of `[model] kind = "thesis"`, in the scene's units; defaults: the thesis values
/// ([`ThesisContact::THESIS`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ThesisKeys {
    /// Elastic coefficient E of eq. 4.13 (Pa), not Young's modulus; thesis 1e8.
    pub e: f64,
    /// Normal damping A of eq. 4.14 (s); thesis 0.01.
    pub damping: f64,
    /// Static friction μs; thesis 0.8.
    pub mu_static: f64,
    /// Dynamic friction μd ≤ μs; thesis 0.6.
    pub mu_dynamic: f64,
    /// Tangential spring k_t (N/m); thesis 100 (and 1e5, section 5.3).
    pub k_t: f64,
    /// Tangential damping γ_t (kg/s); thesis 0.1.
    pub gamma_t: f64,
    /// Which reading of eq. 4.18's switch between static and dynamic friction: `"hysteresis"`
    /// (Luding 2008, the default), `"reset_to_dynamic"` or `"cap_at_static"` ([`SlipRule`]).
    pub slip_rule: SlipRule,
    /// How the spring follows the tangent plane: `"keep_length"` (Luding 2008, the default) or
    /// `"project"` ([`SpringRotation`]).
    pub spring_rotation: SpringRotation,
    /// Which points the spring joins: `"relative"` (the two bodies' material points, Luding 2008,
    /// the default) or `"contact_point"` (the grain's material point and the current contact point,
    /// thesis Fig. 9) ([`SpringReference`]).
    pub spring: SpringReference,
    /// Static friction of grain-wall contacts; unset: `mu_static`.
    pub wall_mu_static: Option<f64>,
    /// Dynamic friction of grain-wall contacts, ≤ the wall's static one; unset: `mu_dynamic`.
    pub wall_mu_dynamic: Option<f64>,
}

impl Default for ThesisKeys {
    fn default() -> Self {
        let t = ThesisContact::THESIS;
        Self {
            e: t.e.0,
            damping: t.damping,
            mu_static: t.tangential.mu_static,
            mu_dynamic: t.tangential.mu_dynamic,
            k_t: t.tangential.stiffness,
            gamma_t: t.tangential.damping,
            slip_rule: t.tangential.slip,
            spring_rotation: t.tangential.rotation,
            spring: t.tangential.reference,
            wall_mu_static: None,
            wall_mu_dynamic: None,
        }
    }
}

impl ThesisKeys {
    /// Friction coefficients (static, dynamic) of the grain-wall contacts: the wall keys, or the
    /// grains' values where unset.
    pub fn wall_friction(&self) -> (f64, f64) {
        (self.wall_mu_static.unwrap_or(self.mu_static), self.wall_mu_dynamic.unwrap_or(self.mu_dynamic))
    }
}

impl LawKeys for ThesisKeys {
    type Law = ThesisContact;

    fn laws(&self) -> (ThesisContact, ThesisContact) {
        let law = ThesisContact {
            e: HertzCoefficient(self.e),
            damping: self.damping,
            tangential: CundallStrackLuding {
                mu_static: self.mu_static,
                mu_dynamic: self.mu_dynamic,
                stiffness: self.k_t,
                damping: self.gamma_t,
                slip: self.slip_rule,
                rotation: self.spring_rotation,
                reference: self.spring,
            },
        };
        let (mu_static, mu_dynamic) = self.wall_friction();
        (law, law.with_friction(mu_static, mu_dynamic))
    }

    fn validate(&self) -> Result<(), Error> {
        positive("model.e", self.e, "Pa")?;
        non_negative("model.damping", self.damping, "s")?;
        non_negative("model.mu_static", self.mu_static, "")?;
        if !(self.mu_dynamic >= 0.0 && self.mu_dynamic <= self.mu_static) {
            return Err(Error::invalid(
                "model.mu_dynamic",
                self.mu_dynamic,
                &format!("0 <= mu_dynamic <= mu_static = {}", self.mu_static),
            ));
        }
        positive("model.k_t", self.k_t, "N/m")?;
        non_negative("model.gamma_t", self.gamma_t, "kg/s")?;
        let (ws, wd) = self.wall_friction();
        non_negative("model.wall_mu_static", ws, "")?;
        if !(wd >= 0.0 && wd <= ws) {
            return Err(Error::invalid(
                "model.wall_mu_dynamic",
                wd,
                &format!("0 <= wall_mu_dynamic <= wall_mu_static = {ws}"),
            ));
        }
        Ok(())
    }
}
