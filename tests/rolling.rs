//! Rolling resistance (`[rolling]`, `sablier::contact::rolling`): the analytic tests of the two
//! models of Ai et al. (2011), a sphere rolling to a stop on a plane and on an incline, and the
//! engine's guarantees with the EPSD spring (the same bits on any thread count, exact restarts).

use sablier::contact::{HertzMindlin, Material, Rolling, RollingModel, RollingParams};
use sablier::integrate::Integrator;
use sablier::walls::{Wall, WallShape};
use sablier::{Particles, Vec3, World};

const R: f64 = 5e-3;
const DENSITY: f64 = 2500.0;
const G: f64 = 9.81;

/// The law of these tests: Hertz-Mindlin, Y = 1e8 Pa, ν = 0.3, e = 0.5 (the normal bounce damps
/// out in a few ms), μ = 0.5 (enough to roll without slipping in every case here), rigid plane.
fn law() -> HertzMindlin {
    HertzMindlin::of_pair(Material { young: 1e8, poisson: 0.3 }, None, 0.5, 0.5, true)
}

fn rolling(model: RollingModel, mu: f64) -> Rolling {
    rolling_damped(model, mu, 0.3)
}

fn rolling_damped(model: RollingModel, mu: f64, damping: f64) -> Rolling {
    let p = RollingParams { mu, damping, stiffness: 2.25 };
    Rolling { model, pair: p, wall: p }
}

/// A sphere resting on the plane z = 0 under gravity `g` (m/s², any direction with a −z part),
/// settled for 20 ms with the rolling resistance on: the world, at 1e-5 s (t_c/40 at rest).
fn resting_sphere(model: RollingModel, mu_r: f64, g: Vec3) -> World<HertzMindlin> {
    resting_sphere_with(rolling(model, mu_r), g)
}

/// [`resting_sphere`] with the rolling resistance `r`.
fn resting_sphere_with(r: Rolling, g: Vec3) -> World<HertzMindlin> {
    let mut p = Particles::new(false);
    p.push_sphere(Vec3::new(0.0, 0.0, R), Vec3::zeros(), Vec3::zeros(), R, DENSITY).unwrap();
    let plane = Wall::new("plane", WallShape::Plane { point: Vec3::zeros(), normal: Vec3::z() });
    let mut w = World::new(p, vec![plane], law(), g, 1e-5, Integrator::VelocityVerlet, 1e-3).unwrap().with_rolling(r);
    w.run_steps(2_000).unwrap();
    w
}

/// A sphere set rolling at v₀ = 0.1 m/s on a level plane (ω = v₀/R, no slip) stops after the
/// distance the model predicts. Both models resist with the couple μ_r R F_n once the EPSD spring
/// has wound up (over μ_r R F_n / k_r = δ/(2.25 μ_r R), 1-4e-3 rad here, under 2e-5 m of travel),
/// so rolling without slip decelerates at a = (5/7) μ_r g and stops after d = 7 v₀² / (10 μ_r g)
/// (Ai et al. 2011, eq. 20 for a sphere). Checked for μ_r = 0.02, 0.05 and 0.1 with bound 1 %
/// (the lever of the friction force is R − δ/2, δ/R = 2e-4, and the stop is read at the first
/// step where v ≤ 0: one step of 1e-5 s at a ≤ 0.7 m/s² is 7e-6 m/s). EPSD runs without its
/// dashpot (η_r = 0): the dashpot acts only while the spring is below its cap, here during the
/// wind-up after the kick, where its torque 2 η_r √(I_r k_r) ω is 10-40× the cap; with η_r = 0.3
/// the sphere stops 2.15 % short at each μ_r (printed; Ai's model as written). EPSD2 (k_r = k_t R²,
/// wound up within μ_r F_n/(k_t R) ≈ 2e-5 rad) has no dashpot: its η_r = 0.3 is not read, and it
/// stops at the same distance within 1 %.
#[test]
fn a_rolling_sphere_stops_after_the_predicted_distance() {
    for (model, damping) in
        [(RollingModel::Cdt, 0.0), (RollingModel::Epsd, 0.0), (RollingModel::Epsd, 0.3), (RollingModel::Epsd2, 0.3)]
    {
        for mu_r in [0.02, 0.05, 0.1] {
            let mut w = resting_sphere_with(rolling_damped(model, mu_r, damping), Vec3::new(0.0, 0.0, -G));
            let v0 = 0.1;
            w.particles.velocity[0] = Vec3::new(v0, 0.0, 0.0);
            w.particles.omega[0] = Vec3::new(0.0, v0 / R, 0.0);
            let x0 = w.particles.position[0].x;
            let mut steps = 0;
            while w.particles.velocity[0].x > 0.0 {
                w.step().unwrap();
                steps += 1;
                assert!(steps < 2_000_000, "{model:?} μ_r = {mu_r}: never stopped");
            }
            let d = w.particles.position[0].x - x0;
            let expect = 7.0 * v0 * v0 / (10.0 * mu_r * G);
            let t = steps as f64 * w.dt;
            println!(
                "{model:?} η_r = {damping} μ_r = {mu_r}: stopped after {d:.6} m in {t:.4} s (theory {expect:.6} m, {:+.2} %)",
                100.0 * (d / expect - 1.0)
            );
            if damping == 0.0 || model == RollingModel::Epsd2 {
                assert!((d / expect - 1.0).abs() < 0.01, "{model:?} μ_r = {mu_r}: {d} m against {expect} m");
            } else {
                assert!(d < expect && d > 0.95 * expect, "{model:?} η_r = {damping}: {d} m against {expect} m");
            }
            let slip = w.particles.velocity[0].x - w.particles.omega[0].y * (R - 1e-6);
            assert!(slip.abs() < 1e-3 * v0, "{model:?}: the sphere slid ({slip} m/s)");
        }
    }
}

