//! Property tests: conservation laws and symmetries that must hold for any configuration, and
//! the neighbour search against the O(N²) reference. Random cases come from proptest (pairs) and
//! from seeded packings.

use proptest::prelude::*;
use sablier::contact::{
    ContactLaw, CundallStrackLuding, HertzCoefficient, HertzFrictionless, LiggghtsHertzHistory, ThesisContact,
};
use sablier::integrate::{GearCoefficients, Integrator};
use sablier::neighbour::{NeighbourList, brute_force_pairs, build_pairs};
use sablier::testing::random_packing;
use sablier::walls::{Wall, WallShape};
use sablier::{Particles, Vec3, World};

const GEAR: Integrator = Integrator::Gear5(GearCoefficients::VELOCITY_DEPENDENT);
/// The thesis law with the stiff spring of thesis §5.3 (k_t = 1e5 N/m), so friction matters in the tests.
const STIFF: ThesisContact = ThesisContact::THESIS_STIFF;

fn vec3(range: f64) -> impl Strategy<Value = Vec3> {
    (-range..range, -range..range, -range..range).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// Forces and torques of one pair evaluated with the grains in the order (a, b).
fn pair_forces<L: ContactLaw>(law: L, grains: [(Vec3, Vec3, Vec3, f64); 2]) -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec3>) {
    let mut p = Particles::new(false);
    for (x, v, w, r) in grains {
        p.push_sphere(x, v, w, r, 8000.0).unwrap();
    }
    let mut world = World::new(p, Vec::new(), law, Vec3::zeros(), 1e-6, GEAR, 1e-3).unwrap();
    world.compute_forces();
    (world.particles.force.clone(), world.particles.torque.clone(), world.particles.position.clone())
}

