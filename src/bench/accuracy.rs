//! `sablier bench accuracy` and `hopper`: run time against error (collision restitution, a long
//! rigid-body spin, the hopper profiles against a reference run), and the cheapest integrator
//! for a target error.

use super::*;

/// One point of the work-precision diagram.
#[derive(Clone, Debug, PartialEq)]
pub struct AccuracyPoint {
    /// Model.
    pub model: Model,
    /// Integrator name.
    pub integrator: &'static str,
    /// Time step (s).
    pub dt: f64,
    /// Error of the restitution against the converged value, absolute: the error of the rebound
    /// speed over the impact speed (relative errors mean little for the thesis law's e ≈ 0.001).
    pub restitution_error: f64,
    /// Relative error of the contact duration against the converged value.
    pub duration_error: f64,
    /// Wall time to simulate 1 s of the 2,000-grain packed box with this integrator and dt (s):
    /// the measured cost of one step times 1/dt.
    pub cost_per_simulated_second: f64,
}

/// Time per step (s) of each integrator on the 2,000-grain packed box (thesis law), alternating.
pub fn step_costs() -> Result<[f64; 2], Error> {
    let g = packed_world(2000)?;
    let mut v = g.clone();
    v.integrator = Integrator::VelocityVerlet;
    let mut worlds = [g, v];
    let mut t = [0.0; 2];
    for _ in 0..3 {
        for (k, w) in worlds.iter_mut().enumerate() {
            let start = Instant::now();
            w.run_steps(300)?;
            t[k] += start.elapsed().as_secs_f64();
        }
    }
    Ok([t[0] / 900.0, t[1] / 900.0])
}

/// The work-precision sweep: for each model and integrator, dt = its own advised limit × 2^-k
/// (k = 0..10), the restitution and duration errors of a head-on collision at the impact speed
/// against Gear-5 at 1/1024 of its limit, and the cost per simulated second from [`step_costs`].
pub fn accuracy() -> Result<Vec<AccuracyPoint>, Error> {
    let costs = step_costs()?;
    let mut points = Vec::new();
    for model in Model::ALL {
        let reference_scene = model.scene("gear5")?;
        let limit = reference_scene.advice()?.limit;
        let speed = reference_scene.integration.impact_speed;
        let exact = collide(&reference_scene, limit / 1024.0, speed)?;
        for (k, integrator) in ["gear5", "verlet"].into_iter().enumerate() {
            let scene = model.scene(integrator)?;
            let own_limit = scene.advice()?.limit;
            for e in 0..11 {
                let dt = own_limit / f64::from(1u32 << e);
                if k == 0 && e == 10 {
                    continue; // Gear-5 at limit/1024 is the reference itself
                }
                let Ok(c) = collide(&scene, dt, speed) else { continue };
                points.push(AccuracyPoint {
                    model,
                    integrator,
                    dt,
                    restitution_error: (c.restitution - exact.restitution).abs(),
                    duration_error: ((c.duration - exact.duration) / exact.duration).abs(),
                    cost_per_simulated_second: costs[k] / dt,
                });
            }
        }
    }
    Ok(points)
}

/// For each model, the cheapest (integrator, dt) of `points` whose restitution and duration errors
/// are both within `target`.
pub fn cheapest(points: &[AccuracyPoint], model: Model, target: f64) -> Option<&AccuracyPoint> {
    points
        .iter()
        .filter(|p| p.model == model && p.restitution_error <= target && p.duration_error <= target)
        .min_by(|a, b| a.cost_per_simulated_second.total_cmp(&b.cost_per_simulated_second))
}

/// What a long torque-free run of a rigid body keeps.
#[derive(Clone, Debug, PartialEq)]
pub struct LongRun {
    /// Steps.
    pub steps: u64,
    /// Relative change of the kinetic energy.
    pub energy_drift: f64,
    /// Relative change of the world-frame angular momentum.
    pub momentum_drift: f64,
    /// Largest | |q| − 1 | seen.
    pub norm_error: f64,
}

