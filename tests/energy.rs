//! The energy balance of a settling packing, booked per contact law
//! ([`sablier::world::ledger`]): the work of gravity is the kinetic energy, the elastic energy
//! stored in the contacts and the energy each law dissipates (normal and tangential parts).
//!
//! The scene: grains dropped from a jittered lattice (12 mm spacing, 5 mm ± 5 % grains, random
//! velocities up to 0.1 m/s and spins up to 20 rad/s) into a cylinder closed by a plane, under
//! g = 10 m/s², integrated by velocity Verlet at Δt = 5 µs (the advised step of these grains under
//! the thesis law is 7.7 µs). The default tests book 10^5 steps per law; the long one,
//! `cargo test --release --test energy -- --ignored`, 10^7 (docs/validation.md §7).

use sablier::contact::{
    ContactLaw, HertzCoefficient, HertzFrictionless, LiggghtsHertzHistory, Rolling, RollingModel, RollingParams,
    StoredEnergy, ThesisContact,
};
use sablier::integrate::Integrator;
use sablier::testing::random_packing;
use sablier::walls::{Wall, WallShape};
use sablier::world::ledger::EnergyLedger;
use sablier::{Vec3, World};

/// The thesis law with the stiff spring of thesis §5.3 (k_t = 1e5 N/m), so friction matters in the tests.
const STIFF: ThesisContact = ThesisContact::THESIS_STIFF;

const DT: f64 = 5e-6;

/// 64 grains (a 4×4×4 lattice) above the bottom of a cylinder of radius 40 mm.
fn settling<L: ContactLaw>(law: L, seed: u64) -> World<L> {
    let spacing = 12e-3;
    let mut p = random_packing(64, spacing, 0.1, seed);
    let centre = Vec3::new(1.5 * spacing, 1.5 * spacing, -8e-3);
    for x in &mut p.position {
        *x -= centre;
    }
    let walls = vec![
        Wall::new("bottom", WallShape::Plane { point: Vec3::zeros(), normal: Vec3::z() }),
        Wall::new("side", WallShape::Cylinder { radius: 0.04, z_min: -0.01, z_max: 0.2 }),
    ];
    World::new(p, walls, law, Vec3::new(0.0, 0.0, -10.0), DT, Integrator::VelocityVerlet, 1e-3).unwrap()
}

/// What a ledger found after `steps` steps (printed whole; the checks read some fields).
#[derive(Debug)]
#[allow(dead_code)]
struct Balance {
    /// Work done by gravity (J).
    gravity_work: f64,
    /// Kinetic energy at the end (J).
    kinetic: f64,
    /// Elastic energy stored at the end, normal and springs (J).
    stored: f64,
    /// Dissipated by the pair law and the wall law, normal and tangential (J).
    pairs: (f64, f64),
    walls: (f64, f64),
    /// Dissipated by the rolling resistance, pairs and walls (J).
    rolling: (f64, f64),
    /// `E(t) + D(t) − E(0)` at the end (J) and its largest magnitude along the way.
    imbalance: f64,
    largest_imbalance: f64,
    /// The smallest amount one part booked in one step (J), and in one window of 1000 steps.
    least_increment: f64,
    least_window: f64,
    /// The smallest value any part's running total took at a thousandth step (J).
    least_total: f64,
}

fn balance<L: ContactLaw + StoredEnergy>(law: L, steps: u64) -> Balance {
    balance_rolling(law, Rolling::NONE, steps)
}