fn check_pair<L: ContactLaw>(
    law: L,
    a: (Vec3, Vec3, Vec3, f64),
    b: (Vec3, Vec3, Vec3, f64),
) -> Result<(), TestCaseError> {
    let (f, t, x) = pair_forces(law, [a, b]);
    let (f2, t2, _) = pair_forces(law, [b, a]);
    let scale = f[0].norm().max(1e-30);
    // Third law, and the same force whatever the order of the grains (to rounding, 1e-12).
    prop_assert!((f[0] + f[1]).norm() <= 1e-12 * scale, "{:?} {:?}", f[0], f[1]);
    prop_assert!((f[0] - f2[1]).norm() <= 1e-12 * scale, "{:?} {:?}", f[0], f2[1]);
    prop_assert!((t[0] - t2[1]).norm() <= 1e-12 * (t[0].norm() + t[1].norm()).max(1e-30));
    // Zero net torque about the origin: the lever arms R − ξ/2 add up to the centre distance.
    let net = x[0].cross(&f[0]) + x[1].cross(&f[1]) + t[0] + t[1];
    let tscale = (x[0].norm() * f[0].norm() + t[0].norm() + t[1].norm()).max(1e-30);
    prop_assert!(net.norm() <= 1e-12 * tscale, "net torque {net:?} vs {tscale}");
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// The LIGGGHTS law's kernel (square roots shared) equals the plain composition of its normal
    /// and tangential functions, force and updated history, to 1e-13 relative (a few roundings of
    /// √(ab) against √a √b), for random overlaps, rates, tangential velocities and springs, sticking
    /// and sliding.
    #[test]
    fn liggghts_kernel_equals_its_reference(
        overlap in 1e-9f64..1e-3,
        rate in -5.0f64..5.0,
        vt in vec3(1.0),
        spring in vec3(1e-4),
        r_eff in 1e-3f64..1e-2,
        m_eff in 1e-4f64..1e-1,
        e in 0.05f64..1.0,
        mu in 0.0f64..1.0,
        limit in any::<bool>(),
    ) {
        use sablier::contact::{ContactGeometry, TangentialHistory};
        let n = Vec3::new(0.3, -0.4, 0.866).normalize();
        let law = LiggghtsHertzHistory { limit_force: limit, ..LiggghtsHertzHistory::from_material(1.485e8, 0.1, e, mu) };
        let g = ContactGeometry::pair(n, overlap, rate, vt - n * n.dot(&vt), r_eff, m_eff);
        let h0 = TangentialHistory::new(spring - n * n.dot(&spring), false);
        let (mut h1, mut h2) = (h0, h0);
        let a = law.force(&g, &mut h1, 1e-6);
        let b = law.force_reference(&g, &mut h2, 1e-6);
        // Rounding scales with the terms, not their sum: the normal force is the elastic term plus
        // the damping term, which can nearly cancel (found: 0.465 N out of terms ~10× larger gave a
        // relative difference 1.2e-13 of the sum). The elastic term alone: the same contact at rest.
        let mut h3 = h0;
        let elastic = law.force_reference(&ContactGeometry { overlap_rate: 0.0, ..g }, &mut h3, 1e-6).normal;
        let terms = elastic.abs() + (b.normal - elastic).abs();
        let scale = terms.max(a.tangential.norm()).max(1e-30);
        prop_assert!((a.normal - b.normal).abs() <= 1e-13 * scale, "{} {}", a.normal, b.normal);
        prop_assert!((a.tangential - b.tangential).norm() <= 1e-13 * scale);
        // The spring's rounding scales with the springs going in and out (μ = 0 slides to a zero
        // spring, whose own norm is no scale).
        let spring_scale = h2.spring.norm().max(h0.spring.norm() + vt.norm() * 1e-6).max(1e-30);
        prop_assert!((h1.spring - h2.spring).norm() <= 1e-13 * spring_scale, "{:?} {:?}", h1.spring, h2.spring);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Newton's third law, order independence and zero net torque of every pair force, for random
    /// radii, overlaps, velocities and spins, with the thesis and the LIGGGHTS laws.
    #[test]
    fn pair_forces_obey_third_law(
        ra in 4.75e-3..5.25e-3f64, rb in 4.75e-3..5.25e-3f64, overlap in 1e-7..2e-4f64,
        dir in vec3(1.0), centre in vec3(0.1), va in vec3(1.0), vb in vec3(1.0), wa in vec3(200.0), wb in vec3(200.0),
    ) {
        prop_assume!(dir.norm() > 1e-3);
        let n = dir.normalize();
        let xa = centre;
        let xb = centre + n * (ra + rb - overlap);
        let a = (xa, va, wa, ra);
        let b = (xb, vb, wb, rb);
        check_pair(STIFF, a, b)?;
        check_pair(LiggghtsHertzHistory::from_material(5e6, 0.45, 0.5, 0.5), a, b)?;
    }

    /// The cell/Verlet neighbour set equals the O(N²) set for random positions, radii and skins,
    /// with the grains in lattice order, shuffled, and sorted by cell (the search then takes its
    /// path for grains in cell order, which skips the lower members of a row at once).
    #[test]
    fn cell_list_equals_brute_force(seed in 0u64..10_000, n in 2usize..300, spacing in 6e-3..2e-2f64, skin in 1e-4..5e-3f64) {
        use rand::{SeedableRng, seq::SliceRandom};
        let mut p = random_packing(n, spacing, 0.0, seed);
        prop_assert_eq!(build_pairs(&p, skin), brute_force_pairs(&p, skin));
        let mut order: Vec<usize> = (0..n).collect();
        order.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed));
        p.permute(&order);
        prop_assert_eq!(build_pairs(&p, skin), brute_force_pairs(&p, skin));
        NeighbourList::new(skin).rebuild_sorted(&mut p, &[]);
        prop_assert_eq!(build_pairs(&p, skin), brute_force_pairs(&p, skin));
    }

    /// Every wall's `gap` is a lower bound on the distance to contact, which the wall candidate
    /// lists rely on: a sphere whose gap is g > 0 touches nothing after any move shorter than g.
    /// Shapes: the hopper and the flat-bottomed silo (cone at Θ = 60° and Θ = 0, orifice edge,
    /// plate or disc), a cylinder and an inclined plane, in a 20 cm box around the orifice.
    #[test]
    fn wall_gap_is_a_lower_bound_on_contact(
        c in vec3(0.1), dir in vec3(1.0), frac in 0.0..1.0f64, radius in 1e-3..8e-3f64, flat in any::<bool>()
    ) {
        let theta = if flat { 0.0 } else { 60f64.to_radians() };
        let mut shapes: Vec<WallShape> =
            WallShape::hopper(theta, 0.04, 0.08, 2.5e-3).iter().map(|w| w.shape).collect();
        shapes.push(WallShape::Cylinder { radius: 0.08, z_min: 0.02, z_max: 0.3 });
        shapes.push(WallShape::Plane { point: Vec3::new(0.0, 0.0, -0.01), normal: Vec3::new(0.3, 0.0, 1.0).normalize() });
        prop_assume!(dir.norm() > 1e-3);
        for shape in shapes {
            let g = shape.gap(&c, radius);
            if g > 0.0 {
                let moved = c + dir.normalize() * (frac * g * 0.999);
                prop_assert!(shape.contact(&moved, radius).is_none(), "{shape:?}: gap {g} at {c:?}, contact at {moved:?}");
            }
        }
    }
}