/// `steps` steps of Gear-5 (dt = 1e-4 s) of the asymmetric L-shaped three-sphere clump of the
/// analytic tests, torque-free, spun near its intermediate axis at 10 rad/s (it flips every 3.2 s):
/// drift of energy and angular momentum, and the quaternion norm (renormalised each step).
pub fn long_rigid_body(steps: u64) -> Result<LongRun, Error> {
    use sablier::integrate::{GearCoefficients, gear5};
    let r = 5e-3;
    let t = sablier::clump::ClumpTemplate::new(
        vec![Vec3::zeros(), Vec3::new(2.0 * r, 0.0, 0.0), Vec3::new(0.0, 3.0 * r, 0.0)],
        vec![r, 0.8 * r, 0.6 * r],
    )?;
    let b = t.rigid_body(8000.0)?;
    let mut p = sablier::Particles::new(true);
    p.push_body(
        Vec3::zeros(),
        Vec3::zeros(),
        Vec3::new(0.02, 10.0, 0.05),
        2.0 * r,
        b.mass,
        b.principal_moments,
        sablier::Quat::identity(),
    );
    gear5::initialise_accelerations(&mut p, Vec3::zeros());
    let c = GearCoefficients::VELOCITY_DEPENDENT;
    let (l0, e0) = (p.spin_angular_momentum(0), p.kinetic_energy());
    let mut norm_error: f64 = 0.0;
    for _ in 0..steps {
        gear5::predict(&mut p, 1e-4);
        gear5::correct(&mut p, &c, Vec3::zeros(), 1e-4);
        let q = p.orientation.as_ref().map_or(1.0, |o| o.q[0].norm());
        norm_error = norm_error.max((q - 1.0).abs());
    }
    Ok(LongRun {
        steps,
        energy_drift: (p.kinetic_energy() - e0).abs() / e0,
        momentum_drift: (p.spin_angular_momentum(0) - l0).norm() / l0.norm(),
        norm_error,
    })
}

/// One run of the hopper work-precision sweep ([`hopper_accuracy`]).
#[derive(Clone, Debug, PartialEq)]
pub struct HopperPoint {
    /// `"gear5"` or `"verlet"`.
    pub integrator: &'static str,
    /// Time step (s).
    pub dt: f64,
    /// `dt` over the integrator's own stability limit (the advice, [`sablier::stability`]).
    pub dt_over_limit: f64,
    /// Steps run (fill, settling and discharge).
    pub steps: u64,
    /// Wall time of the run (s).
    pub wall_seconds: f64,
    /// Steady discharge rate and its block-averaged standard error (kg/s); NaN if it diverged.
    pub rate: f64,
    /// See `rate`.
    pub rate_error: f64,
    /// (ρ (m), centre speed v_c (m/s), its standard error) per profile window (thesis 5.2);
    /// windows with fewer than 20 grain samples are NaN (the centre windows hold about one grain
    /// per snapshot in this small hopper).
    pub v_c: Vec<(f64, f64, f64)>,
    /// The same for the wall speed v_w.
    pub v_w: Vec<(f64, f64, f64)>,
    /// Why the run stopped early, if it did (a divergence).
    pub failure: Option<String>,
}

