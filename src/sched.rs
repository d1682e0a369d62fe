//! Work sharing with thread affinity: the per-grain passes and the slabs of a step handed to the
//! same thread step after step, so that each thread finds in its own cache the grains it wrote in
//! the pass before, with stealing so that a thread slowed down (by the machine or a heavy task)
//! does not hold the others up.
//!
//! Which thread runs a task changes no result: the tasks of one call touch disjoint data and each
//! does the same work wherever it runs, so the bits do not depend on the number of threads or on
//! who stole what.

use std::sync::atomic::{AtomicU8, AtomicU64, AtomicUsize, Ordering};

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

/// A finishing task of [`slabs`]: folds slab `k`'s grains into the thread's accumulator.
pub(crate) type Finish<'a, R> = &'a (dyn Fn(&mut R, usize) + Sync);

/// The slab tasks `S_0 .. S_{m-1}` of a force evaluation and, with `finish`, the tasks `F_k` that
/// run on the grains of slab `k` once their forces are complete, on every thread of the current
/// pool, without a barrier between them: an odd `S_k` runs after `S_{k-1}` and `S_{k+1}` (the even
/// slabs whose grain windows overlap its own), `F_k` after `S_{k-1}` and `S_k` (the only slabs
/// that add into slab `k`'s grains). Thread `t` owns the slabs `bounds[t]..bounds[t + 1]` and runs
/// their tasks first, as a wavefront (`S_k`, then `F_{k-1}`, as they become ready), then takes ready
/// tasks of the others, from their far end. `finish` folds into one accumulator per thread,
/// returned in thread order. The order of the additions into each grain is the one the dependencies
/// fix, whichever thread runs what and whenever: the same bits as running the tasks one after the
/// other (which is what one thread does).
pub(crate) fn slabs<R: Send>(
    bounds: &[usize],
    slab: impl Fn(usize) + Sync,
    finish: Option<Finish<R>>,
    init: impl Fn() -> R + Sync,
) -> Vec<R> {
    let m = bounds.last().copied().unwrap_or(0);
    let t = bounds.len().saturating_sub(1);
    if t < 2 || t != rayon::current_num_threads() || m < 2 {
        // A wavefront, an order the dependencies allow that keeps each slab's grains in cache
        // from its first task to its last: for each even k, S_k, then S_{k-1} (both its
        // neighbours done), then F_{k-1} and F_k (S_{k-2}, S_{k-1} and S_k done); the last odd
        // slab and its finishing at the end. (All even slabs, then all odd ones, then every
        // finishing, read the whole state three times.)
        let mut acc = init();
        let mut finished = 0;
        let mut finish_to = |acc: &mut R, end: usize| {
            if let Some(f) = finish {
                (finished..end).for_each(|k| f(acc, k));
            }
            finished = end;
        };
        for k in (0..m).step_by(2) {
            slab(k);
            if k > 0 {
                slab(k - 1);
            }
            finish_to(&mut acc, k + 1);
        }
        if m.is_multiple_of(2) && m > 0 {
            slab(m - 1);
        }
        finish_to(&mut acc, m);
        return vec![acc];
    }
    // Task 2k is S_k, 2k + 1 is F_k. State: FREE, TAKEN (running), DONE.
    const FREE: u8 = 0;
    const TAKEN: u8 = 1;
    const DONE: u8 = 2;
    let state: Vec<AtomicU8> =
        (0..2 * m).map(|x| AtomicU8::new(if x % 2 == 1 && finish.is_none() { DONE } else { FREE })).collect();
    let left = AtomicUsize::new(if finish.is_some() { 2 * m } else { m });
    let done = |x: usize| state[x].load(Ordering::Acquire) == DONE;
    let ready = |x: usize| {
        let k = x / 2;
        if x.is_multiple_of(2) {
            k.is_multiple_of(2) || (done(2 * (k - 1)) && (k + 1 >= m || done(2 * (k + 1))))
        } else {
            done(2 * k) && (k == 0 || done(2 * (k - 1)))
        }
    };
    // A thread's own tasks in the order it prefers them: S_lo, S_lo+1, F_lo, S_lo+2, F_lo+1, ...
    let lists: Vec<Vec<usize>> = (0..t)
        .map(|r| {
            let (lo, hi) = (bounds[r], bounds[r + 1]);
            (lo..hi)
                .flat_map(|k| {
                    let f = (k > lo).then(|| 2 * (k - 1) + 1);
                    std::iter::once(2 * k).chain(f).chain((k + 1 == hi).then(|| 2 * k + 1))
                })
                .collect()
        })
        .collect();
    rayon::broadcast(|ctx| {
        let me = ctx.index();
        let mut acc = init();
        let mut idle = 0u32;
        loop {
            let mine = lists[me].iter();
            let theirs = (1..t).flat_map(|d| lists[(me + d) % t].iter().rev());
            let pick = mine.chain(theirs).copied().find(|&x| {
                state[x].load(Ordering::Relaxed) == FREE
                    && ready(x)
                    && state[x].compare_exchange(FREE, TAKEN, Ordering::Acquire, Ordering::Relaxed).is_ok()
            });
            match pick {
                Some(x) => {
                    if x % 2 == 0 {
                        slab(x / 2);
                    } else if let Some(f) = finish {
                        f(&mut acc, x / 2);
                    }
                    state[x].store(DONE, Ordering::Release);
                    left.fetch_sub(1, Ordering::AcqRel);
                    idle = 0;
                }
                None if left.load(Ordering::Acquire) == 0 => break,
                None => {
                    idle += 1;
                    if idle < 64 { std::hint::spin_loop() } else { std::thread::yield_now() }
                }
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

/// A thread pool of `threads` threads.
pub fn pool(threads: usize) -> Result<rayon::ThreadPool, crate::Error> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| crate::Error::invalid("threads", threads, &format!("a thread pool ({e})")))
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
    fn slab_tasks_run_once_each_after_their_dependencies() {
        for threads in 1..=4 {
            for m in [0, 1, 2, 3, 8, 25] {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                let log = Mutex::new(Vec::new());
                let finished = pool.install(|| {
                    let mut bounds = Vec::new();
                    balanced((0..m).map(|k| 1 + k % 3), threads, &mut bounds);
                    let finish = |n: &mut usize, k: usize| {
                        log.lock().unwrap().push((1, k));
                        *n += 1;
                    };
                    slabs(&bounds, |k| log.lock().unwrap().push((0, k)), Some(&finish), || 0usize)
                });
                let log = log.into_inner().unwrap();
                assert_eq!(finished.iter().sum::<usize>(), m);
                let at = |task: (u8, usize)| {
                    let hits: Vec<usize> = (0..log.len()).filter(|&i| log[i] == task).collect();
                    assert_eq!(hits.len(), 1, "{task:?} ran {} times ({threads} threads, {m} slabs)", hits.len());
                    hits[0]
                };
                for k in 0..m {
                    if k % 2 == 1 {
                        assert!(at((0, k - 1)) < at((0, k)));
                        if k + 1 < m {
                            assert!(at((0, k + 1)) < at((0, k)));
                        }
                    }
                    assert!(at((0, k)) < at((1, k)));
                    if k > 0 {
                        assert!(at((0, k - 1)) < at((1, k)));
                    }
                }
                assert_eq!(log.len(), 2 * m);
            }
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
