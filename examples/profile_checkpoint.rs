//! Step the world of a run checkpoint (thesis law) for a profiler:
//! `cargo build --release --example profile_checkpoint` then e.g.
//! `perf record -g target/release/examples/profile_checkpoint RUN/checkpoint.bin 2000 2`.
//! Arguments: the checkpoint, steps (default 1000), threads (default 1), and a neighbour skin (m)
//! to use instead of the run's; prints grain-steps per second. The world alone is stepped: no
//! removal, reinsertion or output.

use sablier::contact::ThesisContact;
use sablier::io::checkpoint;

fn main() -> Result<(), sablier::Error> {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("usage: profile_checkpoint CHECKPOINT [steps] [threads]");
    let steps: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(1_000);
    let threads: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(1);
    let skin: Option<f64> = args.next().and_then(|a| a.parse().ok());
    let mut run = checkpoint::read::<ThesisContact>(std::path::Path::new(&path))?;
    let w = &mut run.world;
    if let Some(skin) = skin {
        w.neighbours.skin = skin;
        w.neighbours.stale = true;
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a thread pool");
    pool.install(|| -> Result<(), sablier::Error> {
        w.step()?;
        let builds = w.neighbours.builds;
        let start = std::time::Instant::now();
        w.run_steps(steps)?;
        let t = start.elapsed().as_secs_f64();
        let n = w.particles.len();
        println!(
            "{n} grains, {steps} steps: {:.3e} grain-steps/s, {} neighbour builds",
            n as f64 * steps as f64 / t,
            w.neighbours.builds - builds
        );
        Ok(())
    })
}