/// [`balance`] with the rolling resistance `rolling`.
fn balance_rolling<L: ContactLaw + StoredEnergy>(law: L, rolling: Rolling, steps: u64) -> Balance {
    let mut w = settling(law, 11).with_rolling(rolling);
    w.step().unwrap();
    let mut ledger = EnergyLedger::open(&w).unwrap();
    let mut largest: f64 = 0.0;
    let parts = |l: &EnergyLedger| {
        [l.pairs.normal, l.pairs.tangential, l.walls.normal, l.walls.tangential, l.pairs.rolling, l.walls.rolling]
    };
    let (mut last, mut least_window, mut least_total) = (parts(&ledger), f64::INFINITY, 0.0f64);
    for s in 0..steps {
        ledger.step(&mut w).unwrap();
        if s % 1000 == 999 {
            largest = largest.max(ledger.imbalance(&w).abs());
            let now = parts(&ledger);
            least_window = (0..6).map(|k| now[k] - last[k]).fold(least_window, f64::min);
            least_total = now.into_iter().fold(least_total, f64::min);
            last = now;
        }
    }
    let e = ledger.energy(&w);
    let imbalance = ledger.imbalance(&w);
    Balance {
        gravity_work: ledger.start.gravity - e.gravity,
        kinetic: e.kinetic,
        stored: e.normal_elastic + e.springs + e.rolling_springs,
        pairs: (ledger.pairs.normal, ledger.pairs.tangential),
        walls: (ledger.walls.normal, ledger.walls.tangential),
        rolling: (ledger.pairs.rolling, ledger.walls.rolling),
        imbalance,
        largest_imbalance: largest.max(imbalance.abs()),
        least_increment: ledger.least_increment,
        least_window,
        least_total,
    }
}

/// The bounds every law meets: the balance closes to `tol` of the work of gravity at every
/// thousandth step, and each dissipated part is booked and non-negative.
fn check(name: &str, b: &Balance, tol: f64) {
    println!("{name}: {b:?}");
    assert!(b.gravity_work > 0.02, "{name}: the grains fell ({} J)", b.gravity_work);
    assert!(
        b.largest_imbalance <= tol * b.gravity_work,
        "{name}: imbalance {} J against {tol} × {} J of gravity work",
        b.largest_imbalance,
        b.gravity_work
    );
    for (part, d) in [
        ("pair normal", b.pairs.0),
        ("pair tangential", b.pairs.1),
        ("wall normal", b.walls.0),
        ("wall tangential", b.walls.1),
        ("pair rolling", b.rolling.0),
        ("wall rolling", b.rolling.1),
    ] {
        assert!(d >= 0.0, "{name}: {part} dissipation {d} J");
    }
}

// Tolerance: velocity Verlet's energy error is of order (Δt/t_c)² per collision and does not
// accumulate for a conservative force (it is symplectic); the dissipative terms are booked with
// the velocities that make them exact for the kinetic energy (ledger docs). At Δt = t_c/90
// (t_c ≈ 0.45 ms) that is ~1e-4 of the energy a collision exchanges. Measured over 10^5 steps:
// 1.0e-5 (elastic), 4.9e-5 (LIGGGHTS), 2.7e-4 and 1.5e-4 (thesis, k_t = 100 and 1e5) of the work
// of gravity. The bound 2e-3 is 7× the largest; a missed dissipation term (the slip's is ~10 % of
// the total) fails it, and so did the first draft of the ledger, which booked the damping with the
// half-step velocities the law reads: 7 % for the thesis law.

/// The elastic Hertz law dissipates nothing: the balance is kinetic + gravity + stored energy,
/// and every part of D stays zero.
#[test]
fn an_elastic_packing_keeps_its_energy() {
    let b = balance(HertzFrictionless { e: HertzCoefficient(1e8) }, 100_000);
    check("elastic Hertz", &b, 2e-3);
    assert_eq!((b.pairs, b.walls), ((0.0, 0.0), (0.0, 0.0)), "an elastic law booked a dissipation");
}