/// A dense random packing (overlaps up to ~5 % of R) with spins, no gravity, no walls.
fn packing_world<L: ContactLaw>(law: L, dt: f64, seed: u64) -> World<L> {
    let p = random_packing(64, 9.8e-3, 0.5, seed);
    World::new(p, Vec::new(), law, Vec3::zeros(), dt, GEAR, 1e-3).unwrap()
}

/// The largest distance (m) between a grain of `b` and the grain of `a` with the same id, `a`
/// keeping its grains in id order (index = id).
fn largest_difference_by_id<L: ContactLaw>(a: &World<L>, b: &World<L>) -> f64 {
    (0..b.particles.len())
        .map(|k| (b.particles.position[k] - a.particles.position[b.particles.id[k] as usize]).norm())
        .fold(0.0, f64::max)
}

/// Total momentum is conserved without gravity and walls: the Gear corrector is linear in the
/// forces, which sum to zero pair by pair, so only rounding remains (1e-12 of Σ m|v|).
#[test]
fn momentum_conserved_in_free_packing() {
    for seed in 0..4 {
        let mut w = packing_world(STIFF, 1e-6, seed);
        let scale: f64 = (0..w.particles.len()).map(|i| w.particles.mass[i] * w.particles.velocity[i].norm()).sum();
        let p0 = w.particles.momentum();
        w.run_steps(2000).unwrap();
        assert!(w.contact_count() > 0);
        let dp = (w.particles.momentum() - p0).norm() / scale;
        println!("seed {seed}: |Δp|/Σm|v| = {dp:.2e}");
        assert!(dp < 1e-12, "{dp}");
    }
}

/// Angular momentum with friction: the contact torques balance exactly at every evaluation
/// (checked in `pair_forces_obey_third_law`), so the change of L over a run is the integration
/// error alone, and it must shrink with dt (a force-level imbalance would not). The tangential
/// spring is integrated by ζ ← ζ + v_t Δt and stick/slip switches make the force non-smooth, so the
/// order is low (about 2 is seen); the test asks for a decrease by more than 1.5 when dt halves,
/// and below 1e-6 of Σ |r × m v| + |I ω| at dt = 1e-6 s.
#[test]
fn angular_momentum_conserved_with_friction() {
    let run = |dt: f64| -> (f64, f64) {
        let mut w = packing_world(STIFF, dt, 7);
        let p = &w.particles;
        let scale: f64 = (0..p.len())
            .map(|i| p.position[i].cross(&(p.velocity[i] * p.mass[i])).norm() + p.spin_angular_momentum(i).norm())
            .sum();
        let l0 = w.particles.angular_momentum();
        w.run_steps((2e-3 / dt).round() as u64).unwrap();
        ((w.particles.angular_momentum() - l0).norm() / scale, scale)
    };
    let (e1, _) = run(1e-6);
    let (e2, _) = run(5e-7);
    println!("ΔL/L: dt=1e-6 {e1:.3e}, dt=5e-7 {e2:.3e}, ratio {:.1}", e1 / e2);
    assert!(e1 < 1e-6, "{e1}");
    assert!(e1 / e2 > 1.5 || e1 < 1e-13, "ratio {}", e1 / e2);
}

/// A frictionless elastic gas of 125 grains in a closed box (six planes) keeps its total energy
/// (kinetic + Hertz elastic, E_el = (2/5) E sqrt(R*) ξ^{5/2} per contact) within 1e-4 relative
/// over 1e5 steps: the law conserves energy, so the drift is the integrator's.
#[test]
fn elastic_gas_in_box_conserves_energy() {
    let e = HertzCoefficient(1e8);
    let law = HertzFrictionless { e };
    let mut p = random_packing(125, 1.6e-2, 1.0, 3);
    for i in 0..p.len() {
        p.omega[i] = Vec3::zeros();
    }
    let side = 5.0 * 1.6e-2;
    let lo = Vec3::repeat(-1.6e-2 + 0.0);
    let hi = Vec3::repeat(side);
    let mut walls = Vec::new();
    for k in 0..3 {
        let mut n = Vec3::zeros();
        n[k] = 1.0;
        walls.push(Wall::new("lo", WallShape::Plane { point: lo, normal: n }));
        walls.push(Wall::new("hi", WallShape::Plane { point: hi, normal: -n }));
    }
    let energy = |w: &World<HertzFrictionless>| -> f64 {
        let p = &w.particles;
        let mut el = 0.0;
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                let xi = p.radius[i] + p.radius[j] - (p.position[j] - p.position[i]).norm();
                if xi > 0.0 {
                    let r_eff = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
                    el += 0.4 * e.0 * r_eff.sqrt() * xi.powf(2.5);
                }
            }
            for wall in &w.walls {
                if let Some(c) = wall.shape.contact(&p.position[i], p.radius[i]) {
                    el += 0.4 * e.0 * c.r_eff.sqrt() * c.overlap.powf(2.5);
                }
            }
        }
        p.kinetic_energy() + el
    };
    let mut w =
        World::new(p, walls, law, Vec3::zeros(), 1e-5, Integrator::Gear5(GearCoefficients::POSITION_ONLY), 1e-3)
            .unwrap();
    let e0 = energy(&w);
    w.run_steps(100_000).unwrap();
    let drift = (energy(&w) / e0 - 1.0).abs();
    println!("elastic gas: relative energy drift over 1e5 steps {drift:.3e}, neighbour builds {}", w.neighbours.builds);
    assert!(drift < 1e-4, "{drift}");
}

