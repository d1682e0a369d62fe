//! A toy law, built for the tests only: a linear spring `F_n = k ξ`, no damping, no friction.
//! It shows what adding a law takes: this file and one line in the list of laws
//! (`scene/law.rs`); the tests there run it through the scene parser, the run, the checkpoint and
//! the time-step advice.

use super::lanes::{Lane, LaneGeometry, LaneHistory, V3};
use super::{ContactLaw, EffectiveModulus, LawKeys, Linearise, StoredEnergy};
use serde::{Deserialize, Serialize};

/// `F_n = k ξ` (N): a linear spring of stiffness `k` (N/m).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Toy {
    /// Spring stiffness k (N/m).
    pub stiffness: f64,
}

impl ContactLaw for Toy {
    const HAS_HISTORY: bool = false;
    fn force_lanes<T: Lane>(&self, g: &LaneGeometry<T>, _h: &mut LaneHistory<T>, _dt: f64) -> (T, V3<T>) {
        (T::splat(self.stiffness) * g.overlap, V3::zero())
    }
    fn normal_stiffness_lanes<T: Lane>(&self, _r_eff: T, _overlap: T) -> T {
        T::splat(self.stiffness)
    }
    fn tangential_stiffness_lanes<T: Lane>(&self, _r_eff: T, _overlap: T) -> T {
        T::splat(0.0)
    }
}

/// `F = k ξ`, `U = ½ k ξ²`; no spring.
impl StoredEnergy for Toy {
    fn elastic_normal(&self, _r: f64, overlap: f64) -> f64 {
        self.stiffness * overlap.max(0.0)
    }
    fn normal_potential(&self, _r: f64, overlap: f64) -> f64 {
        0.5 * self.stiffness * overlap.max(0.0).powi(2)
    }
    fn spring_energy(&self, _r: f64, _overlap: f64, _spring: &crate::Vec3) -> f64 {
        0.0
    }
}

impl Linearise for Toy {
    fn linearise(&self, _r: f64, _m: f64, _overlap: f64) -> (f64, f64) {
        (self.stiffness, 0.0)
    }
    /// Not a Hertz law: the two scales that read the modulus are given below.
    fn modulus(&self) -> EffectiveModulus {
        EffectiveModulus(f64::NAN)
    }
    /// `v0 √(m*/k)`: energy conservation of the linear spring.
    fn peak_overlap(&self, _r: f64, m_eff: f64, impact_speed: f64) -> f64 {
        impact_speed * (m_eff / self.stiffness).sqrt()
    }
    /// Half a period of the linear oscillator, `π √(m*/k)`.
    fn collision_time(&self, _r: f64, m_eff: f64, _v: f64) -> f64 {
        std::f64::consts::PI * (m_eff / self.stiffness).sqrt()
    }
}

/// `[model] kind = "toy"`: `stiffness` (N/m), default 1e4.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ToyKeys {
    /// Spring stiffness k (N/m).
    pub stiffness: f64,
}

impl Default for ToyKeys {
    fn default() -> Self {
        Self { stiffness: 1e4 }
    }
}

impl LawKeys for ToyKeys {
    type Law = Toy;
    fn laws(&self) -> (Toy, Toy) {
        (Toy { stiffness: self.stiffness }, Toy { stiffness: self.stiffness })
    }
    fn validate(&self) -> Result<(), crate::Error> {
        crate::error::positive("model.stiffness", self.stiffness, "N/m")
    }
}
