//! Contact laws: the normal and tangential forces of one contact, as pure functions.
//!
//! A contact law is a small `Copy` value that implements [`ContactLaw`]; the step is generic over
//! it, so the law is chosen once when a world is built and inlined in the hot loop (no dynamic
//! dispatch per contact). Each law is one body written over lanes ([`ContactLaw::force_lanes`]):
//! the pair sweep runs it four contacts at a time, the wall contacts and the analytic tests one at
//! a time through [`ContactLaw::force`], the same body on one `f64` lane, so every contact runs the
//! same operations. One file per law: [`thesis`], [`liggghts`], [`hertz_mindlin`].
//!
//! This module owns the force arithmetic only. It never sees the particle arrays: the caller
//! builds a [`ContactGeometry`] for the contact and applies the returned [`ContactForce`].

pub mod energy;
pub mod geometry;
pub mod hertz_mindlin;
pub mod liggghts;
pub mod normal;
pub mod rolling;
pub mod tangential;
pub mod thesis;
#[cfg(test)]
pub(crate) mod toy;

pub use energy::StoredEnergy;
pub use geometry::relative_kinematics;
pub use hertz_mindlin::{HertzMindlin, HertzMindlinKeys, Material};
pub use liggghts::{LiggghtsHertzHistory, LiggghtsKeys};
pub use thesis::{ThesisContact, ThesisKeys};

pub use normal::{EffectiveModulus, HertzCoefficient};
pub use rolling::{Rolling, RollingKeys, RollingModel, RollingParams};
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

/// A complete contact law: normal and tangential parts, written once over lanes
/// ([`ContactLaw::force_lanes`]); the one-contact form [`ContactLaw::force`] is that body at one
/// `f64` lane, so the walls, the tests and the pair sweep run the same operations.
pub trait ContactLaw: Copy + Send + Sync + std::fmt::Debug + Serialize + serde::de::DeserializeOwned + 'static {
    /// Whether the law keeps a tangential spring; a law without one never touches the history
    /// store, so frictionless contacts carry no history.
    const HAS_HISTORY: bool;

    /// The law's one body: the force of contacts in lanes ([`lanes`]), normal force magnitude (N)
    /// and tangential force on `i` (N) per lane, history updated in place. Lanes not in contact
    /// may carry any geometry (the caller discards their result and history); nothing may panic
    /// on it. Branch-free over the lanes, every lane performing the same operations for any number
    /// of lanes, so the bits do not depend on how contacts are grouped (tested); a body may return
    /// early on one lane (`T::LANES == 1`, a constant) with the values its selects would keep.
    fn force_lanes<T: Lane>(&self, g: &LaneGeometry<T>, h: &mut LaneHistory<T>, dt: f64) -> (T, V3<T>);

    /// The force of one contact: [`Self::force_lanes`] on one `f64` lane while the bodies overlap
    /// (`ξ > 0`); apart, no force and a fresh history. `history` is the contact's tangential
    /// history (untouched when `HAS_HISTORY` is false); `dt` the time step (s).
    #[inline(always)]
    fn force(&self, g: &ContactGeometry, history: &mut TangentialHistory, dt: f64) -> ContactForce {
        // NaN counts as apart too.
        if g.overlap.is_nan() || g.overlap <= 0.0 {
            if Self::HAS_HISTORY {
                *history = TangentialHistory::NEW;
            }
            return ContactForce::default();
        }
        let one = LaneGeometry::<f64> {
            normal: V3::splat(&g.normal),
            overlap: g.overlap,
            overlap_rate: g.overlap_rate,
            tangential_velocity: V3::splat(&g.tangential_velocity),
            contact_point_velocity: V3::splat(&g.contact_point_velocity),
            r_eff: g.r_eff,
            m_eff: g.m_eff,
        };
        let mut h = tangential::one_lane(history);
        let (normal, tangential) = self.force_lanes(&one, &mut h, dt);
        if Self::HAS_HISTORY {
            tangential::store_lane(&h, history);
        }
        ContactForce { normal, tangential: tangential.get(0) }
    }

    /// The secant stiffness of the law's elastic normal force, `F_el/ξ` (N/m), per lane, at
    /// `R*` `r_eff` (m) and overlap `overlap` (m): what the EPSD rolling spring scales with
    /// ([`rolling`], Ai et al. 2011: `k_r = 2.25 k_n μ_r² R*²`).
    fn normal_stiffness_lanes<T: Lane>(&self, r_eff: T, overlap: T) -> T;

    /// The stiffness of the law's tangential spring (N/m), per lane, at `R*` `r_eff` (m) and
    /// overlap `overlap` (m); zero for a law without one: what the EPSD2 rolling spring scales
    /// with ([`rolling`], LIGGGHTS `epsd2`: `k_r = k_t R*²`).
    fn tangential_stiffness_lanes<T: Lane>(&self, r_eff: T, overlap: T) -> T;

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
    /// [`normal::hertz_elastic_lanes`], no tangential force.
    #[inline(always)]
    fn force_lanes<T: Lane>(&self, g: &LaneGeometry<T>, _h: &mut LaneHistory<T>, _dt: f64) -> (T, V3<T>) {
        (normal::hertz_elastic_lanes(self.e, g.r_eff, g.overlap), V3::zero())
    }
    /// `E √(R* ξ)`, eq. 4.13 over ξ.
    #[inline(always)]
    fn normal_stiffness_lanes<T: Lane>(&self, r_eff: T, overlap: T) -> T {
        T::splat(self.e.0) * (r_eff * overlap).sqrt()
    }
    /// Frictionless: no tangential spring.
    #[inline(always)]
    fn tangential_stiffness_lanes<T: Lane>(&self, _r_eff: T, _overlap: T) -> T {
        T::splat(0.0)
    }
}

