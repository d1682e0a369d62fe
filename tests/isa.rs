//! The AVX2 copies of the contact sweeps give the same bits as the SSE2 baseline (its own test
//! binary: the switch is process-wide). Both perform the same IEEE operations in the same order;
//! this test fails if a change brings in anything that differs between the two instruction sets
//! (a fused multiply-add, a different library routine). On a processor without AVX2 both runs
//! take the baseline and the test passes trivially; it says so.

use sablier::contact::{LiggghtsHertzHistory, ThesisContact};
use sablier::integrate::Integrator;
use sablier::{Vec3, World};

/// Final positions, velocities and angular velocities of `steps` steps of `dt` (s) of the packed
/// box of 2,000 grains (walls, friction, sliding and sticking contacts) with the law `law`, on
/// `threads`.
fn bits<L: sablier::contact::ContactLaw>(
    law: L,
    integrator: Integrator,
    dt: f64,
    threads: usize,
    steps: u64,
) -> Vec<u64> {
    let (p, walls) = sablier::testing::packed_box(2_000, 3);
    let mut w = World::new(p, walls, law, Vec3::new(0.0, 0.0, -10.0), dt, integrator, 1e-3).unwrap();
    w.sort_grains = true;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| w.step()).unwrap();
    assert!(w.contact_count() > 5_000, "the test must exercise contacts: {}", w.contact_count());
    pool.install(|| w.run_steps(steps)).unwrap();
    // The packing starts with about 0.04 J of kinetic energy (speeds up to 0.1 m/s) and little
    // stored in its 0-10 µm overlaps; a time step past the stability limit makes it grow by orders
    // of magnitude while staying finite (4e10 J for the thesis law at 1e-5 s): compare sound states.
    let ke = w.particles.kinetic_energy();
    assert!(ke < 1.0, "the run must stay within its stability limit: kinetic energy {ke:.3e} J");
    let p = &w.particles;
    p.position.iter().chain(&p.velocity).chain(&p.omega).flat_map(|v| [v.x, v.y, v.z]).map(f64::to_bits).collect()
}

#[test]
fn avx2_copies_give_the_baseline_bits() {
    if !sablier::world::uses_avx2() {
        eprintln!("no AVX2 on this processor: both runs take the baseline");
    }
    for threads in [1, 2] {
        let liggghts = LiggghtsHertzHistory::from_material(1.485e8, 0.1, 0.5, 0.6);
        sablier::world::set_avx2(true);
        let a = bits(liggghts, Integrator::VelocityVerlet, 1e-5, threads, 300);
        let b = bits(ThesisContact::THESIS, Integrator::default(), 2e-6, threads, 300);
        sablier::world::set_avx2(false);
        let a0 = bits(liggghts, Integrator::VelocityVerlet, 1e-5, threads, 300);
        let b0 = bits(ThesisContact::THESIS, Integrator::default(), 2e-6, threads, 300);
        sablier::world::set_avx2(true);
        let differ = |x: &[u64], y: &[u64]| x.iter().zip(y).filter(|(p, q)| p != q).count();
        assert!(a == a0, "LIGGGHTS law, {threads} threads: {} of {} values differ", differ(&a, &a0), a.len());
        assert!(b == b0, "thesis law, {threads} threads: {} of {} values differ", differ(&b, &b0), b.len());
    }
}
