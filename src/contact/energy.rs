//! What a contact law stores as elastic energy, for the energy ledger ([`crate::world::ledger`]).
//!
//! A law's force splits into a conservative part, the gradient of a potential of the overlap (the
//! Hertz force), a tangential spring whose energy is `½ k_t |ζ|²`, and the rest, which can only
//! take energy out of the grains (the normal damping, the tangential damping, the Coulomb slip).
//! The ledger needs the first two to tell stored energy from dissipated energy.

use crate::Vec3;

/// The elastic energy a contact law stores in one contact.
pub trait StoredEnergy {
    /// The elastic (conservative) part of the normal force at overlap `overlap` ξ (m), for the
    /// effective radius `r_eff` (m): N, positive repulsive. Its integral over ξ is
    /// [`StoredEnergy::normal_potential`].
    fn elastic_normal(&self, r_eff: f64, overlap: f64) -> f64;
    /// The elastic energy of the normal force at overlap ξ (m): J, `∫₀^ξ elastic_normal`.
    fn normal_potential(&self, r_eff: f64, overlap: f64) -> f64;
    /// The energy of the tangential spring `spring` ζ (m, world frame) at overlap ξ (m): J, `½ k_t |ζ|²`
    /// with the law's `k_t` at that overlap (0 for a law without a spring).
    fn spring_energy(&self, r_eff: f64, overlap: f64, spring: &Vec3) -> f64;
}
