//! Bitwise determinism: the same scene and seed give the same bits on 1, 2 and 3 threads, for
//! spheres and for clumps
//! (contacts are computed into their own slots and summed per grain in a fixed order; the fill
//! and the reinsertion draw from the scene's seeded generator, serially).

use sablier::contact::ThesisContact;
use sablier::run::Run;
use sablier::scene::{Discharge, Fill, FillMethod, Geometry, Grains, Output, Scene, Shape};

/// The final positions, velocities and angular velocities, and what the run recorded (energy rows,
/// outflow bins, grains reinserted, snapshot entries), of the small discharge below on `threads`,
/// stepped `chunk` steps at most per call ([`Run::steps`]; 1: [`Run::step`]).
fn final_state(threads: usize, shape: Shape, chunk: u64) -> (Vec<u64>, String) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        // 300 grains, random fill, opened at 4 ms, 80 ms of discharge with reinsertion every 10 ms.
        let scene = Scene {
            grains: Grains { count: 300, shape, ..Grains::default() },
            geometry: Geometry { orifice_diameter: 0.06, ..Geometry::default() },
            fill: Fill {
                method: FillMethod::Random,
                settle_min_time: 0.004,
                settle_max_time: 0.004,
                ..Fill::default()
            },
            // Outflow bins of 0.2 ms, two observations each: a missed observation moves counts.
            discharge: Discharge { duration: 0.08, reinsert_interval: 0.01, rate_bin: 2e-4, ..Discharge::default() },
            output: Output {
                snapshot_interval: 0.01,
                vtk_interval: 0.0,
                checkpoint_interval: 0.0,
                energy_interval: 0.003,
                ..Output::default()
            },
            ..Scene::default()
        };
        let dt = scene.time_step().unwrap();
        let mut run = Run::<ThesisContact>::new(scene, dt).unwrap();
        while !run.finished() {
            if chunk == 1 { run.step() } else { run.steps(chunk) }.unwrap();
        }
        assert!(run.world.contact_count() > 0, "the test must exercise contacts");
        assert!(run.reinserted > 0, "the test must exercise the reinsertion");
        let p = &run.world.particles;
        let bits = (0..p.len())
            .flat_map(|i| {
                let (x, v, w) = (p.position[i], p.velocity[i], p.omega[i]);
                [x.x, x.y, x.z, v.x, v.y, v.z, w.x, w.y, w.z].map(f64::to_bits)
            })
            .collect();
        let outflow = run.outflow.as_ref().map(|o| (o.grains.clone(), o.mass.clone()));
        let record = format!("{:?} {outflow:?} {} {:?}", run.energy, run.reinserted, run.snapshots);
        (bits, record)
    })
}

/// One thread takes the single-pass path of the force evaluation, two and three the two-pass
/// parallel one (split into leaves of 256 grains, so 300 grains make two leaves, the dimers' 600
/// members four).
#[test]
fn same_bits_on_one_and_two_threads() {
    let one = final_state(1, Shape::Sphere, 1);
    assert_eq!(one, final_state(2, Shape::Sphere, 1));
    assert_eq!(one, final_state(3, Shape::Sphere, 1));
}

/// The same for clumps: members placed from their bodies in parallel, member contacts, the sums
/// into the bodies per body in member order.
#[test]
fn clumps_give_the_same_bits_on_one_and_two_threads() {
    let one = final_state(1, Shape::Dimer, 1);
    assert_eq!(one, final_state(2, Shape::Dimer, 1));
    assert_eq!(one, final_state(3, Shape::Dimer, 1));
}

/// A run stepped as far as its next bookkeeping per call (`Run::steps`, as `sablier run` does)
/// measures, reinserts and records exactly what a run stepped one step per call does: the same
/// bits and the same records, on 1 and 2 threads. Fails if a chunk skips over a step that has
/// bookkeeping (an energy row, an outflow observation, a reinsertion, a snapshot, the opening, the
/// end).
#[test]
fn runs_stepped_to_their_next_bookkeeping_match_single_steps() {
    let one = final_state(1, Shape::Sphere, 1);
    assert_eq!(one, final_state(1, Shape::Sphere, u64::MAX));
    assert_eq!(one, final_state(2, Shape::Sphere, 7));
}

/// The force evaluation runs in slabs of at least 1,024 grains (even slabs in parallel, then odd
/// ones): the scenes above fit in one slab. A packed box of 6,000 grains (FCC, all in contact,
/// walls, friction) has several slabs per colour, so 2 and 3 threads really run slabs at once, and 8
/// threads have fewer slabs than threads per colour (some home ranges empty, every slab a task
/// another thread may take), as on a many-core machine.
#[test]
fn several_slabs_give_the_same_bits_on_one_to_eight_threads() {
    use sablier::contact::ThesisContact;
    use sablier::integrate::Integrator;
    use sablier::{Vec3, World};
    let run = |threads: usize| -> (Vec<u64>, usize) {
        let (p, walls) = sablier::testing::packed_box(6_000, 5);
        let mut w =
            World::new(p, walls, ThesisContact::THESIS, Vec3::new(0.0, 0.0, -10.0), 1e-6, Integrator::default(), 1e-3)
                .unwrap();
        w.sort_grains = true;
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| w.run_steps(200)).unwrap();
        let p = &w.particles;
        let bits = p.position.iter().chain(&p.velocity).chain(&p.omega).flat_map(|v| [v.x, v.y, v.z]).map(f64::to_bits);
        (bits.collect(), w.neighbours.slabs.len() - 1)
    };
    let (one, slabs) = run(1);
    assert!(slabs >= 4, "the test needs two slabs per colour at least: {slabs}");
    assert!(one == run(2).0, "2 threads differ from 1");
    assert!(one == run(3).0, "3 threads differ from 1");
    assert!(slabs < 16, "8 threads should outnumber the slabs of a colour: {slabs} slabs");
    assert!(one == run(8).0, "8 threads differ from 1");
}

