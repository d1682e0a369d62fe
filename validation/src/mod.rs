//! Cross-validation against peer codes. [`liggghts`]: the same cases in LIGGGHTS 3.8 and in sablier,
//! side by side (`sablier validate liggghts CASE`); [`benchmarks`]: the benchmark tests of Chung &
//! Ooi (2011) against their theory and LIGGGHTS (`sablier validate benchmarks`).

pub mod benchmarks;
pub mod clumps;
pub mod hopper;
pub mod incline;
pub mod liggghts;
pub mod mdr;

/// Relative tolerance of the collision comparison: both codes integrate the same law with the same
/// integrator and time step, so they should agree to rounding; 1e-6 (the bound) leaves room
/// for the order of floating-point operations.
pub const COLLISION_TOLERANCE: f64 = 1e-6;

/// Relative tolerance of the Chung & Ooi benchmark comparison on the tangential velocities and the
/// spins (`sablier validate benchmarks`; the normal components and the duration keep
/// [`COLLISION_TOLERANCE`]). The same law, integrator and step, but where a contact switches
/// between sticking and sliding, `|k_t s|` equals `μ F_n` to rounding at some step, and the two codes
/// (whose expressions round differently) may decide that step differently; one step of the 2000 of
/// a collision carries at most 1/2000 of its tangential impulse, so 5e-4. Measured: 7.5e-6 at
/// θ = 30-35° and 2.8e-7 at 5° in test 4 (the transitions), at most 1e-13 in every other case and
/// for the normal components of the same cases.
pub const STICK_SLIP_TOLERANCE: f64 = 5e-4;

/// Relative tolerance of the incline comparison with EPSD rolling resistance (LIGGGHTS `rolling_friction
/// epsd` against ours, docs/validation.md §5): the same law, integrator and step, but LIGGGHTS gives
/// its EPSD equations as images in its documentation, which we cannot read here, so two readings
/// were measured: the cap μ_r R* F_n with the elastic force k_n δ (as its `cdt` documentation writes)
/// leaves the trajectories 1.3e-3 apart, with the law's whole normal force |F_n| (as its `epsd` text
/// says, and Ai et al.) 1.5e-5 (rolling at 20°) and 3.9e-4 (at rest at 4°, where the sphere rocks on
/// its rolling spring and the phase drifts). The rest is not explained; 1e-3 holds the measured
/// difference and shows a change of either code. EPSD2 (`epsd2`, the same spring with k_r = k_t R*²
/// and no dashpot) is held to it too: measured 5.7e-7 rolling, 6.7e-5 at rest.
pub const INCLINE_EPSD_TOLERANCE: f64 = 1e-3;

/// Relative tolerance of the incline comparison (positions relative to the distance travelled,
/// velocities to the largest speed): the same law, integrator and time step, but LIGGGHTS finds the
/// contact with a triangle mesh and sablier with an analytic plane; 1e-6 leaves room for the
/// rounding of the mesh distance computation.
pub const INCLINE_TOLERANCE: f64 = 1e-6;

/// Tolerance of the clump drops (positions relative to the distance travelled, velocities to the
/// largest speed, ω to the largest spin): same law and time step, different integrators (our
/// Gear-5, LIGGGHTS' multisphere scheme) and a start from LIGGGHTS' first step (its half-step
/// velocity, g dt / 2 = 5e-6 m/s against speeds of 0.3-0.5 m/s). Measured: 2.5e-4 and 6.9e-4, with
/// our own time-step error (dt against dt/4) 1.0e-4 and 2.0e-4; 2e-3 is about 3× the measured
/// difference (docs/validation.md, "Clump drops").
pub const CLUMP_TOLERANCE: f64 = 2e-3;

#[cfg(test)]
mod tests;