/// On an incline of angle α the couple μ_r R F_n holds a sphere at rest while tan α < μ_r (the
/// torque of gravity about the contact point, m g R sin α, stays below μ_r R m g cos α): under
/// EPSD, at tan α = 0.5 μ_r, it gives elastically by R · m g R sin α / k_r (the rolling spring,
/// k_r = 2.25 k_n μ_r² R², k_n = m g cos α / δ from its measured overlap) plus the tangential
/// spring's give, then stands: it moves less than 1e-9 m between 0.25 and 0.5 s after the tilt,
/// and its give is within 2× the rolling spring's. Above, at tan α = 2 μ_r, it rolls down with
/// a = (5/7) g (sin α − μ_r cos α), under either model: the distance after 0.2 s within 1 %.
/// EPSD2 likewise: its rolling spring, `k_r = k_t R²`, gives `m g sin α / k_t`, as much as the
/// tangential spring under the same force; the give of both, `2 m g sin α / k_t` statically, is
/// checked within 2 % at 0.25 s, when the tangential dashpot has damped the springs' ringing out
/// (the creep after is under 1e-9 m; the lever R − δ/2 and k_t read at the final overlap are
/// 1e-4-order effects).
#[test]
fn on_an_incline_a_sphere_rests_below_the_critical_angle_and_rolls_above() {
    let mu_r = 0.05;
    let gravity = |tan: f64| {
        let a = tan.atan();
        Vec3::new(G * a.sin(), 0.0, -G * a.cos())
    };
    // Settle level, then tilt gravity to tan α = 0.5 μ_r: the sphere starts at rest in contact.
    // Its give over the first 0.25 s, its creep over the next, and the overlap at the end.
    let tilted = |model: RollingModel| {
        let mut w = resting_sphere(model, mu_r, Vec3::new(0.0, 0.0, -G));
        w.gravity = gravity(0.5 * mu_r);
        let x0 = w.particles.position[0];
        w.run_steps(25_000).unwrap();
        let x1 = w.particles.position[0];
        w.run_steps(25_000).unwrap();
        ((x1 - x0).norm(), (w.particles.position[0] - x1).norm(), R - w.particles.position[0].z)
    };
    let (give, creep, delta) = tilted(RollingModel::Epsd);
    let a = (0.5 * mu_r).atan();
    let mass = 4.0 / 3.0 * std::f64::consts::PI * R.powi(3) * DENSITY;
    let k_n = mass * G * a.cos() / delta;
    let k_r = 2.25 * k_n * mu_r * mu_r * R * R;
    let rolling_give = R * mass * G * R * a.sin() / k_r;
    println!("EPSD, tan α = 0.5 μ_r: gave {give:.3e} m (rolling spring {rolling_give:.3e} m), then {creep:.1e} m");
    assert!(creep < 1e-9, "the sphere crept {creep} m below the critical angle");
    assert!(give < 2.0 * rolling_give, "it gave {give} m, the rolling spring {rolling_give} m");
    // EPSD2: k_r = k_t R², so the rolling spring gives m g sin α / k_t, as much as the tangential
    // spring holding the same force m g sin α: the static give is 2 m g sin α / k_t.
    {
        use sablier::contact::ContactLaw;
        let (give, creep, delta) = tilted(RollingModel::Epsd2);
        let k_t = law().tangential_stiffness_lanes(R, delta);
        let statics = 2.0 * mass * G * a.sin() / k_t;
        println!("EPSD2, tan α = 0.5 μ_r: gave {give:.3e} m (static springs {statics:.3e} m), then {creep:.1e} m");
        assert!(creep < 1e-9, "EPSD2: the sphere crept {creep} m below the critical angle");
        assert!((give / statics - 1.0).abs() < 0.02, "EPSD2: it gave {give} m, the springs {statics} m");
    }
    for model in [RollingModel::Cdt, RollingModel::Epsd, RollingModel::Epsd2] {
        let mut w = resting_sphere(model, mu_r, Vec3::new(0.0, 0.0, -G));
        let tan = 2.0 * mu_r;
        w.gravity = gravity(tan);
        let x0 = w.particles.position[0].x;
        w.run_steps(20_000).unwrap();
        let a = tan.atan();
        let expect = 0.5 * (5.0 / 7.0) * G * (a.sin() - mu_r * a.cos()) * 0.2f64.powi(2);
        let d = w.particles.position[0].x - x0;
        println!("{model:?}, tan α = 2 μ_r: rolled {d:.6} m in 0.2 s (theory {expect:.6} m)");
        assert!((d / expect - 1.0).abs() < 0.01, "{model:?}: {d} m against {expect} m");
    }
}

