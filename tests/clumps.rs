//! Clump dynamics: members' contacts summed into rigid bodies (issue "clumps"). Each test compares
//! with a hand calculation from rigid-body mechanics or with a conservation law; tolerances are
//! stated beside them.

use nalgebra::UnitQuaternion;
use sablier::clump::{ClumpTemplate, Clumps};
use sablier::contact::{CundallStrackLuding, ThesisContact};
use sablier::integrate::{GearCoefficients, Integrator};
use sablier::walls::{Wall, WallShape};
use sablier::{Particles, Vec3, World};

const R: f64 = 5e-3; // member radius (m)
const DENSITY: f64 = 8000.0; // kg/m³
const GEAR: Integrator = Integrator::Gear5(GearCoefficients::VELOCITY_DEPENDENT);

/// The thesis law with small damping (A = 1e-4 s, so that the contacts rebound) and no friction
/// (the impulse calculation below is for a smooth plane).
fn smooth_law() -> ThesisContact {
    ThesisContact { damping: 1e-4, tangential: CundallStrackLuding::FRICTIONLESS, ..ThesisContact::THESIS }
}

/// Müller & Pöschel, PRE 84, 021302 (2011): restitution of the viscoelastic Hertz contact at
/// `x = β^{1/2} v^{1/10}`, `β = A (ρ/m*)^{2/5}`, `ρ = E sqrt(R*)` (tests/analytic.rs checks that the
/// simulated sphere follows it within 1 %).
fn restitution_at(law: &ThesisContact, r_eff: f64, m_eff: f64, v: f64) -> f64 {
    let rho = law.e.0 * r_eff.sqrt();
    let x = (law.damping * (rho / m_eff).powf(0.4)).sqrt() * v.powf(0.1);
    sablier::testing::pade_restitution(x)
}

/// A touching dimer (members 2R apart along its axis) tilted by `tilt` (rad) from the horizontal,
/// about to hit the plane z = 0 with its lower member at speed `v` (m/s), no gravity.
fn dropped_dimer(tilt: f64, v: f64, dt: f64) -> World<ThesisContact> {
    let body = ClumpTemplate::dimer(R, 2.0 * R).unwrap().rigid_body(DENSITY).unwrap();
    let mut p = Particles::new(true);
    let mut clumps = Clumps::new();
    // Rotating the template's x axis about y by `tilt` puts the +x member lowest.
    let q = UnitQuaternion::from_axis_angle(&Vec3::y_axis(), tilt);
    let gap = 5.0 * v * dt;
    let z = R * tilt.sin() + R + gap;
    clumps.add(&mut p, &body, Vec3::new(0.0, 0.0, z), Vec3::new(0.0, 0.0, -v), Vec3::zeros(), q);
    let floor = Wall::new("floor", WallShape::Plane { point: Vec3::zeros(), normal: Vec3::z() });
    World::new(p, vec![floor], smooth_law(), Vec3::zeros(), dt, GEAR, 0.1 * R).unwrap().with_clumps(clumps).unwrap()
}

/// Run until the body has left the plane (no member within reach) after touching it; returns the
/// velocity (m/s) and angular velocity (rad/s) then, and the number of steps in contact.
fn bounce(w: &mut World<ThesisContact>) -> (Vec3, Vec3, u64) {
    let mut touched = 0u64;
    for _ in 0..2_000_000 {
        w.step().unwrap();
        let s = w.contact_spheres();
        let lowest = (0..s.len()).map(|k| s.position[k].z - s.radius[k]).fold(f64::INFINITY, f64::min);
        if lowest < 0.0 {
            touched += 1;
        } else if touched > 0 {
            return (w.particles.velocity[0], w.particles.omega[0], touched);
        }
    }
    panic!("the dimer did not leave the plane");
}

