//! The sablier half of `sablier bench liggghts` alone, for a profiler:
//! `cargo run --release --example profile_box -- 20000 2000 [threads]` then e.g.
//! `perf record -g target/release/examples/profile_box 20000 2000`.
//! The packed box of `sablier::testing::packed_box`, the LIGGGHTS `hertz tangential history` law,
//! velocity Verlet, dt = 1e-5 s, one thread unless told; prints grain-steps per second.

use sablier::contact::LiggghtsHertzHistory;
use sablier::integrate::Integrator;
use sablier::{Vec3, World};

fn main() -> Result<(), sablier::Error> {
    let mut args = std::env::args().skip(1);
    let grains: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(20_000);
    let steps: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(2_000);
    let threads: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(1);
    let (p, walls) = sablier::testing::packed_box(grains, 1);
    let law = LiggghtsHertzHistory::from_material(1.485e8, 0.1, 0.5, 0.6);
    let mut w = World::new(p, walls, law, Vec3::zeros(), 1e-5, Integrator::VelocityVerlet, 1e-3)?;
    w.sort_grains = true;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a thread pool");
    pool.install(|| -> Result<(), sablier::Error> {
        w.step()?;
        let start = std::time::Instant::now();
        w.run_steps(steps)?;
        let t = start.elapsed().as_secs_f64();
        println!(
            "{grains} grains, {steps} steps: {:.3e} grain-steps/s, {} neighbour builds",
            grains as f64 * steps as f64 / t,
            w.neighbours.builds
        );
        Ok(())
    })
}