/// The hopper work-precision sweep: the built-in scene (2,000 grains, Θ = 60°, D = 8R, thesis law;
/// 0.3 s settling at most, `discharge` s of discharge after a 0.15 s transient, reinsertion) run in
/// full for each (integrator, dt / its own limit) of `cases`, the same seed each time. Returns the
/// discharge rate, v_c(ρ) every 2 mm (6 mm windows, every 5 ms of the steady discharge) and the wall
/// time of each run. `progress` is called after each run.
pub fn hopper_accuracy(
    cases: &[(sablier::scene::IntegratorKind, f64)],
    discharge: f64,
    mut progress: impl FnMut(&HopperPoint),
) -> Result<Vec<HopperPoint>, Error> {
    use sablier::measure::profiles::Profiles;
    use sablier::measure::wallpath::WallPath;
    use sablier::run::{Phase, Run};
    let mut out = Vec::new();
    for &(kind, factor) in cases {
        let mut scene = Scene::default_small();
        scene.discharge.duration = discharge;
        scene.integration.integrator = kind;
        scene.output.snapshot_interval = 0.0;
        scene.output.vtk_interval = 0.0;
        scene.output.checkpoint_interval = 0.0;
        let limit = scene.advice()?.limit;
        let dt = factor * limit;
        let start = Instant::now();
        let mut run = Run::<ThesisContact>::new(scene, dt)?;
        let c = run.container.clone();
        let r = run.scene.grains.radius;
        let mut prof = Profiles::new(WallPath::of(&c), 6e-3, 2e-3, c.z_cone_top);
        let every = (0.005 / dt).round().max(1.0) as u64;
        let mut failure = None;
        while !run.finished() {
            if let Err(e) = run.step() {
                failure = Some(e.to_string());
                break;
            }
            let steady = run
                .open_step
                .is_some_and(|s| (run.world.step_count - s) as f64 * dt >= run.scene.discharge.transient - 1e-12);
            if run.phase == Phase::Discharging && steady && run.world.step_count % every == 0 {
                let p = &run.world.particles;
                let keep: Vec<usize> = (0..p.len()).filter(|&i| p.position[i].z > c.z_orifice).collect();
                prof.add(
                    &keep.iter().map(|&i| p.position[i]).collect::<Vec<_>>(),
                    &keep.iter().map(|&i| p.velocity[i]).collect::<Vec<_>>(),
                );
            }
        }
        let wall_seconds = start.elapsed().as_secs_f64();
        let (rate, rate_error) = match (failure.is_none(), run.steady_rate()) {
            (true, Some(s)) => (s.mass_rate, s.mass_rate_error),
            _ => (f64::NAN, f64::NAN),
        };
        let lo = c.orifice_radius / c.theta.cos() + 2.0 * r;
        let points: Vec<_> = prof.points().into_iter().filter(|q| q.rho >= lo).collect();
        let v_c = points
            .iter()
            .map(|q| if q.n_c >= 20 { (q.rho, q.v_c, q.v_c_err) } else { (q.rho, f64::NAN, f64::NAN) })
            .collect();
        let v_w = points
            .iter()
            .map(|q| if q.n_w >= 20 { (q.rho, q.v_w, q.v_w_err) } else { (q.rho, f64::NAN, f64::NAN) })
            .collect();
        let point = HopperPoint {
            integrator: match kind {
                sablier::scene::IntegratorKind::Verlet => "verlet",
                _ => "gear5",
            },
            dt,
            dt_over_limit: factor,
            steps: run.world.step_count,
            wall_seconds,
            rate,
            rate_error,
            v_c,
            v_w,
            failure,
        };
        progress(&point);
        out.push(point);
    }
    Ok(out)
}

/// The difference of profile `a` (ρ, v, error per window, as [`HopperPoint::v_c`]) from
/// `reference` over the windows both have: the mean of |v − v_ref| / v_ref, the mean of the combined
/// standard error over v_ref (the noise that difference is to be read against), and the number of
/// windows.
pub fn profile_difference(a: &[(f64, f64, f64)], reference: &[(f64, f64, f64)]) -> (f64, f64, usize) {
    let (mut dev, mut noise, mut n) = (0.0, 0.0, 0usize);
    for (p, q) in a.iter().zip(reference) {
        if p.1.is_finite() && q.1.is_finite() && q.1 > 0.0 && (p.0 - q.0).abs() < 1e-9 {
            dev += (p.1 - q.1).abs() / q.1;
            noise += p.2.hypot(q.2) / q.1;
            n += 1;
        }
    }
    if n == 0 { (f64::NAN, f64::NAN, 0) } else { (dev / n as f64, noise / n as f64, n) }
}