/// The thesis law at both springs: the balance closes, every dissipated part ends positive, and
/// the packing has lost most of the work of gravity. (A running total may dip below zero while the
/// first impacts slide: Luding's reset holds a sliding spring at `μ_d F_n / k_t`, so it lengthens
/// as `F_n` grows without tangential work, energy booked back when it shortens or opens;
/// [`sablier::world::ledger`]. The dip is printed as `least_total`.)
#[test]
fn the_thesis_law_books_what_it_dissipates() {
    for (name, law) in [("thesis k_t = 100", ThesisContact::THESIS), ("thesis k_t = 1e5", STIFF)] {
        let b = balance(law, 100_000);
        check(name, &b, 2e-3);
        // The dip is bounded by the springs of the contacts sliding at one time: ~1e-5 J here.
        assert!(b.least_total > -1e-3 * b.gravity_work, "{name}: a running total fell to {} J", b.least_total);
        assert!(b.pairs.0 + b.pairs.1 + b.walls.0 + b.walls.1 > 0.5 * b.gravity_work, "{name}: {b:?}");
    }
}

/// The LIGGGHTS law: its spring stiffness grows with the overlap at a fixed spring, so its
/// tangential entry may take small negative steps; the balance still closes.
#[test]
fn the_liggghts_law_books_what_it_dissipates() {
    let b = balance(LiggghtsHertzHistory::default(), 100_000);
    check("LIGGGHTS", &b, 2e-3);
}

/// Rolling resistance (μ_r = 0.1 for grains and walls) on the LIGGGHTS law: under CDT and under EPSD
/// (η_r = 0.3) the balance closes with the rolling couple's work booked, less the EPSD springs'
/// energy (ledger docs), and the rolling part is positive and a real share of the losses: energy is
/// never gained by the couple over the random contacts of the settling packing. Without it booked
/// the balance would miss the rolling part (printed), larger than the bound.
#[test]
fn rolling_resistance_books_what_it_dissipates() {
    for model in [RollingModel::Cdt, RollingModel::Epsd] {
        let p = RollingParams { mu: 0.1, damping: 0.3, stiffness: 2.25 };
        let b = balance_rolling(LiggghtsHertzHistory::default(), Rolling { model, pair: p, wall: p }, 100_000);
        let name = format!("LIGGGHTS with {model:?}");
        check(&name, &b, 2e-3);
        let rolling = b.rolling.0 + b.rolling.1;
        assert!(rolling > 2e-3 * b.gravity_work, "{name}: rolling dissipation {rolling} J");
        assert!(b.least_total > -1e-3 * b.gravity_work, "{name}: a running total fell to {} J", b.least_total);
    }
}

/// 10^7 steps (50 s simulated) of each law: the settled packing's balance stays closed.
#[test]
#[ignore = "long: 10^7 steps per law, about a minute each in release"]
fn energy_balance_over_ten_million_steps() {
    for (name, b) in [
        ("thesis k_t = 100", balance(ThesisContact::THESIS, 10_000_000)),
        ("thesis k_t = 1e5", balance(STIFF, 10_000_000)),
        ("LIGGGHTS", balance(LiggghtsHertzHistory::default(), 10_000_000)),
    ] {
        check(name, &b, 2e-3);
    }
}

/// Each law's stored energies are its own: the elastic normal force is the law's force at rest
/// (ξ̇ = 0, to rounding) and the derivative of its potential (central differences, relative 1e-6:
/// the truncation error of a step of 1e-3 ξ on ξ^{5/2} is ~1e-7), over overlaps of 0.1-100 µm.
#[test]
fn stored_energies_are_the_laws_own() {
    use sablier::contact::{ContactGeometry, TangentialHistory};
    fn check<L: ContactLaw + StoredEnergy>(name: &str, law: L) {
        let (r, m) = (2.5e-3, 2e-3);
        for overlap in [1e-7, 1e-6, 1e-5, 1e-4] {
            let g = ContactGeometry::pair(Vec3::z(), overlap, 0.0, Vec3::zeros(), r, m);
            let mut fresh = TangentialHistory::NEW;
            let f = law.force(&g, &mut fresh, 1e-6).normal;
            let el = law.elastic_normal(r, overlap);
            assert!((f - el).abs() <= 1e-12 * el, "{name} at {overlap} m: force {f} N, elastic part {el} N");
            let h = 1e-3 * overlap;
            let slope = (law.normal_potential(r, overlap + h) - law.normal_potential(r, overlap - h)) / (2.0 * h);
            assert!((slope - el).abs() <= 1e-6 * el, "{name} at {overlap} m: dU/dξ {slope} N against {el} N");
        }
        assert_eq!(law.normal_potential(r, -1e-6), 0.0, "{name}: energy apart");
    }
    check("thesis", ThesisContact::THESIS);
    check("LIGGGHTS", LiggghtsHertzHistory::default());
    check("elastic Hertz", HertzFrictionless { e: HertzCoefficient(1e8) });
    let glass = sablier::contact::Material { young: 4.8e10, poisson: 0.2 };
    check("Hertz-Mindlin, rigid wall", sablier::contact::HertzMindlin::of_pair(glass, None, 0.9, 0.35, false));
}

