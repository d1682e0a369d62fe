//! Work sharing with thread affinity: the per-grain passes and the slabs of a step handed to the
//! same thread step after step, so that each thread finds in its own cache the grains it wrote in
//! the pass before, with stealing so that a thread slowed down (by the machine or a heavy task)
//! does not hold the others up.
//!
//! Which thread runs a task changes no result: the tasks of one call touch disjoint data and each
//! does the same work wherever it runs, so the bits do not depend on the number of threads or on
//! who stole what.

use std::sync::atomic::{AtomicU64, Ordering};

/// Run `task(acc, k)` once for every task `k` in `0..bounds[T]`, where `T = bounds.len() - 1` is
/// the number of threads of the current rayon pool: thread `t` first runs its home tasks
/// `bounds[t]..bounds[t + 1]` in order, then takes what is left of the others' ranges from their
/// ends. Each thread folds its tasks into its own accumulator, started from `init()`; the
/// accumulators come back in thread order. With one thread (or when `bounds` does not match the
/// pool) the tasks run in order on the caller.
pub(crate) fn affine<R: Send>(
    bounds: &[usize],
    init: impl Fn() -> R + Sync,
    task: impl Fn(&mut R, usize) + Sync,
) -> Vec<R> {
    let t = bounds.len().saturating_sub(1);
    let total = bounds.last().copied().unwrap_or(0);
    if t < 2 || t != rayon::current_num_threads() || total < 2 {
        let mut acc = init();
        for k in 0..total {
            task(&mut acc, k);
        }
        return vec![acc];
    }
    debug_assert!(bounds.windows(2).all(|w| w[0] <= w[1]) && total < u32::MAX as usize);
    let ranges: Vec<AtomicU64> = bounds.windows(2).map(|w| AtomicU64::new(pack(w[0], w[1]))).collect();
    rayon::broadcast(|ctx| {
        let me = ctx.index();
        let mut acc = init();
        while let Some(k) = take(&ranges[me], true) {
            task(&mut acc, k);
        }
        for d in 1..t {
            let victim = &ranges[(me + d) % t];
            while let Some(k) = take(victim, false) {
                task(&mut acc, k);
            }
        }
        acc
    })
}

/// Home ranges for `t` threads over tasks of the given `weights`: contiguous, each about `1/t` of
/// the total weight (a task goes to the range its first half of weight falls in). `t + 1`
/// boundaries into `bounds` (cleared first).
pub(crate) fn balanced(weights: impl Iterator<Item = usize> + Clone, t: usize, bounds: &mut Vec<usize>) {
    bounds.clear();
    bounds.push(0);
    let total: usize = weights.clone().sum();
    let t = t.max(1);
    let (mut sum, mut k) = (0usize, 0usize);
    for w in weights {
        // Task k starts at `sum`; it belongs to range r with r total / t <= sum + w / 2.
        while bounds.len() < t && (sum + w / 2) * t >= bounds.len() * total && total > 0 {
            bounds.push(k);
        }
        sum += w;
        k += 1;
    }
    while bounds.len() <= t {
        bounds.push(k);
    }
}

/// Home ranges for `t` threads over `n` tasks of equal weight.
pub(crate) fn even(n: usize, t: usize, bounds: &mut Vec<usize>) {
    let t = t.max(1);
    bounds.clear();
    bounds.extend((0..=t).map(|r| r * n / t));
}

fn pack(front: usize, back: usize) -> u64 {
    ((front as u64) << 32) | back as u64
}

/// Take a task from the front (the owner) or the back (a thief) of a range, if any is left.
fn take(range: &AtomicU64, front: bool) -> Option<usize> {
    let mut cur = range.load(Ordering::Relaxed);
    loop {
        let (f, b) = (cur >> 32, cur & 0xffff_ffff);
        if f >= b {
            return None;
        }
        let (next, k) = if front { ((f + 1) << 32 | b, f) } else { (f << 32 | (b - 1), b - 1) };
        match range.compare_exchange_weak(cur, next, Ordering::Relaxed, Ordering::Relaxed) {
            Ok(_) => return Some(k as usize),
            Err(now) => cur = now,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn every_task_runs_once_on_any_number_of_threads() {
        for threads in 1..=4 {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut bounds = Vec::new();
                even(1000, threads, &mut bounds);
                let seen = Mutex::new(vec![0u32; 1000]);
                let sums = affine(
                    &bounds,
                    || 0usize,
                    |acc, k| {
                        *acc += k;
                        seen.lock().unwrap()[k] += 1;
                    },
                );
                assert!(seen.into_inner().unwrap().iter().all(|&c| c == 1));
                assert_eq!(sums.iter().sum::<usize>(), 999 * 1000 / 2);
            });
        }
    }

    #[test]
    fn balanced_ranges_split_the_weight() {
        let mut b = Vec::new();
        balanced([1, 1, 1, 1, 1, 1].into_iter(), 2, &mut b);
        assert_eq!(b, [0, 3, 6]);
        balanced([10, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1].into_iter(), 2, &mut b);
        assert_eq!(b, [0, 1, 11]);
        balanced([5, 5, 5, 5].into_iter(), 3, &mut b);
        assert_eq!(b.len(), 4);
        assert_eq!((b[0], b[3]), (0, 4));
        balanced(std::iter::empty(), 2, &mut b);
        assert_eq!(b, [0, 0, 0]);
    }
}