/// On end (axis vertical) the contact force acts through the centre of mass: the dimer rebounds
/// like one sphere of the dimer's mass 2m (R* = R, m* = 2m) and does not spin. Flat (axis
/// horizontal) both members touch at once: each carries half the mass, so it rebounds like a
/// sphere of mass m, and does not spin. Reference: the Padé restitution; 1 % as in the sphere test
/// of tests/analytic.rs (the fit's own error and the integration). Spin: zero to rounding (1e-9 rad/s
/// against the ~10 rad/s a tilted impact at this speed gives).
#[test]
fn dimer_on_end_and_flat_rebounds_like_a_sphere_of_its_share_of_the_mass() {
    let law = smooth_law();
    let m1 = DENSITY * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    let v = 0.1;
    let dt = 2e-7;
    for (name, tilt, m_eff) in [("on end", std::f64::consts::FRAC_PI_2, 2.0 * m1), ("flat", 0.0, m1)] {
        let mut w = dropped_dimer(tilt, v, dt);
        let (vel, omega, steps) = bounce(&mut w);
        let e = vel.z / v;
        let reference = restitution_at(&law, R, m_eff, v);
        println!(
            "{name}: e = {e:.6}, Padé {reference:.6} ({steps} steps in contact), |ω| = {:.1e} rad/s",
            omega.norm()
        );
        assert!((e / reference - 1.0).abs() < 0.01, "{name}: e = {e} vs {reference}");
        assert!(omega.norm() < 1e-9 && vel.xy().norm() < 1e-12, "{name}: ω = {omega:?}, v = {vel:?}");
    }
}

/// Tilted by 45°, the lower member hits a smooth plane off the centre of mass. Impulse calculation
/// for a short contact: lever arm of the contact point about the centre, `a = R cos φ` (for
/// members R from the centre, φ = 45°); effective mass at the contact `1/m* = 1/M + a²/I⊥` with
/// M = 2m, I⊥ = 14/5 m R²; normal impulse `J = m* (1 + e) v` with e the Padé restitution at m*;
/// then `V_z' = −v + J/M` and `ω_y' = −J a / I⊥` (the lower member is at +x: the torque of the
/// upward impulse there, `(a, 0, ·) × (0, 0, J)`, points along −y). The
/// dimer turns by ω' t_c / 2 ≈ 4 mrad during the contact, which changes the lever arm by
/// ~0.4 % (tan φ · δφ); tolerance 1.5 % covers it and the 1 % of the Padé reference.
#[test]
fn tilted_dimer_rebounds_and_spins_as_the_impulse_calculation_says() {
    let law = smooth_law();
    let m1 = DENSITY * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    let (mass, i_perp) = (2.0 * m1, 2.8 * m1 * R * R);
    let tilt = std::f64::consts::FRAC_PI_4;
    let v = 0.1;
    let a = R * tilt.cos();
    let m_star = 1.0 / (1.0 / mass + a * a / i_perp);
    let e = restitution_at(&law, R, m_star, v);
    let j = m_star * (1.0 + e) * v;
    let (vz, wy) = (-v + j / mass, -j * a / i_perp);
    let mut w = dropped_dimer(tilt, v, 2e-7);
    let (vel, omega, steps) = bounce(&mut w);
    println!(
        "tilted 45°: V_z' = {:.6} m/s (impulse calc {vz:.6}), ω_y' = {:.4} rad/s ({wy:.4}); m* = {:.3} m, e(m*) = {e:.4}, {steps} steps",
        vel.z,
        omega.y,
        m_star / m1
    );
    assert!((vel.z / vz - 1.0).abs() < 0.015, "V_z' = {} vs {vz}", vel.z);
    assert!((omega.y / wy - 1.0).abs() < 0.015, "ω_y' = {} vs {wy}", omega.y);
    assert!(omega.x.abs() < 1e-9 * wy.abs() && omega.z.abs() < 1e-9 * wy.abs(), "spin only about y: {omega:?}");
}

