//! `sablier bench threads` and `sizes`: grain-steps per second against the thread count (with
//! the bits of one thread checked) and against the number of grains.

use super::*;

/// One row of the threads table.
#[derive(Clone, Debug, PartialEq)]
pub struct ThreadsRow {
    /// Threads.
    pub threads: usize,
    /// Grain-steps per second.
    pub grain_steps_per_s: f64,
    /// Speed-up over one thread.
    pub speedup: f64,
    /// Parallel efficiency, speed-up over threads.
    pub efficiency: f64,
    /// Grain-steps per second of as many independent one-thread copies of the world, stepped at
    /// once (their sum): what the machine gives work that shares nothing, the ceiling of any
    /// scheme's speed-up (`None` for one thread).
    pub independent: Option<f64>,
    /// Final positions bitwise equal to the one-thread run's.
    pub identical: bool,
}

/// Throughput with 1, 2, ... `max_threads` threads on a packed box of `grains` (thesis law,
/// Gear-5): see [`threads_on`].
pub fn threads(grains: usize, steps: u64, rounds: usize, max_threads: usize) -> Result<Vec<ThreadsRow>, Error> {
    threads_on(&packed_world(grains)?, steps, rounds, max_threads)
}

/// Throughput with 1, 2, ... `max_threads` threads from the state `base`: `rounds` rounds of
/// `steps` steps per thread count, the counts alternating round by round so that a slow spell of
/// the machine falls on all of them; each count's rate is that of its median round (a round that a
/// neighbour's burst slowed does not move it). And whether every count ends with the same bits.
///
/// For each count `t > 1` the same rounds also step `t` independent copies of the world at once,
/// one thread each: on a machine whose cores share caches, memory or a host's time, their summed
/// rate is below `t` times the one-thread rate, and that shortfall is the machine's, not the
/// scheme's ([`ThreadsRow::independent`]).
pub fn threads_on<L: ContactLaw>(
    base: &World<L>,
    steps: u64,
    rounds: usize,
    max_threads: usize,
) -> Result<Vec<ThreadsRow>, Error> {
    let counts: Vec<usize> = (1..=max_threads.max(1)).collect();
    let pools: Vec<rayon::ThreadPool> = counts.iter().map(|&t| pool(t)).collect::<Result<_, _>>()?;
    let mut worlds: Vec<World<L>> = counts.iter().map(|_| base.clone()).collect();
    let singles: Vec<rayon::ThreadPool> = (0..max_threads.max(1)).map(|_| pool(1)).collect::<Result<_, _>>()?;
    let mut copies: Vec<World<L>> = singles.iter().map(|_| base.clone()).collect();
    let mut times = vec![Vec::new(); counts.len()];
    let mut together = vec![Vec::new(); counts.len()];
    let work = steps as f64 * base.particles.len() as f64;
    for _ in 0..rounds.max(1) {
        for (k, pool) in pools.iter().enumerate() {
            let w = &mut worlds[k];
            let start = Instant::now();
            pool.install(|| w.run_steps(steps))?;
            times[k].push(start.elapsed().as_secs_f64());
            let t = counts[k];
            if t > 1 {
                let rates = std::thread::scope(|scope| {
                    let runs: Vec<_> = copies[..t]
                        .iter_mut()
                        .zip(&singles)
                        .map(|(c, single)| {
                            scope.spawn(move || -> Result<f64, Error> {
                                let start = Instant::now();
                                single.install(|| c.run_steps(steps))?;
                                Ok(work / start.elapsed().as_secs_f64())
                            })
                        })
                        .collect();
                    runs.into_iter().map(|r| r.join().expect("a copy's thread ends")).collect::<Result<Vec<_>, _>>()
                })?;
                together[k].push(rates.iter().sum::<f64>());
            }
        }
    }
    let median = |t: &mut Vec<f64>| {
        t.sort_by(f64::total_cmp);
        t[t.len() / 2]
    };
    let time: Vec<f64> = times.iter_mut().map(median).collect();
    let reference = worlds[0].particles.clone();
    let same = |w: &World<L>| {
        w.particles.id == reference.id
            && w.particles
                .position
                .iter()
                .zip(&reference.position)
                .all(|(a, b)| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()))
    };
    Ok(counts
        .iter()
        .enumerate()
        .map(|(k, &t)| ThreadsRow {
            threads: t,
            grain_steps_per_s: work / time[k],
            speedup: time[0] / time[k],
            efficiency: time[0] / time[k] / t as f64,
            independent: (!together[k].is_empty()).then(|| median(&mut together[k].clone())),
            identical: same(&worlds[k]),
        })
        .collect())
}

/// One row of the sizes table.
#[derive(Clone, Debug, PartialEq)]
pub struct SizeRow {
    /// Grains.
    pub grains: usize,
    /// Grain-steps per second.
    pub grain_steps_per_s: f64,
    /// Heap bytes per grain.
    pub bytes_per_grain: f64,
    /// Contacts per grain.
    pub contacts_per_grain: f64,
}

/// Throughput and memory per grain on packed boxes of each size in `sizes`, about `grain_steps`
/// grain-steps each, on the current thread pool.
pub fn sizes(sizes: &[usize], grain_steps: f64) -> Result<Vec<SizeRow>, Error> {
    sizes
        .iter()
        .map(|&n| {
            let mut w = packed_world(n)?;
            let steps = ((grain_steps / n as f64).ceil() as u64).max(5);
            let start = Instant::now();
            w.run_steps(steps)?;
            let t = start.elapsed().as_secs_f64();
            Ok(SizeRow {
                grains: n,
                grain_steps_per_s: steps as f64 * n as f64 / t,
                bytes_per_grain: w.heap_bytes() as f64 / n as f64,
                contacts_per_grain: w.contact_count() as f64 / n as f64,
            })
        })
        .collect()
}