/// Reordering the grains does not change the physics: a frictional packing (thesis law, 64 grains,
/// 3000 steps) run with a random permutation of the grains at every step (and a neighbour rebuild
/// carrying the contact history) ends where the unpermuted run ends, grain by grain (by id). Only the
/// summation order differs, so the positions agree to rounding amplified by the chaotic dynamics;
/// 1e-9 of the distance travelled is far above that and far below the effect of a history carried
/// with the wrong sign or to the wrong pair (which changes the tangential forces at O(1)).
#[test]
fn reordering_grains_does_not_change_the_physics() {
    use rand::{SeedableRng, seq::SliceRandom};
    let law = ThesisContact::THESIS;
    let mut a = packing_world(law, 1e-6, 7);
    let mut b = a.clone();
    let start: Vec<Vec3> = a.particles.position.clone();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for _ in 0..3000 {
        a.step().unwrap();
        b.step().unwrap();
        let mut order: Vec<usize> = (0..b.particles.len()).collect();
        order.shuffle(&mut rng);
        b.neighbours.rebuild_reordered(&mut b.particles, &b.walls, &order);
    }
    assert!(a.contact_count() > 0, "the test must exercise contacts");
    let travel = a.particles.position.iter().zip(&start).map(|(x, s)| (x - s).norm()).fold(0.0, f64::max);
    let worst = largest_difference_by_id(&a, &b);
    println!("reordered vs plain: largest position difference {worst:.3e} m of {travel:.3e} m travelled");
    assert!(worst < 1e-9 * travel, "{worst} vs {travel}");
}

/// The same with walls and gravity: 64 grains falling with friction into a cone with its orifice
/// edge and plate (the thesis hopper walls), random permutation at every step.
#[test]
fn reordering_grains_does_not_change_the_physics_with_walls() {
    use rand::{SeedableRng, seq::SliceRandom};
    use sablier::walls::WallShape;
    let mut p = random_packing(64, 1.2e-2, 0.1, 9);
    // Place the packing just above the plate of a Θ = 60°, D = 8R hopper, centred on the axis.
    for x in p.position.iter_mut() {
        *x += Vec3::new(-0.02, -0.02, 0.04);
    }
    let walls = WallShape::hopper(60f64.to_radians(), 0.04, 0.2, 2.5e-3).to_vec();
    let mut a = World::new(p, walls, ThesisContact::THESIS, Vec3::new(0.0, 0.0, -10.0), 1e-6, GEAR, 1e-3).unwrap();
    let mut b = a.clone();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    for step in 0..20_000 {
        a.step().unwrap();
        b.step().unwrap();
        if step % 7 == 0 {
            let mut order: Vec<usize> = (0..b.particles.len()).collect();
            order.shuffle(&mut rng);
            b.neighbours.rebuild_reordered(&mut b.particles, &b.walls, &order);
        }
    }
    let wall_contacts = a.wall_contacts().len();
    assert!(a.contact_count() > 0 && wall_contacts > 0, "the test must exercise pair and wall contacts");
    let worst = largest_difference_by_id(&a, &b);
    println!("with walls: largest position difference {worst:.3e} m ({wall_contacts} wall contacts)");
    assert!(worst < 1e-12, "{worst}");
}