/// Two trimers meet at an angle with friction (the thesis law, A = 0.01 s): total linear momentum
/// and angular momentum about the origin are conserved through the collision (the contact forces
/// are equal and opposite and act at one point), to 1e-10 relative (rounding over ~1e4 steps),
/// while energy is lost. And members of one clump never touch: an overlapping dimer at rest
/// feels no force.
#[test]
fn colliding_trimers_conserve_momentum_and_members_never_touch() {
    let tri = ClumpTemplate::trimer(R, 2.0 * R).unwrap().rigid_body(DENSITY).unwrap();
    let mut p = Particles::new(true);
    let mut clumps = Clumps::new();
    let qa = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
    let qb = UnitQuaternion::from_euler_angles(-0.4, 1.0, 0.2);
    clumps.add(&mut p, &tri, Vec3::new(-0.016, 0.001, 0.0), Vec3::new(0.5, 0.0, 0.05), Vec3::new(3.0, -2.0, 1.0), qa);
    clumps.add(&mut p, &tri, Vec3::new(0.016, -0.002, 0.003), Vec3::new(-0.5, 0.1, 0.0), Vec3::new(0.0, 5.0, 0.0), qb);
    let mut w = World::new(p, vec![], ThesisContact::THESIS, Vec3::zeros(), 1e-6, GEAR, 0.1 * R)
        .unwrap()
        .with_clumps(clumps)
        .unwrap();
    let (p0, l0, e0) = (w.particles.momentum(), w.particles.angular_momentum(), w.particles.kinetic_energy());
    let mut contacts = 0;
    w.run_steps(1).unwrap();
    for _ in 0..60_000 {
        w.run_steps(1).unwrap();
        contacts = contacts.max(w.contact_count());
    }
    let (p1, l1, e1) = (w.particles.momentum(), w.particles.angular_momentum(), w.particles.kinetic_energy());
    let dp = (p1 - p0).norm() / p0.norm().max(w.particles.mass[0] * 0.5);
    let dl = (l1 - l0).norm() / l0.norm();
    println!("trimers: up to {contacts} member contacts, ΔP/P {dp:.1e}, ΔL/L {dl:.1e}, E {e0:.4e} → {e1:.4e} J");
    assert!(contacts > 0, "the trimers must meet");
    assert!(e1 < 0.99 * e0, "the collision dissipates: {e0} → {e1}");
    assert!(dp < 1e-10 && dl < 1e-10, "ΔP/P {dp}, ΔL/L {dl}");

    let lens = ClumpTemplate::dimer(R, R).unwrap().rigid_body(DENSITY).unwrap();
    let mut p = Particles::new(true);
    let mut c = Clumps::new();
    c.add(&mut p, &lens, Vec3::zeros(), Vec3::zeros(), Vec3::zeros(), UnitQuaternion::identity());
    let mut w = World::new(p, vec![], ThesisContact::THESIS, Vec3::zeros(), 1e-6, GEAR, 0.1 * R)
        .unwrap()
        .with_clumps(c)
        .unwrap();
    w.run_steps(10).unwrap();
    assert_eq!(w.neighbours.pairs.len(), 0, "no candidate pair inside one clump");
    assert_eq!(w.particles.velocity[0], Vec3::zeros());
}

