//! Time-step advice: the Hertz collision time, the Rayleigh time and the stability limit of the
//! integrator for the linearised contact, including its damping.
//!
//! A contact linearised about an overlap `ξ` is a damped oscillator `x'' = −ω² x − λ x'` with
//! `ω² = (dF/dξ)/m*` and `λ = c/m*` (c the damping coefficient, N s/m). Each integrator applied to
//! it is a linear map of its state; the step is stable while the spectral radius of that map is at
//! most 1. [`stability_limit`] finds the largest such `Δt` by bisection on the exact amplification
//! matrix, so the advice is the integrator's own limit, not a rule of thumb. With the thesis
//! parameters (A = 0.01 s, E = 1e8 Pa) the contacts are strongly over-damped (`λ ≫ ω`) and the
//! damping term, not the stiffness, sets that limit.

use crate::Error;
use crate::contact::{ContactLaw, EffectiveModulus, Rolling, RollingModel};
use crate::integrate::{GearCoefficients, Integrator};
use nalgebra::{Matrix3, SMatrix};

pub use crate::contact::normal::HERTZ_DURATION_FACTOR;

pub use crate::contact::normal::hertz_max_overlap;

/// Duration of an elastic Hertz collision (s), `t_c = 2.94328 δ_max / v0` (see
/// [`HERTZ_DURATION_FACTOR`]).
pub fn hertz_collision_time(y_star: EffectiveModulus, r_eff: f64, m_eff: f64, impact_speed: f64) -> f64 {
    HERTZ_DURATION_FACTOR * hertz_max_overlap(y_star, r_eff, m_eff, impact_speed) / impact_speed
}

/// Rayleigh time (s), `π R sqrt(ρ/G) / (0.1631 ν + 0.8766)`, the time a Rayleigh wave takes to
/// cross a grain (as in LIGGGHTS' `fix check/timestep/gran`; Thornton & Randall 1988).
/// `radius` (m), `density` (kg/m³), `shear_modulus` G (Pa), `poisson` ν.
pub fn rayleigh_time(radius: f64, density: f64, shear_modulus: f64, poisson: f64) -> f64 {
    std::f64::consts::PI * radius * (density / shear_modulus).sqrt() / (0.1631 * poisson + 0.8766)
}

/// The amplification matrix of one Gear-5 step for `x'' = −ω² x − λ x'`, in the scaled variables
/// `z_k = Δt^k x^{(k)} / k!`: `M = (I + c eᵀ) P` with `P` the Taylor (Pascal) predictor and
/// `eᵀ z = −(ωΔt)²/2 z_0 − (λΔt)/2 z_1 − z_2` the scaled acceleration error.
pub fn gear_amplification(c: &GearCoefficients, omega_dt: f64, lambda_dt: f64) -> SMatrix<f64, 5, 5> {
    let mut p = SMatrix::<f64, 5, 5>::zeros();
    let binom = |n: usize, k: usize| -> f64 { (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64) };
    for k in 0..5 {
        for m in k..5 {
            p[(k, m)] = binom(m, k);
        }
    }
    let mut e = SMatrix::<f64, 1, 5>::zeros();
    e[0] = -0.5 * omega_dt * omega_dt;
    e[1] = -0.5 * lambda_dt;
    e[2] = -1.0;
    let cv = SMatrix::<f64, 5, 1>::from_column_slice(&c.0);
    (SMatrix::<f64, 5, 5>::identity() + cv * e) * p
}

/// The amplification matrix of one velocity-Verlet step for `x'' = −ω² x − λ x'`, state
/// `(x, Δt v, Δt² a)`, the damping seeing the half-step velocity as in LIGGGHTS.
pub fn verlet_amplification(omega_dt: f64, lambda_dt: f64) -> Matrix3<f64> {
    // v_h = v + a/2; x' = x + v_h; a' = −w² x' − l v_h; v' = v_h + a'/2  (scaled by Δt).
    let (w2, l) = (omega_dt * omega_dt, lambda_dt);
    let vh = [0.0, 1.0, 0.5];
    let x1 = [1.0, vh[1], vh[2]];
    let a1: Vec<f64> = (0..3).map(|k| -w2 * x1[k] - l * vh[k]).collect();
    let v1: Vec<f64> = (0..3).map(|k| vh[k] + 0.5 * a1[k]).collect();
    Matrix3::new(x1[0], x1[1], x1[2], v1[0], v1[1], v1[2], a1[0], a1[1], a1[2])
}

