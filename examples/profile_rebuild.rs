//! Time the neighbour rebuild (with the sort of the grains by cell) of a run checkpoint's world
//! on one and more threads: `cargo build --release --example profile_rebuild` then
//! `target/release/examples/profile_rebuild RUN/checkpoint.bin [rebuilds] [threads...]`.
//! Rounds of `rebuilds` rebuilds (default 20) on each thread count in turn (default 1 and 2),
//! seven rounds; prints the median time per rebuild (ms) of each thread count and their ratio.
//! Every rebuild after the first finds the grains sorted already: the same work (the permutation
//! is then the identity, which costs the same gathers), the state in the caches as much as it fits.

use sablier::contact::ThesisContact;
use sablier::io::checkpoint;

fn main() -> Result<(), sablier::Error> {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("usage: profile_rebuild CHECKPOINT [rebuilds] [threads...]");
    let rebuilds: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(20);
    let mut threads: Vec<usize> = args.filter_map(|a| a.parse().ok()).collect();
    if threads.is_empty() {
        threads = vec![1, 2];
    }
    let mut run = checkpoint::read::<ThesisContact>(std::path::Path::new(&path))?;
    let w = &mut run.world;
    let pools: Vec<rayon::ThreadPool> = threads
        .iter()
        .map(|&t| rayon::ThreadPoolBuilder::new().num_threads(t).build().expect("a thread pool"))
        .collect();
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); threads.len()];
    for _round in 0..7 {
        for (k, pool) in pools.iter().enumerate() {
            pool.install(|| {
                w.neighbours.rebuild_sorted(&mut w.particles, &w.walls);
                let start = std::time::Instant::now();
                for _ in 0..rebuilds {
                    w.neighbours.rebuild_sorted(&mut w.particles, &w.walls);
                }
                times[k].push(start.elapsed().as_secs_f64() / rebuilds as f64);
            });
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let base = median(&mut times[0]);
    println!(
        "{} grains, {} pairs, {rebuilds} rebuilds x 7 rounds, median per rebuild:",
        w.particles.len(),
        w.neighbours.pairs.len()
    );
    for (k, &t) in threads.iter().enumerate() {
        let m = median(&mut times[k]);
        println!("{t} threads: {:.3} ms ({:.2}x {} threads)", 1e3 * m, base / m, threads[0]);
    }
    Ok(())
}