/// The neighbour list is rebuilt only when some grain has moved half the skin. Rebuilding at every
/// step instead must give the same bits: 64 grains falling with friction into the hopper walls
/// under gravity (contacts opening and closing, wall contacts), 20,000 steps. The extra candidates
/// touch nothing and add zero force; a contact that formed between two rebuilds without being a
/// candidate (a skin rule too loose), or a spring lost at a rebuild, would change the bits.
#[test]
fn rebuilding_the_neighbour_list_every_step_changes_nothing() {
    use sablier::walls::WallShape;
    let mut p = random_packing(64, 1.2e-2, 0.1, 9);
    for x in p.position.iter_mut() {
        *x += Vec3::new(-0.02, -0.02, 0.04);
    }
    let walls = WallShape::hopper(60f64.to_radians(), 0.04, 0.2, 2.5e-3).to_vec();
    let mut a = World::new(p, walls, STIFF, Vec3::new(0.0, 0.0, -10.0), 1e-6, GEAR, 1e-3).unwrap();
    let mut b = a.clone();
    for _ in 0..20_000 {
        a.step().unwrap();
        b.neighbours.stale = true;
        b.step().unwrap();
    }
    assert!(a.contact_count() > 0 && !a.wall_contacts().is_empty(), "the test must exercise contacts");
    assert!(
        a.neighbours.builds < b.neighbours.builds / 100,
        "{} vs {} builds",
        a.neighbours.builds,
        b.neighbours.builds
    );
    let bits = |w: &World<ThesisContact>| -> Vec<u64> {
        let p = &w.particles;
        p.position.iter().chain(&p.velocity).chain(&p.omega).flat_map(|v| [v.x, v.y, v.z]).map(f64::to_bits).collect()
    };
    assert!(bits(&a) == bits(&b), "rebuilding every step changed the result");
}

/// The wall candidate list (grains within the skin of a wall) skips the wall tests of the other
/// grains. Testing every grain against every wall at every step must give the same result: the
/// 64 falling grains of the test above into the hopper's cone and orifice plate, 20,000 steps.
/// A candidate rule too tight (a grain reaching a wall between two rebuilds without being a
/// candidate) would change it. Compared with `==`: a non-touching wall slot adds +0 N, which can
/// only turn a −0 into +0.
#[test]
fn testing_every_wall_for_every_grain_changes_nothing() {
    use sablier::walls::WallShape;
    let mut p = random_packing(64, 1.2e-2, 0.1, 9);
    for x in p.position.iter_mut() {
        *x += Vec3::new(-0.02, -0.02, 0.04);
    }
    let walls = WallShape::hopper(60f64.to_radians(), 0.04, 0.2, 2.5e-3).to_vec();
    let mut a = World::new(p, walls, STIFF, Vec3::new(0.0, 0.0, -10.0), 1e-6, GEAR, 1e-3).unwrap();
    let mut b = a.clone();
    b.neighbours.all_wall_candidates = true;
    let (mut fewer, mut wall_contacts) = (0usize, 0usize);
    for _ in 0..20_000 {
        a.step().unwrap();
        b.step().unwrap();
        fewer = fewer.max(b.neighbours.wall_pairs.len() - a.neighbours.wall_pairs.len());
        wall_contacts = wall_contacts.max(a.wall_contacts().len());
    }
    assert!(wall_contacts > 0 && fewer > 0, "the test must exercise wall contacts and skipped wall tests");
    let state = |w: &World<ThesisContact>| -> Vec<f64> {
        let p = &w.particles;
        p.position.iter().chain(&p.velocity).chain(&p.omega).flat_map(|v| [v.x, v.y, v.z]).collect()
    };
    assert!(state(&a) == state(&b), "testing every wall changed the result");
}

/// A law without tangential history (Hertz without friction) keeps no history: its arrays stay
/// empty through the rebuilds. Keeping and carrying one as a law with friction does must give
/// the same bits (the law never reads it): 64 grains at 1 m/s in a box of walls, 5,000 steps,
/// dozens of rebuilds.
#[test]
fn a_frictionless_law_carries_no_history_and_loses_nothing() {
    use sablier::contact::{HertzCoefficient, HertzFrictionless};
    let (mut p, walls) = sablier::testing::packed_box(64, 2);
    for v in p.velocity.iter_mut() {
        *v *= 10.0;
    }
    let law = HertzFrictionless { e: HertzCoefficient(1e8) };
    let mut a = World::new(p, walls, law, Vec3::zeros(), 1e-6, Integrator::VelocityVerlet, 1e-4).unwrap();
    let mut b = a.clone();
    b.neighbours.keep_history = true;
    for _ in 0..5_000 {
        a.step().unwrap();
        b.step().unwrap();
    }
    assert!(a.neighbours.builds > 10 && a.contact_count() > 0, "the test must exercise rebuilds and contacts");
    assert!(a.neighbours.pair_history.is_empty() && a.neighbours.wall_history.is_empty());
    assert_eq!(b.neighbours.pair_history.len(), b.neighbours.pairs.len());
    let bits = |w: &World<HertzFrictionless>| -> Vec<u64> {
        let p = &w.particles;
        p.position.iter().chain(&p.velocity).flat_map(|v| [v.x, v.y, v.z]).map(f64::to_bits).collect()
    };
    assert!(bits(&a) == bits(&b), "the history changed the result");
}

