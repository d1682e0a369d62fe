//! Cross-validation against peer codes. [`liggghts`]: the same cases in LIGGGHTS 3.8 and in sablier,
//! side by side (`sablier validate liggghts CASE`).

pub mod clumps;
pub mod hopper;
pub mod liggghts;

/// Relative tolerance of the collision comparison: both codes integrate the same law with the same
/// integrator and time step, so they should agree to rounding; 1e-6 (the bound) leaves room
/// for the order of floating-point operations.
pub const COLLISION_TOLERANCE: f64 = 1e-6;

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