/// A law that can linearise its normal force: stiffness `dF/dξ` (N/m), damping coefficient
/// (N s/m) and elastic modulus at overlap `ξ`. The time-step advice ([`crate::stability`]) reads it.
pub trait Linearise {
    /// `(dF/dξ, c)` at overlap `overlap` (m) for the contact `r_eff` (m), `m_eff` (kg).
    fn linearise(&self, r_eff: f64, m_eff: f64, overlap: f64) -> (f64, f64);
    /// The effective modulus that sets the elastic Hertz scales.
    fn modulus(&self) -> EffectiveModulus;
    /// An upper bound on the peak overlap (m) of a collision at `impact_speed` (m/s); by default
    /// the elastic one, [`normal::hertz_max_overlap`], which damping can only reduce.
    fn peak_overlap(&self, r_eff: f64, m_eff: f64, impact_speed: f64) -> f64 {
        normal::hertz_max_overlap(self.modulus(), r_eff, m_eff, impact_speed)
    }
    /// Duration (s) of an elastic collision at `impact_speed` (m/s); by default the Hertz one,
    /// [`crate::stability::hertz_collision_time`].
    fn collision_time(&self, r_eff: f64, m_eff: f64, impact_speed: f64) -> f64 {
        normal::HERTZ_DURATION_FACTOR * normal::hertz_max_overlap(self.modulus(), r_eff, m_eff, impact_speed)
            / impact_speed
    }
    /// Tangential stiffness and damping (N/m, N s/m) at that overlap, if the law has a spring.
    fn linearise_tangential(&self, _r_eff: f64, _m_eff: f64, _overlap: f64) -> Option<(f64, f64)> {
        None
    }
}

/// Eq. 4.13 and its potential `(2/5) E √R ξ^{5/2}`; no spring.
impl StoredEnergy for HertzFrictionless {
    fn elastic_normal(&self, r_eff: f64, overlap: f64) -> f64 {
        normal::hertz_elastic(self.e, r_eff, overlap)
    }
    fn normal_potential(&self, r_eff: f64, overlap: f64) -> f64 {
        normal::hertz_potential(self.e, r_eff, overlap)
    }
    fn spring_energy(&self, _r_eff: f64, _overlap: f64, _spring: &Vec3) -> f64 {
        0.0
    }
}

impl Linearise for HertzFrictionless {
    fn linearise(&self, r_eff: f64, _m: f64, overlap: f64) -> (f64, f64) {
        (1.5 * self.e.0 * (r_eff * overlap).sqrt(), 0.0)
    }
    fn modulus(&self) -> EffectiveModulus {
        self.e.to_effective_modulus()
    }
}

/// The keys a scene's `[model]` table holds for one law (`deny_unknown_fields`: a key of another
/// law is an error naming this law's keys), with their defaults and allowed ranges. The list of
/// laws ([`crate::scene::Model`]) pairs each law with its keys.
pub trait LawKeys:
    Clone + std::fmt::Debug + PartialEq + Default + Serialize + serde::de::DeserializeOwned + 'static
{
    /// The law these keys give.
    type Law: ContactLaw + Linearise + StoredEnergy + Default;
    /// The grain-grain and the grain-wall law.
    fn laws(&self) -> (Self::Law, Self::Law);
    /// Every key against its allowed range, named `model.KEY` in the error.
    fn validate(&self) -> Result<(), crate::Error>;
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