/// Keeping each pair's force for a grain-contact output (one thread) must not change the
/// result: the same additions happen in the same order, the forces are only also stored.
#[test]
fn keeping_the_pair_forces_changes_nothing() {
    use sablier::walls::WallShape;
    let mut p = random_packing(64, 1.2e-2, 0.1, 9);
    for x in p.position.iter_mut() {
        *x += Vec3::new(-0.02, -0.02, 0.04);
    }
    let walls = WallShape::hopper(60f64.to_radians(), 0.04, 0.2, 2.5e-3).to_vec();
    let mut a = World::new(p, walls, STIFF, Vec3::new(0.0, 0.0, -10.0), 1e-6, GEAR, 1e-3).unwrap();
    let mut b = a.clone();
    b.keep_pair_forces = true;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    pool.install(|| {
        a.run_steps(20_000).unwrap();
        b.run_steps(20_000).unwrap();
    });
    assert!(!b.grain_contacts().is_empty() && a.grain_contacts().is_empty(), "one keeps the forces, one not");
    let bits = |w: &World<ThesisContact>| -> Vec<u64> {
        let p = &w.particles;
        p.position.iter().chain(&p.velocity).chain(&p.omega).flat_map(|v| [v.x, v.y, v.z]).map(f64::to_bits).collect()
    };
    assert!(bits(&a) == bits(&b), "keeping the pair forces changed the result");
}

/// Removing grains (those that left through the orifice) must not disturb the others: a packing
/// with 16 isolated grains interleaved in its index order, run with and without removing them at
/// step 500. The isolated grains touch nothing, so the two runs must agree to rounding (the same
/// 1e-9 of the travel as above); a history keyed by the shifted indices instead of the ids would
/// hand the springs to the wrong pairs and change the tangential forces at O(1).
#[test]
fn removing_grains_keeps_the_history_of_the_others() {
    let dense = random_packing(64, 9.8e-3, 0.5, 11);
    let mut p = Particles::new(false);
    let mut isolated = Vec::new();
    for k in 0..dense.len() {
        p.push_sphere(dense.position[k], dense.velocity[k], dense.omega[k], dense.radius[k], 8000.0).unwrap();
        if k % 4 == 1 {
            let far = Vec3::new(1.0 + 0.1 * k as f64, 0.0, 0.0);
            isolated.push(p.push_sphere(far, Vec3::zeros(), Vec3::zeros(), 5e-3, 8000.0).unwrap());
        }
    }
    let mut a = World::new(p, Vec::new(), ThesisContact::THESIS, Vec3::zeros(), 1e-6, GEAR, 1e-3).unwrap();
    let mut b = a.clone();
    let start: Vec<Vec3> = a.particles.position.clone();
    for step in 0..3000 {
        a.step().unwrap();
        b.step().unwrap();
        if step == 500 {
            let remove: Vec<bool> = b.particles.id.iter().map(|&id| isolated.contains(&(id as usize))).collect();
            b.remove_grains(&remove);
        }
    }
    assert_eq!(b.particles.len(), 64);
    assert!(a.contact_count() > 0, "the test must exercise contacts");
    let travel = a.particles.position.iter().zip(&start).map(|(x, s)| (x - s).norm()).fold(0.0, f64::max);
    let worst = largest_difference_by_id(&a, &b);
    println!("after removal: largest position difference {worst:.3e} m of {travel:.3e} m travelled");
    assert!(worst < 1e-9 * travel, "{worst} vs {travel}");
}