/// The packed box of 3,000 grains with EPSD rolling resistance (and with CDT and EPSD2): the same bits on 1,
/// 2 and 3 threads over 400 steps, rebuilds and re-sorting included (the springs are carried by
/// the list like the tangential history, and summed in the same fixed order).
#[test]
fn rolling_resistance_gives_the_same_bits_on_any_thread_count() {
    for model in [RollingModel::Cdt, RollingModel::Epsd, RollingModel::Epsd2] {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let (p, walls) = sablier::testing::packed_box(3_000, 11);
            let mut w = World::new(p, walls, law(), Vec3::new(0.0, 0.0, -10.0), 2e-6, Integrator::VelocityVerlet, 2e-5)
                .unwrap()
                .with_rolling(rolling(model, 0.1));
            w.sort_grains = true;
            pool.install(|| w.run_steps(400)).unwrap();
            assert!(w.neighbours.builds >= 4 && w.contact_count() > 1_000, "{threads} threads: rebuilds and contacts");
            if model != RollingModel::Cdt {
                assert!(w.neighbours.pair_rolling.iter().any(|s| s.norm() > 0.0), "springs wound up");
            }
            let p = &w.particles;
            let mut bits: Vec<u64> = p
                .position
                .iter()
                .chain(&p.velocity)
                .chain(&p.omega)
                .flat_map(|v| [v.x, v.y, v.z])
                .map(f64::to_bits)
                .collect();
            bits.extend(w.neighbours.pair_rolling.iter().flat_map(|v| [v.x, v.y, v.z]).map(f64::to_bits));
            bits
        };
        let one = run(1);
        assert!(one == run(2) && one == run(3), "{model:?}: thread counts differ");
    }
}