/// A random contact with rolling resistance never gains energy (issue 22, property test). One
/// sphere (R = 5 mm, 2500 kg/m³) meets a second sphere or a rigid plane at a random speed
/// (0.05-1 m/s), incidence (5-90°) and spin (up to 2 v/R about a random axis), pressed on by a
/// random gravity (0-20 m/s², towards the other body), under the LIGGGHTS law (e = 0.5-0.95,
/// μ = 0.1-0.8) with CDT, EPSD or EPSD2 (μ_r = 0.01-0.5, η_r = 0-1), 20 ms at Δt = 1 µs (t_c/100 at the
/// fastest impact). The ledger's rolling part (the couple's work on the relative rotation less the
/// EPSD spring's energy, [`sablier::world::ledger`]) is checked:
/// - CDT opposes the relative rotation, but its couple is held over a step in which the relative
///   spin may reverse (the chatter near rest of a constant-torque model, which Ai et al. 2011 discuss for their
///   type A): the running total may dip by
///   at most one step's couple impulse on the relative spin, (M_m Δt)²/I_r, M_m = μ_r R* F_el at the
///   largest overlap (one run of 256 cases, 2026-12-23: 1 of 138 CDT cases dips, to 0.075 of
///   it; another, with EPSD2 drawn too: none of 105).
/// - EPSD's stiffness k_r = c_k k_n μ_r² R*² follows the secant normal stiffness k_n ∝ √ξ, so at a
///   fixed spring torque its stored energy |M|²/(2 k_r) rises as the overlap shrinks, without work
///   (the LIGGGHTS tangential spring alike, above): the running total may dip while a contact
///   unloads, by less than the energy the spring holds (the same run: 2 of 118
///   dip, to 0.10 of what it held; the other: 1 of 81, to 0.13). EPSD2's k_r = k_t R*² follows
///   Mindlin's k_t ∝ √ξ in the same way (12 of 71 dip, to 0.44 of what the spring held: its spring
///   is ~50× stiffer at the same cap, so it holds less and is at its cap more often).
/// - Every model ends with a loss: the total at the end ≥ −1e-9 of the stake (measured: ≥ +5e-7).
/// - The balance closes to 1e-3 of the energy at stake (kinetic at the start plus gravity's
///   work; Verlet's error is ~(Δt/t_c)² = 1e-4 of it per collision, the elastic tests above);
///   measured ≤ 3.7e-5 (the other run: ≤ 8.6e-5).
///
/// Mutations caught: CDT's couple with its sign flipped (it drives the relative rotation) fails
/// the first check; EPSD's spring wound the wrong way fails the second.
mod rolling_property {
    use super::*;
    use proptest::prelude::*;
    use sablier::Particles;

