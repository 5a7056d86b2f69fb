//! Keeping the rayon pool's other workers awake through a loop of small split products.
//!
//! A rayon worker that finds no work spins for a few dozen rounds and then sleeps on a condition
//! variable; waking it again costs tens of µs on a VM, and varies. A batch-1 frame splits one
//! ~100 µs product over the threads and then computes ~100 µs alone, so the helper is sometimes
//! still spinning when the next split arrives and sometimes asleep: the frame time becomes
//! bimodal. OpenMP runtimes (PyTorch's peer) avoid the same cost by spinning for ~200 ms after
//! each parallel region. [`with_hot_workers`] does that for the length of one call only: the
//! other workers run a task that keeps stealing work until the call returns, so a loop that is
//! busy anyway gets its splits picked up at once, and nothing spins once it is done.

use std::sync::atomic::{AtomicBool, Ordering};

/// Runs `f` on the current thread while every other worker of the current rayon pool busy-waits
/// for work (stealing and running any split `f` makes). Costs one core per extra worker for as
/// long as `f` runs: use it around loops that compute without pause, never around waits.
///
/// Called outside any pool, the helpers run on the global pool's workers, and the splits `f`
/// makes (injected into that pool, as always from outside) are taken from there.
pub fn with_hot_workers<R>(f: impl FnOnce() -> R) -> R {
    let helpers = rayon::current_num_threads().saturating_sub(1);
    if helpers == 0 {
        return f();
    }
    let done = AtomicBool::new(false);
    rayon::in_place_scope(|scope| {
        for _ in 0..helpers {
            // Spawned onto this worker's own deque, the helper tasks are the oldest entries
            // there, so idle workers steal them before any split `f` pushes later; should this
            // thread run one itself, it is after `f` (at the scope's end), when `done` is set.
            scope.spawn(|_| {
                while !done.load(Ordering::Acquire) {
                    if rayon::yield_now() != Some(rayon::Yield::Executed) {
                        std::hint::spin_loop();
                    }
                }
            });
        }
        let result = f();
        done.store(true, Ordering::Release);
        result
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    #[test]
    fn splits_inside_are_run_and_the_call_returns() {
        for threads in [1, 2, 4] {
            let pool = crate::testing::pool(threads);
            let sums: Vec<u64> = pool.install(|| {
                with_hot_workers(|| {
                    (0..200u64)
                        .map(|i| (0..1000u64).into_par_iter().map(|j| i * j).sum())
                        .collect()
                })
            });
            let want: Vec<u64> = (0..200u64).map(|i| i * 999 * 1000 / 2).collect();
            assert_eq!(sums, want, "{threads} threads");
        }
    }

    #[test]
    fn works_from_outside_the_pool() {
        let total: u64 = with_hot_workers(|| (0..10_000u64).into_par_iter().sum());
        assert_eq!(total, 10_000 * 9_999 / 2);
    }
}