/// A small dimer hopper from the scene keys (`grains.shape = "dimer"`): the fill places the
/// dimers without any member overlap (brute force over members of different clumps), each member
/// sits at its body-frame offset from its body's centre (rigidity, to 1e-12 m), and a discharge
/// with reinsertion keeps the clump count while dimers leave and come back; a removal (no
/// reinsertion) keeps members and bodies aligned.
#[test]
fn dimer_hopper_fills_discharges_and_reinserts() {
    use sablier::run::Run;
    use sablier::scene::{Geometry, Grains, Scene, Shape};
    // The small hopper of the end-to-end tests with 120 dimers and a wider orifice.
    let scene = Scene {
        grains: Grains { count: 120, shape: Shape::Dimer, ..Grains::default() },
        geometry: Geometry { orifice_diameter: 0.08, ..Geometry::default() },
        ..sablier::testing::small_hopper_scene()
    };
    let dt = scene.time_step().unwrap();
    let mut run = Run::<ThesisContact>::new(scene.clone(), dt).unwrap();
    let check_members = |run: &Run<ThesisContact>| {
        let w = &run.world;
        let c = w.clumps.as_ref().expect("clumps");
        assert_eq!(c.bodies(), w.particles.len());
        assert_eq!(c.spheres.len(), 2 * w.particles.len());
        let q = &w.particles.orientation.as_ref().unwrap().q;
        for (b, qb) in q.iter().enumerate() {
            for k in c.members_of(b) {
                let arm = UnitQuaternion::new_normalize(*qb).transform_vector(&c.offset[k]);
                let x = w.particles.position[b] + arm;
                assert!((c.spheres.position[k] - x).norm() < 1e-12, "member {k} of body {b} is off its place");
                assert_eq!(c.body_id[k], w.particles.id[b]);
            }
        }
    };
    run.step().unwrap();
    {
        let c = run.world.clumps.as_ref().unwrap();
        let s = &c.spheres;
        for i in 0..s.len() {
            for j in 0..i {
                if c.body_id[i] != c.body_id[j] {
                    let d = (s.position[i] - s.position[j]).norm();
                    assert!(d >= s.radius[i] + s.radius[j], "members {i} and {j} of two dimers overlap at the fill");
                }
            }
        }
        check_members(&run);
    }
    while !run.finished() {
        run.step().unwrap();
    }
    check_members(&run);
    let out = run.outflow.as_ref().unwrap().total();
    println!("dimer hopper: {out} dimers out, {} reinserted", run.reinserted);
    assert!(out > 20 && run.reinserted > 0, "discharged {out}, reinserted {}", run.reinserted);
    assert_eq!(run.world.particles.len(), 120);

    // Removal instead of reinsertion: remove every third dimer, the others keep their members.
    let remove: Vec<bool> = (0..run.world.particles.len()).map(|b| b % 3 == 0).collect();
    let kept_ids: Vec<u32> = (0..remove.len()).filter(|&b| !remove[b]).map(|b| run.world.particles.id[b]).collect();
    run.world.remove_grains(&remove);
    assert_eq!(run.world.particles.id, kept_ids);
    run.world.step().unwrap();
    check_members(&run);
}

/// The outputs of clumps: the ParaView frame has one point per member (its `id` the clump's grain
/// id), and the snapshot table carries the orientation quaternion, of unit norm.
#[test]
fn clump_outputs_show_members_and_orientation() {
    let tri = ClumpTemplate::trimer(R, 2.0 * R).unwrap().rigid_body(DENSITY).unwrap();
    let mut p = Particles::new(true);
    let mut c = Clumps::new();
    for k in 0..4 {
        let q = UnitQuaternion::from_euler_angles(0.3 * k as f64, 0.1, -0.2);
        c.add(&mut p, &tri, Vec3::new(0.05 * k as f64, 0.0, 0.0), Vec3::zeros(), Vec3::zeros(), q);
    }
    let w = World::new(p, vec![], ThesisContact::THESIS, Vec3::zeros(), 1e-6, GEAR, 0.1 * R)
        .unwrap()
        .with_clumps(c)
        .unwrap();
    let vtp = sablier::io::vtk::members_vtp(w.clumps.as_ref().unwrap());
    assert!(vtp.contains("NumberOfPoints=\"12\""), "three members for each of four trimers");
    let columns = sablier::io::snapshot::grains(&w.particles, true);
    let names: Vec<&str> = columns
        .iter()
        .map(|c| match c {
            sablier::io::snapshot::Column::Int(n, _) | sablier::io::snapshot::Column::Double(n, _) => *n,
        })
        .collect();
    for q in ["qw", "qx", "qy", "qz"] {
        assert!(names.contains(&q), "snapshot column {q} in {names:?}");
    }
    let o = w.particles.orientation.as_ref().unwrap();
    assert!(o.q.iter().all(|q| (q.norm() - 1.0).abs() < 1e-12));
}