/// Rolling resistance changes the motion (the test above would pass with the torque left out):
/// the same box with and without EPSD differs after 400 steps.
#[test]
fn rolling_resistance_changes_the_motion() {
    let spin = |model: RollingModel| {
        let (p, walls) = sablier::testing::packed_box(1_000, 11);
        let mut w = World::new(p, walls, law(), Vec3::new(0.0, 0.0, -10.0), 2e-6, Integrator::VelocityVerlet, 2e-5)
            .unwrap()
            .with_rolling(rolling(model, 0.3));
        w.run_steps(400).unwrap();
        w.particles.omega.iter().map(|w| w.norm()).sum::<f64>()
    };
    let (without, with) = (spin(RollingModel::None), spin(RollingModel::Epsd));
    println!("total spin without {without:.4e}, with EPSD {with:.4e} rad/s");
    assert!(with < 0.99 * without, "rolling resistance should slow the spins: {with} against {without}");
}

/// A run with EPSD (and one with EPSD2) rolling resistance checkpointed half-way (through bytes, format 7: the springs
/// after the run) and resumed ends with the same bits as the run straight through: grains, springs,
/// outflow. 150 grains of the small hopper ([`sablier::testing::small_hopper_scene`]), μ_r = 0.1 for
/// grains and walls.
#[test]
fn a_checkpoint_carries_the_rolling_springs() {
    use sablier::contact::{RollingKeys, ThesisContact};
    use sablier::io::checkpoint;
    use sablier::run::{Phase, Run};
    use sablier::scene::Scene;
    for model in [RollingModel::Epsd, RollingModel::Epsd2] {
        let scene = Scene {
            name: "rolling".into(),
            rolling: RollingKeys { model, mu: 0.1, ..RollingKeys::default() },
            ..sablier::testing::small_hopper_scene()
        };
        let dt = scene.time_step().unwrap();
        let bits = |r: &Run<ThesisContact>| {
            let p = &r.world.particles;
            let nl = &r.world.neighbours;
            p.position
                .iter()
                .chain(&p.velocity)
                .chain(&p.omega)
                .chain(&nl.pair_rolling)
                .chain(&nl.wall_rolling)
                .flat_map(|v| [v.x, v.y, v.z])
                .map(f64::to_bits)
                .collect::<Vec<_>>()
        };
        let n = 50_000;
        let mut straight = Run::<ThesisContact>::new(scene.clone(), dt).unwrap();
        for _ in 0..2 * n {
            straight.step().unwrap();
        }
        let mut first = Run::<ThesisContact>::new(scene, dt).unwrap();
        for _ in 0..n {
            first.step().unwrap();
        }
        assert_eq!(first.phase, Phase::Discharging, "the checkpoint should fall in the discharge");
        assert!(first.world.neighbours.pair_rolling.iter().any(|s| s.norm() > 0.0), "wound springs to carry");
        assert!(first.world.neighbours.wall_rolling.iter().any(|s| s.norm() > 0.0), "wound wall springs to carry");
        let bytes = checkpoint::to_bytes(&first);
        assert_eq!(bytes[8..12], 7u32.to_le_bytes());
        drop(first);
        let mut resumed = checkpoint::from_bytes::<ThesisContact>(&bytes, "memory").unwrap();
        assert_eq!(resumed.world.rolling, straight.world.rolling, "the rolling resistance comes from the scene");
        for _ in 0..n {
            resumed.step().unwrap();
        }
        assert_eq!(bits(&straight), bits(&resumed), "{model:?}");
    }
}