proptest! {
    /// The pair kernels over four lanes give, lane by lane, the same bits as over one `f64` (so a
    /// contact's result does not depend on the group it falls in), and the one-contact `force`
    /// (walls, tests) gives those bits too (it is the same body on one lane), for the thesis law
    /// (every reading of its friction switch, spring rotation and spring reference) and the
    /// LIGGGHTS law, sticking and sliding, fresh and loaded springs.
    #[test]
    fn lane_kernels_match_one_lane_and_the_scalar_law(
        seeds in proptest::collection::vec((1e-9f64..1e-4, -2.0f64..2.0, vec3(1.0), vec3(2e-4), any::<bool>()), 4),
        r_eff in 1e-3f64..1e-2,
        m_eff in 1e-4f64..1e-1,
    ) {
        use sablier::contact::lanes::{F4, Lane, LaneGeometry, LaneHistory, V3};
        use sablier::contact::{ContactGeometry, ContactLaw, TangentialHistory};
        fn check<L: ContactLaw>(law: L, cases: &[(ContactGeometry, TangentialHistory)]) -> Result<(), TestCaseError> {
            let mut g4 = LaneGeometry::<F4> {
                normal: V3::zero(), overlap: F4::splat(0.0), overlap_rate: F4::splat(0.0),
                tangential_velocity: V3::zero(), contact_point_velocity: V3::zero(), r_eff: F4::splat(0.0),
                m_eff: F4::splat(0.0),
            };
            let mut h4 = LaneHistory::<F4>::new();
            for (k, (g, h)) in cases.iter().enumerate() {
                g4.normal.set(k, &g.normal);
                g4.overlap.set(k, g.overlap);
                g4.overlap_rate.set(k, g.overlap_rate);
                g4.tangential_velocity.set(k, &g.tangential_velocity);
                g4.contact_point_velocity.set(k, &g.contact_point_velocity);
                g4.r_eff.set(k, g.r_eff);
                g4.m_eff.set(k, g.m_eff);
                h4.spring.set(k, &h.spring);
                h4.sliding.0[k] = h.sliding;
            }
            let (fn4, ft4) = law.force_lanes(&g4, &mut h4, 1e-6);
            for (k, (g, h)) in cases.iter().enumerate() {
                let g1 = LaneGeometry::<f64> {
                    normal: V3::splat(&g.normal), overlap: g.overlap, overlap_rate: g.overlap_rate,
                    tangential_velocity: V3::splat(&g.tangential_velocity),
                    contact_point_velocity: V3::splat(&g.contact_point_velocity), r_eff: g.r_eff, m_eff: g.m_eff,
                };
                let mut h1 = LaneHistory::<f64> { spring: V3::splat(&h.spring), sliding: h.sliding };
                let (fn1, ft1) = law.force_lanes(&g1, &mut h1, 1e-6);
                prop_assert_eq!(fn1.to_bits(), fn4.get(k).to_bits());
                prop_assert_eq!(ft1.get(0), ft4.get(k));
                prop_assert_eq!(h1.spring.get(0), h4.spring.get(k));
                prop_assert_eq!(h1.sliding, h4.sliding.0[k]);
                let mut hs = *h;
                let f = law.force(g, &mut hs, 1e-6);
                prop_assert_eq!(f.normal.to_bits(), fn1.to_bits());
                prop_assert_eq!(f.tangential, ft1.get(0));
                prop_assert_eq!((hs.spring, hs.sliding), (h1.spring.get(0), h1.sliding));
            }
            Ok(())
        }
        let n = Vec3::new(0.3, -0.4, 0.866).normalize();
        let cases: Vec<(ContactGeometry, TangentialHistory)> = seeds
            .iter()
            .map(|&(overlap, rate, vt, spring, sliding)| {
                let g = ContactGeometry::pair(n, overlap, rate, vt - n * n.dot(&vt), r_eff, m_eff);
                (g, TangentialHistory::new(spring - n * n.dot(&spring), sliding))
            })
            .collect();
        check(ThesisContact::THESIS, &cases)?;
        check(STIFF, &cases)?;
        // Every reading of eq. 4.18's switch and of the spring's rotation.
        use sablier::contact::{SlipRule, SpringReference, SpringRotation};
        for slip in [SlipRule::Hysteresis, SlipRule::ResetToDynamic, SlipRule::CapAtStatic] {
            for rotation in [SpringRotation::KeepLength, SpringRotation::Project] {
                for reference in [SpringReference::Relative, SpringReference::ContactPoint] {
                    let tangential = CundallStrackLuding { slip, rotation, reference, ..STIFF.tangential };
                    check(ThesisContact { tangential, ..STIFF }, &cases)?;
                }
            }
        }
        check(LiggghtsHertzHistory::from_material(1.485e8, 0.1, 0.5, 0.6), &cases)?;
    }
}

/// A centre, in the x-z plane, whose sphere of radius `r` just touches the orifice edge: the
/// smallest overlap on a 0.25 mm grid 2.5 cm wide around the rim at (r_o, 0, z_o), then moved along
/// the contact normal to an overlap of 1e-6 m.
fn edge_touch(theta: f64, r_o: f64, z_o: f64, r: f64) -> Vec3 {
    let edge = WallShape::OrificeEdge { theta, orifice_radius: r_o, edge_radius: 2.5e-3 };
    let mut best: Option<(f64, Vec3, Vec3)> = None;
    for i in 0..=100 {
        for k in 0..=100 {
            let c = Vec3::new(r_o - 2.5 * r + 2.5e-4 * i as f64, 0.0, z_o - 2.5 * r + 2.5e-4 * k as f64);
            if let Some(w) = edge.contact(&c, r)
                && best.is_none_or(|b| w.overlap < b.0)
            {
                best = Some((w.overlap, c, w.normal));
            }
        }
    }
    let (overlap, c, n) = best.expect("a centre touching the orifice edge");
    c - n * (overlap - 1e-6)
}