/// Spectral radius of an integrator's amplification map at `(ωΔt, λΔt)`; infinite (unstable) when
/// the map holds a number that is not finite or its eigenvalues do not converge in
/// [`EIGEN_ITERATIONS`] QR iterations, so that no input makes the time-step search hang.
pub fn spectral_radius(integrator: &Integrator, omega_dt: f64, lambda_dt: f64) -> f64 {
    let eig = match integrator {
        Integrator::Gear5(c) => {
            let m = gear_amplification(c, omega_dt, lambda_dt);
            if !m.iter().all(|x| x.is_finite()) {
                return f64::INFINITY;
            }
            m.try_schur(f64::EPSILON, EIGEN_ITERATIONS).map(|s| s.complex_eigenvalues().as_slice().to_vec())
        }
        Integrator::VelocityVerlet => {
            let m = verlet_amplification(omega_dt, lambda_dt);
            if !m.iter().all(|x| x.is_finite()) {
                return f64::INFINITY;
            }
            m.try_schur(f64::EPSILON, EIGEN_ITERATIONS).map(|s| s.complex_eigenvalues().as_slice().to_vec())
        }
    };
    eig.map_or(f64::INFINITY, |e| e.iter().map(|z| z.norm()).fold(0.0, f64::max))
}

/// The most QR iterations of an eigenvalue computation in [`spectral_radius`]: a 5×5 or 3×3 map
/// converges in a few tens; a thousand only bounds the time of a pathological one.
pub const EIGEN_ITERATIONS: usize = 1000;

/// Largest stable time step (s) of `integrator` for a linear contact with angular frequency
/// `omega` (rad/s) and damping rate `lambda` (1/s): the first `Δt` where the spectral radius
/// exceeds 1, found by a geometric scan and bisection to 1e-6 relative.
///
/// Rates that are not finite numbers (a contact beyond the range of `f64`) give 0: no step is stable.
pub fn stability_limit(integrator: &Integrator, omega: f64, lambda: f64) -> f64 {
    if !(omega.is_finite() && lambda.is_finite()) {
        return 0.0;
    }
    let rate = omega.max(lambda).max(f64::MIN_POSITIVE);
    let unstable = |dt: f64| spectral_radius(integrator, omega * dt, lambda * dt) > 1.0 + 1e-9;
    let mut lo = 1e-3 / rate;
    let mut hi = lo;
    while !unstable(hi) {
        lo = hi;
        hi *= 1.05;
        if hi > 1e3 / rate {
            return f64::INFINITY;
        }
    }
    while (hi - lo) > 1e-6 * lo {
        let mid = 0.5 * (lo + hi);
        if unstable(mid) { hi = mid } else { lo = mid }
    }
    lo
}

/// What bounds the time step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Limiter {
    /// The damping term (over-damped contacts).
    Damping,
    /// The contact stiffness.
    Stiffness,
    /// The rolling spring (EPSD, [`crate::contact::rolling`]).
    Rolling,
}

/// The EPSD rolling spring of one contact type, linearised: the couple `−k_r θ − C_r θ'` on the
/// spin of the bodies about their centres, an oscillator `θ'' = −ω_r² θ − λ_r θ'`.
///
/// The couple turns each body about its centre (`ω' = M/I`). Its fastest mode is then the one
/// without translation: two equal spheres rolling over each other with their centres at rest
/// (counter-rotating, no slip), or a sphere spinning on a wall while its contact slides. So the
/// bound takes the moments about the centres, `1/I = Σ 1/(0.4 m R²)`, i.e. `I = 0.4 m* R²`, not
/// Ai's `I_r` about the contact point (`1.4 m* R²`, for a sphere that rolls without slip on a
/// fixed plane), which only enters the dashpot `C_r = 2 η_r √(I_r k_r)`. This gives
/// `ω_r = 1.68 μ_r √(k_n/m)` between equal spheres and `2.37 μ_r √(k_n/m)` at a wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RollingScales {
    /// Rolling stiffness (N m/rad): EPSD's `k_r = c_k k_n μ_r² R*²`, `k_n = F_el/ξ` the law's secant
    /// stiffness; EPSD2's `k_t R*²`, `k_t` the law's tangential stiffness.
    pub stiffness: f64,
    /// Moment of inertia of the spin about the centres `I = 0.4 m* R²` (kg m²) for solid spheres of
    /// radius R (`0.2 m R²` between two equal spheres, `0.4 m R²` at a wall).
    pub inertia: f64,
    /// Angular frequency `ω_r = √(k_r/I)` (rad/s).
    pub omega: f64,
    /// Damping rate `λ_r = C_r/I` with `C_r = 2 η_r √(I_r k_r)`, `I_r = 1.4 m* R²` (1/s); zero for
    /// EPSD2 (no dashpot).
    pub lambda: f64,
    /// Stability limit of the integrator for this spring (s).
    pub limit: f64,
}