    fn unit(a: f64, b: f64) -> Vec3 {
        let (ct, st) = (a.cos(), a.sin());
        Vec3::new(st * b.cos(), st * b.sin(), ct)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        #[test]
        fn a_rolling_contact_never_gains_energy(
            wall in any::<bool>(), pick in 0..3usize,
            mu_r in 0.01..0.5f64, eta in 0.0..1.0f64, e in 0.5..0.95f64, mu in 0.1..0.8f64,
            speed in 0.05..1.0f64, incidence in 5.0..90.0f64, g in 0.0..20.0f64,
            spin_axis in (0.0..std::f64::consts::PI, 0.0..std::f64::consts::TAU), spin in 0.0..2.0f64,
            tangent_angle in 0.0..std::f64::consts::TAU,
        ) {
            const R: f64 = 5e-3;
            let n = Vec3::z();
            let t = Vec3::new(tangent_angle.cos(), tangent_angle.sin(), 0.0);
            let a = incidence.to_radians();
            let v = (t * a.cos() - n * a.sin()) * speed;
            let w = unit(spin_axis.0, spin_axis.1) * (spin * speed / R);
            let mut p = Particles::new(false);
            let mut walls = Vec::new();
            if wall {
                walls.push(Wall::new("plane", WallShape::Plane { point: Vec3::zeros(), normal: n }));
                p.push_sphere(n * (R + 1e-5), v, w, R, 2500.0).unwrap();
            } else {
                // The lower sphere moves the other way, so the pair's centre of mass is at rest.
                p.push_sphere(-n * (R + 5e-6), -v, -w, R, 2500.0).unwrap();
                p.push_sphere(n * (R + 5e-6), v, w, R, 2500.0).unwrap();
            }
            let law = LiggghtsHertzHistory::from_material(1e8, 0.3, e, mu);
            let rp = RollingParams { mu: mu_r, damping: eta, stiffness: 2.25 };
            let model = [RollingModel::Cdt, RollingModel::Epsd, RollingModel::Epsd2][pick];
            // Gravity presses the upper sphere down and, between two spheres, the lower one up
            // (two opposite constant forces are not a field; the pair case takes g = 0 instead).
            let gravity = if wall { -n * g } else { Vec3::zeros() };
            let mut world = World::new(p, walls, law, gravity, 1e-6, Integrator::VelocityVerlet, 1e-3)
                .unwrap()
                .with_wall_law(law)
                .with_rolling(Rolling { model, pair: rp, wall: rp });
            world.step().unwrap();
            let mut ledger = EnergyLedger::open(&world).unwrap();
            let (mut least, mut held, mut overlap) = (0.0f64, 0.0f64, 0.0f64);
            for _ in 0..20_000 {
                ledger.step(&mut world).unwrap();
                least = least.min(ledger.pairs.rolling + ledger.walls.rolling);
                held = held.max(ledger.energy(&world).rolling_springs);
                let x = &world.particles.position;
                overlap = overlap.max(if wall { R - x[0].z } else { 2.0 * R - (x[1] - x[0]).norm() });
            }
            // One step's chatter of CDT's couple (below): the relative spin's moment of inertia is
            // I = 0.4 m R² at a wall and I/2 between two equal spheres (each takes the couple).
            let (m, r_eff) = (world.particles.mass[0], if wall { R } else { R / 2.0 });
            let inertia = if wall { 0.4 * m * R * R } else { 0.2 * m * R * R };
            let chatter = (mu_r * r_eff * law.elastic_normal(r_eff, overlap) * 1e-6).powi(2) / inertia;
            let e_now = ledger.energy(&world);
            let stake = ledger.start.kinetic + (ledger.start.gravity - e_now.gravity).abs();
            let end = ledger.pairs.rolling + ledger.walls.rolling;
            if model != RollingModel::Cdt {
                prop_assert!(least >= -held - 1e-12 * stake, "rolling part fell to {least:e} J, the spring held {held:e} J");
            } else {
                prop_assert!(least >= -chatter, "CDT's rolling part fell to {least:e} J (one step's chatter {chatter:e} J)");
            }
            prop_assert!(end >= -1e-9 * stake, "the contact gained {:e} J by its rolling couple", -end);
            let imbalance = ledger.imbalance(&world).abs();
            prop_assert!(imbalance <= 1e-3 * stake, "imbalance {imbalance:e} J of {stake:e} J");
        }
    }
}