/// The time-step advice bounds the EPSD rolling spring (`sablier::stability::RollingScales`): its
/// fastest mode is the spin about the centre, `ω_r = √(k_r / 0.4 m R²)` at a wall. On a frictionless
/// plane a spinning sphere is that oscillator alone (no tangential force, no translation), and
/// velocity Verlet is then stable for `ω_r Δt < 2` exactly (Hairer, Lubich & Wanner I.5; η_r = 0):
/// at 0.95 of the bound the spin stays within 1 % of its start; at 1.05 the map's eigenvalue is
/// −1.88 (`λ² + 2.41 λ + 1 = 0`), so a spin of 1e-6 rad/s grows until the spring reaches its cap
/// μ_r R F_n, by more than 1e3× (1.4e5× measured) within 2000 steps.
/// The advice at μ_r = 1.5 names the rolling spring, and at μ_r = 0.1 it is the advice without it.
#[test]
fn the_time_step_advice_bounds_the_rolling_spring() {
    use sablier::contact::{ContactLaw, Linearise};
    use sablier::stability::{self, Limiter};
    let frictionless = HertzMindlin::of_pair(Material { young: 1e8, poisson: 0.3 }, None, 0.5, 0.0, true);
    let mu_r = 1.5;
    let epsd = rolling_damped(RollingModel::Epsd, mu_r, 0.0);
    let mut p = Particles::new(false);
    p.push_sphere(Vec3::new(0.0, 0.0, R), Vec3::zeros(), Vec3::zeros(), R, DENSITY).unwrap();
    let plane = Wall::new("plane", WallShape::Plane { point: Vec3::zeros(), normal: Vec3::z() });
    let g = Vec3::new(0.0, 0.0, -G);
    let mut rest = World::new(p, vec![plane], frictionless, g, 1e-6, Integrator::VelocityVerlet, 1e-3).unwrap();
    rest.run_steps(50_000).unwrap(); // 50 ms: the normal bounce (e = 0.5) has died out
    let overlap = R - rest.particles.position[0].z;
    let m = rest.particles.mass[0];
    let k_r = 2.25 * frictionless.normal_stiffness_lanes(R, overlap) * (mu_r * R).powi(2);
    let bound = 2.0 / (k_r / (0.4 * m * R * R)).sqrt();
    let max_spin = |fraction: f64| {
        let mut w = rest.clone().with_rolling(epsd);
        w.dt = fraction * bound;
        let w0 = 1e-6;
        w.particles.omega[0] = Vec3::new(0.0, w0, 0.0);
        let mut most = 0.0_f64;
        for _ in 0..2_000 {
            w.step().unwrap();
            most = most.max(w.particles.omega[0].norm() / w0);
        }
        most
    };
    let (stable, unstable) = (max_spin(0.95), max_spin(1.05));
    println!(
        "overlap {overlap:.3e} m, ω_r Δt < 2 at Δt < {bound:.4e} s: max |ω|/ω0 {stable:.4} at 0.95×, {unstable:.3e} at 1.05×"
    );
    assert!(stable < 1.01, "stable step: the spin grew to {stable}× its start");
    assert!(unstable > 1e3, "unstable step: the spin only reached {unstable}× its start");

    // The advice: the same formula at the peak overlap of a 1 m/s impact, and the rolling spring
    // named as the limiter at μ_r = 1.5 (it is 2.37 μ_r √(k_n/m) against the normal √(1.5 k_n/m)).
    let vv = Integrator::VelocityVerlet;
    let a = stability::advise(&frictionless, R, DENSITY, 1.0, None, &vv, &epsd).unwrap();
    println!("{a}");
    assert_eq!(a.limiter, Limiter::Rolling);
    let wall = a.contacts.iter().find(|c| c.kind == "grain-wall").unwrap();
    let r = wall.rolling.expect("EPSD has a spring");
    let k_n = frictionless.normal_stiffness_lanes(R, wall.overlap);
    let expect = 2.0 / (2.25 * k_n * (mu_r * R).powi(2) / (0.4 * m * R * R)).sqrt();
    assert!((r.limit / expect - 1.0).abs() < 1e-5, "wall rolling limit {} against 2/ω_r = {expect}", r.limit);
    assert!((a.limit / expect - 1.0).abs() < 1e-5);
    let (k, _) = frictionless.linearise(R, m, wall.overlap);
    assert!(r.omega > (k / m).sqrt(), "at μ_r = 1.5 the rolling spring is the faster mode");
    let err = a.check(1.1 * a.limit).unwrap_err().to_string();
    assert!(err.contains("rolling spring") && err.contains("rolling.mu"), "{err}");
    // A typical μ_r leaves the advice as it was, and CDT (no spring) adds nothing.
    let none = stability::advise(&frictionless, R, DENSITY, 1.0, None, &vv, &Rolling::NONE).unwrap();
    let typical =
        stability::advise(&frictionless, R, DENSITY, 1.0, None, &vv, &rolling(RollingModel::Epsd, 0.1)).unwrap();
    assert_eq!((typical.advised, typical.limiter), (none.advised, none.limiter));
    let cdt = stability::advise(&frictionless, R, DENSITY, 1.0, None, &vv, &rolling(RollingModel::Cdt, 1.5)).unwrap();
    assert!(cdt.contacts.iter().all(|c| c.rolling.is_none()) && cdt.advised == none.advised);
}