/// One contact type (grain-grain, grain-wall, grain-edge) linearised at its peak overlap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactScales {
    /// Which contact ("grain-grain", "grain-wall", "grain-edge").
    pub kind: &'static str,
    /// Effective radius (m) and mass (kg).
    pub r_eff: f64,
    /// Effective mass (kg).
    pub m_eff: f64,
    /// Upper bound of the peak overlap at the expected impact speed (m).
    pub overlap: f64,
    /// Elastic collision time at the expected impact speed (s).
    pub collision_time: f64,
    /// Linearised angular frequency `sqrt((dF/dξ)/m*)` (rad/s).
    pub omega: f64,
    /// Linearised damping rate `c/m*` (1/s).
    pub lambda: f64,
    /// Stability limit of the integrator for this contact (s), its rolling spring included.
    pub limit: f64,
    /// The rolling spring, when the scene's rolling model has one (EPSD).
    pub rolling: Option<RollingScales>,
}

/// The time-step advice for a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeStepAdvice {
    /// Each contact type, linearised.
    pub contacts: Vec<ContactScales>,
    /// Largest stable time step over all contact types (s).
    pub limit: f64,
    /// What bounds it.
    pub limiter: Limiter,
    /// Shortest elastic collision time at the expected impact speed (s).
    pub collision_time: f64,
    /// The advised time step (s): half the stability limit, and at most 1/20 of the collision time
    /// (the thesis' own criterion, section 4.3).
    pub advised: f64,
}

impl std::fmt::Display for TimeStepAdvice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "time-step advice:")?;
        for c in &self.contacts {
            writeln!(
                f,
                "  {:<11} R*={:.3e} m  m*={:.3e} kg  δmax={:.3e} m  t_c={:.3e} s  ω={:.3e} rad/s  λ={:.3e} 1/s  λ/2ω={:.2}  limit={:.3e} s",
                c.kind,
                c.r_eff,
                c.m_eff,
                c.overlap,
                c.collision_time,
                c.omega,
                c.lambda,
                c.lambda / (2.0 * c.omega),
                c.limit
            )?;
            if let Some(r) = &c.rolling {
                writeln!(
                    f,
                    "  {:<11} rolling spring k_r={:.3e} N m  I={:.3e} kg m²  ω_r={:.3e} rad/s  λ_r={:.3e} 1/s  limit={:.3e} s",
                    "", r.stiffness, r.inertia, r.omega, r.lambda, r.limit
                )?;
            }
        }
        write!(
            f,
            "  stability limit {:.3e} s (set by {}), collision time {:.3e} s, advised dt {:.3e} s",
            self.limit,
            match self.limiter {
                Limiter::Damping => "the damping",
                Limiter::Stiffness => "the stiffness",
                Limiter::Rolling => "the rolling spring",
            },
            self.collision_time,
            self.advised
        )
    }
}

impl TimeStepAdvice {
    /// An error with the numbers if `dt` (s) is beyond the stability limit.
    pub fn check(&self, dt: f64) -> Result<(), Error> {
        if dt > self.limit {
            let worst = self.contacts.iter().min_by(|a, b| a.limit.total_cmp(&b.limit)).expect("contacts");
            return Err(Error::UnstableTimeStep {
                dt,
                limit: self.limit,
                advised: self.advised,
                reason: match worst.rolling.filter(|r| r.limit <= worst.limit) {
                    Some(r) => format!(
                        "{} contact's rolling spring: frequency ω_r = {:.3e} rad/s, damping rate λ_r = {:.3e} 1/s \
                         at overlap {:.3e} m (lower rolling.mu or rolling.wall_mu)",
                        worst.kind, r.omega, r.lambda, worst.overlap
                    ),
                    None => format!(
                        "{} contact: damping rate λ = {:.3e} 1/s, frequency ω = {:.3e} rad/s at overlap {:.3e} m",
                        worst.kind, worst.lambda, worst.omega, worst.overlap
                    ),
                },
            });
        }
        Ok(())
    }
}

pub use crate::contact::Linearise;