/// `run_steps` does the first half of each next step on a slab's grains right after their second
/// half; as many calls to `step` do every first half in a pass of its own. The same per-grain
/// operations in the same order, so the same bits: checked on the packed box with a thin skin
/// (neighbour rebuilds with re-sorting inside the run, about ten slabs), for both integrators and
/// both laws, on 1 and 2 threads; and a run whose state stops being finite stops with the same
/// error either way.
#[test]
fn run_steps_gives_the_bits_of_single_steps() {
    use sablier::contact::{ContactLaw, LiggghtsHertzHistory, ThesisContact};
    use sablier::integrate::Integrator;
    use sablier::{Vec3, World};
    fn world<L: ContactLaw>(law: L, integrator: Integrator) -> World<L> {
        // 2 µs: within the stability limit of both laws on this packing (10 µs is not, for the
        // thesis law). A skin of 20 µm: a rebuild every ~40 steps at these speeds.
        let (p, walls) = sablier::testing::packed_box(3_000, 11);
        let mut w = World::new(p, walls, law, Vec3::new(0.0, 0.0, -10.0), 2e-6, integrator, 2e-5).unwrap();
        w.sort_grains = true;
        w
    }
    fn bits<L: ContactLaw>(w: &World<L>) -> Vec<u64> {
        let p = &w.particles;
        p.position.iter().chain(&p.velocity).chain(&p.omega).flat_map(|v| [v.x, v.y, v.z]).map(f64::to_bits).collect()
    }
    fn compare<L: ContactLaw>(law: L, integrator: Integrator, threads: usize) {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let steps = 400;
        let mut fused = world(law, integrator);
        let mut single = world(law, integrator);
        pool.install(|| {
            fused.run_steps(steps).unwrap();
            for _ in 0..steps {
                single.step().unwrap();
            }
        });
        let what = format!("{integrator:?}, {threads} threads");
        assert!(fused.neighbours.builds >= 4, "{what}: the run must rebuild: {} builds", fused.neighbours.builds);
        assert!(fused.neighbours.slabs.len() > 5, "{what}: several slabs needed");
        assert!(fused.contact_count() > 1_000, "{what}: the run must exercise contacts: {}", fused.contact_count());
        assert_eq!(fused.neighbours.builds, single.neighbours.builds, "{what}: builds");
        assert!(bits(&fused) == bits(&single), "{what}: run_steps differs from single steps");
        // A grain whose mass is made zero has a non-finite acceleration at the next second half
        // (with `run_steps`, in a step that goes on to the next one's first half): the same error.
        let (a, b) = pool.install(|| {
            fused.particles.mass[1_500] = 0.0;
            single.particles.mass[1_500] = 0.0;
            let a = fused.run_steps(steps).expect_err("diverges").to_string();
            let b = (0..steps).try_for_each(|_| single.step()).expect_err("diverges").to_string();
            (a, b)
        });
        assert!(a.contains(&format!("step {}", steps + 1)), "{what}: {a}");
        assert_eq!(a, b, "{what}: the error");
    }
    let liggghts = LiggghtsHertzHistory::from_material(1.485e8, 0.1, 0.5, 0.6);
    for threads in [1, 2] {
        compare(ThesisContact::THESIS, Integrator::default(), threads);
        compare(ThesisContact::THESIS, Integrator::VelocityVerlet, threads);
        compare(liggghts, Integrator::VelocityVerlet, threads);
    }
}

/// Hertz-Mindlin with two materials (grains and walls, so the wall law differs from the pair law):
/// the same bits on 1, 2 and 3 threads over 400 steps of the packed box, rebuilds and re-sorting
/// included.
#[test]
fn hertz_mindlin_with_materials_gives_the_same_bits_on_any_thread_count() {
    use sablier::contact::{HertzMindlinKeys, LawKeys};
    use sablier::integrate::Integrator;
    use sablier::{Vec3, World};
    let keys = HertzMindlinKeys { wall_young: Some(2e9), wall_restitution: Some(0.8), ..HertzMindlinKeys::default() };
    let (law, wall_law) = keys.laws();
    assert_ne!(law, wall_law);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let (p, walls) = sablier::testing::packed_box(3_000, 11);
        let mut w = World::new(p, walls, law, Vec3::new(0.0, 0.0, -10.0), 2e-6, Integrator::VelocityVerlet, 2e-5)
            .unwrap()
            .with_wall_law(wall_law);
        w.sort_grains = true;
        pool.install(|| w.run_steps(400)).unwrap();
        assert!(w.neighbours.builds >= 4 && w.contact_count() > 1_000, "{threads} threads: rebuilds and contacts");
        let p = &w.particles;
        p.position
            .iter()
            .chain(&p.velocity)
            .chain(&p.omega)
            .flat_map(|v| [v.x, v.y, v.z])
            .map(f64::to_bits)
            .collect::<Vec<_>>()
    };
    let one = run(1);
    assert!(one == run(2) && one == run(3), "thread counts differ");
}