/// A grazing wall impact never gains energy (issue 23): one sphere (R = 5 mm, 8000 kg/m³, a random
/// spin) meets every wall shape (plane, disc, cone, orifice edge, cylinder) at a grazing angle of
/// 0.5-20° and 0.05-2 m/s, under the thesis law (its spring at k_t = 100 and 1e5 N/m) and the
/// LIGGGHTS law (e = 0.9, μ = 0.5), velocity Verlet at 1e-6 s, no gravity. Its kinetic energy
/// (translation and rotation) after it leaves the wall must not exceed the energy before by more
/// than 1e-9 of it: both laws dissipate in the normal and the tangential direction, and the
/// integrator's own error on a Hertz impact resolved by over 100 steps is far below that (the
/// elastic gas above drifts by 1e-4 over 1e5 steps of many contacts).
#[test]
fn grazing_wall_impacts_never_gain_energy() {
    use rand::{Rng, SeedableRng};
    let theta = 60f64.to_radians();
    let (r_o, r) = (0.02, 5e-3);
    let z_o = r_o * theta.tan();
    // Each shape with a centre that just touches it from the grains' side.
    let shapes: [(WallShape, Vec3); 5] = [
        (WallShape::Plane { point: Vec3::zeros(), normal: Vec3::z() }, Vec3::new(0.01, 0.0, r)),
        (WallShape::Disc { z: 0.0, radius: 0.1 }, Vec3::new(0.03, 0.01, r)),
        (
            WallShape::Cone { theta, orifice_radius: r_o, top_radius: 0.2 },
            Vec3::new(0.08, 0.0, 0.08 * theta.tan()) + Vec3::new(-theta.sin(), 0.0, theta.cos()) * r,
        ),
        (WallShape::OrificeEdge { theta, orifice_radius: r_o, edge_radius: 2.5e-3 }, edge_touch(theta, r_o, z_o, r)),
        (WallShape::Cylinder { radius: 0.1, z_min: -1.0, z_max: 1.0 }, Vec3::new(0.1 - r, 0.0, 0.0)),
    ];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
    let (mut impacts, mut largest) = (0, 0.0f64);
    for case in 0..60 {
        let (shape, touch) = shapes[case % shapes.len()];
        // The contact normal at a centre a little inside the touching one (grain towards wall).
        let probe = shape
            .contact(&touch, r * 1.0005)
            .or_else(|| shape.contact(&touch, r * 1.05))
            .unwrap_or_else(|| panic!("{shape:?}: no contact at {touch:?}"));
        let n = probe.normal;
        let t = {
            let a = if n.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
            let t = a - n * a.dot(&n);
            t.normalize()
        };
        let t = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(n), rng.gen_range(0.0..6.3)) * t;
        let alpha = rng.gen_range(0.5f64..20.0).to_radians();
        let speed = rng.gen_range(0.05..2.0);
        let v = (t * alpha.cos() + n * alpha.sin()) * speed;
        let start = touch - v.normalize() * (3.0 * r);
        if shape.contact(&start, r).is_some() {
            continue;
        }
        let spin =
            Vec3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)) * (speed / r);
        let run = |law_kind: usize| -> (f64, f64, bool) {
            let mut p = Particles::new(false);
            p.push_sphere(start, v, spin, r, 8000.0).unwrap();
            let walls = vec![Wall::new("wall", shape)];
            let steps = ((6.0 * r / speed) / 1e-6) as u64 + 20_000;
            macro_rules! go {
                ($law:expr) => {{
                    let mut w = World::new(p, walls, $law, Vec3::zeros(), 1e-6, Integrator::VelocityVerlet, 1e-3)
                        .unwrap()
                        .with_wall_law($law);
                    let e0 = w.particles.kinetic_energy();
                    let mut touched = false;
                    for _ in 0..steps / 100 {
                        w.run_steps(100).unwrap();
                        let inside = shape.contact(&w.particles.position[0], r).is_some();
                        touched |= inside;
                        if touched && !inside {
                            break;
                        }
                    }
                    (e0, w.particles.kinetic_energy(), touched)
                }};
            }
            match law_kind {
                0 => go!(ThesisContact::THESIS),
                1 => go!(STIFF),
                _ => go!(LiggghtsHertzHistory::from_material(5e6, 0.45, 0.9, 0.5)),
            }
        };
        for law in 0..3 {
            let (e0, e1, touched) = run(law);
            if touched {
                impacts += 1;
                largest = largest.max(e1 / e0);
                assert!(
                    e1 <= e0 * (1.0 + 1e-9),
                    "{shape:?}, law {law}: energy {e0:.6e} → {e1:.6e} J (α = {:.2}°, {speed:.3} m/s)",
                    alpha.to_degrees()
                );
            }
        }
    }
    println!("grazing impacts: {impacts}, largest energy ratio after/before {largest:.6}");
    assert!(impacts >= 100, "only {impacts} impacts touched their wall");
}