/// The time-step advice for grains of radii in `[r_min, r_max]` (m) and `density` (kg/m³) meeting
/// each other, plane walls and (when `edge_radius` is given, m) the orifice edge at up to
/// `impact_speed` (m/s), integrated by `integrator`, with the rolling resistance `rolling`.
///
/// Each contact type is linearised at an upper bound of its peak overlap ([`Linearise::peak_overlap`]),
/// hence of its stiffness and damping. The tangential spring of a sphere
/// acts on an effective mass `m*/(1 + m* R²/I) = (2/7) m*`, so its rates are scaled by 7/2.
/// An EPSD or EPSD2 rolling spring (docs/model.md §5b) is the oscillator of [`RollingScales`] at the same
/// overlap: grain-grain pairs take `rolling.pair`, walls and the orifice edge `rolling.wall`.
pub fn advise<L: Linearise + ContactLaw>(
    law: &L,
    r_min: f64,
    density: f64,
    impact_speed: f64,
    edge_radius: Option<f64>,
    integrator: &Integrator,
    rolling: &Rolling,
) -> Result<TimeStepAdvice, Error> {
    for (key, v) in [("radius", r_min), ("density", density), ("impact_speed", impact_speed)] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(Error::invalid(key, v, "a finite value > 0 (SI units)"));
        }
    }
    let m = 4.0 / 3.0 * std::f64::consts::PI * r_min.powi(3) * density;
    let mut kinds = vec![("grain-grain", 0.5 * r_min, 0.5 * m, &rolling.pair), ("grain-wall", r_min, m, &rolling.wall)];
    if let Some(rg) = edge_radius {
        kinds.push(("grain-edge", r_min * rg / (r_min + rg), m, &rolling.wall));
    }
    let mut contacts = Vec::new();
    let mut limiter = Limiter::Stiffness;
    let mut limit = f64::INFINITY;
    for (kind, r_eff, m_eff, roll) in kinds {
        let overlap = law.peak_overlap(r_eff, m_eff, impact_speed);
        let (k, c) = law.linearise(r_eff, m_eff, overlap);
        let (omega, lambda) = ((k / m_eff).sqrt(), c / m_eff);
        if !(omega > 0.0 && omega.is_finite() && lambda.is_finite()) {
            return Err(Error::invalid(
                "grains.density",
                format!("{density:e}"),
                &format!(
                    "a grain whose {kind} contact has finite rates (here m* = {m_eff:e} kg, ω = {omega:e} rad/s, \
                     λ = {lambda:e} 1/s: beyond the range of f64; check grains.density, grains.radius and the \
                     law's stiffness)"
                ),
            ));
        }
        let mut lim = stability_limit(integrator, omega, lambda);
        if let Some((kt, ct)) = law.linearise_tangential(r_eff, m_eff, overlap) {
            let (wt, lt) = ((3.5 * kt / m_eff).sqrt(), 3.5 * ct / m_eff);
            lim = lim.min(stability_limit(integrator, wt, lt));
        }
        let spring = match rolling.model {
            RollingModel::Epsd => Some((
                roll.stiffness * law.normal_stiffness_lanes(r_eff, overlap) * (roll.mu * r_eff).powi(2),
                roll.damping,
            )),
            // EPSD2: k_r = k_t R*², no dashpot.
            RollingModel::Epsd2 => Some((law.tangential_stiffness_lanes(r_eff, overlap) * r_eff * r_eff, 0.0)),
            RollingModel::None | RollingModel::Cdt => None,
        };
        let rolling = spring.filter(|&(k, _)| roll.mu > 0.0 && k > 0.0).map(|(stiffness, damping)| {
            let inertia = 0.4 * m_eff * r_min * r_min;
            let omega = (stiffness / inertia).sqrt();
            let lambda = 2.0 * damping * (1.4 * m_eff * r_min * r_min * stiffness).sqrt() / inertia;
            RollingScales { stiffness, inertia, omega, lambda, limit: stability_limit(integrator, omega, lambda) }
        });
        let contact_limit = lim.min(rolling.map_or(f64::INFINITY, |r| r.limit));
        if contact_limit < limit {
            limit = contact_limit;
            // Which term bounds it: the rolling spring, or else compare with the limit of the
            // undamped contact.
            let undamped = stability_limit(integrator, omega, 0.0);
            limiter = if contact_limit < lim {
                Limiter::Rolling
            } else if lim < 0.9 * undamped {
                Limiter::Damping
            } else {
                Limiter::Stiffness
            };
        }
        let collision_time = law.collision_time(r_eff, m_eff, impact_speed);
        contacts.push(ContactScales {
            kind,
            r_eff,
            m_eff,
            overlap,
            collision_time,
            omega,
            lambda,
            limit: contact_limit,
            rolling,
        });
    }
    let collision_time = contacts.iter().map(|c| c.collision_time).fold(f64::INFINITY, f64::min);
    let advised = (0.5 * limit).min(collision_time / 20.0);
    if !(advised > 0.0 && advised.is_finite()) {
        return Err(Error::invalid(
            "grains.density",
            format!("{density:e}"),
            &format!(
                "grains whose contacts have a positive finite time step (here the stability limit is \
                 {limit:e} s and the collision time {collision_time:e} s for grains of {r_min:e} m: their \
                 scales leave the range of f64; check grains.density, grains.radius and the law's stiffness)"
            ),
        ));
    }
    Ok(TimeStepAdvice { contacts, limit, limiter, collision_time, advised })
}
