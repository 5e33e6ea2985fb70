//! The pool on its own, with counting work in place of environments.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use super::{UnclaimedRange, Work, WorkerPool, homes};

/// Counts how often each item is done; panics on item `panic_at`, fails on `fail_at`.
#[derive(Clone, Copy)]
struct Count {
    hits: &'static [AtomicUsize],
    panic_at: Option<usize>,
    fail_at: Option<usize>,
}

impl Count {
    fn new(n: usize) -> Self {
        let hits: Vec<AtomicUsize> = (0..n).map(|_| AtomicUsize::new(0)).collect();
        Self {
            hits: Vec::leak(hits),
            panic_at: None,
            fail_at: None,
        }
    }

    fn hits(&self) -> Vec<usize> {
        self.hits
            .iter()
            .map(|h| h.load(Ordering::Acquire))
            .collect()
    }
}

impl Work for Count {
    type Error = &'static str;

    unsafe fn run(&self, items: std::ops::Range<usize>) -> Option<(usize, &'static str)> {
        let mut failed = None;
        for i in items {
            if self.panic_at == Some(i) {
                panic!("deliberate panic in item {i}");
            }
            self.hits[i].fetch_add(1, Ordering::AcqRel);
            if self.fail_at == Some(i) {
                failed = failed.or(Some((i, "failed")));
            }
        }
        failed
    }
}

/// One run of `work` on `pool`: start, then join.
fn run(pool: &WorkerPool<Count>, work: Count) -> Option<(usize, &'static str)> {
    // SAFETY: `work` points at leaked counters, which every thread may touch (atomics).
    unsafe {
        pool.start(work);
        pool.join()
    }
}

/// Threads claiming from both ends of every range, as the pool's do, hand out each index
/// exactly once per round.
#[test]
fn claims_from_both_ends_hand_out_each_environment_once() {
    let n = 1003;
    let homes = [(0, 500), (500, n)];
    let ranges: Vec<UnclaimedRange> = (0..2).map(|_| UnclaimedRange::new()).collect();
    for round in 0..200 {
        for (range, &(lo, hi)) in ranges.iter().zip(&homes) {
            range.set(lo, hi);
        }
        let chunk = 1 + round % 5;
        let claimed: Vec<Vec<usize>> = std::thread::scope(|s| {
            let workers: Vec<_> = (0..2)
                .map(|t| {
                    let ranges = &ranges;
                    s.spawn(move || {
                        let mut mine = Vec::new();
                        for h in [t, 1 - t] {
                            while let Some(r) = ranges[h].claim(chunk, h != t) {
                                assert!(r.len() <= chunk && !r.is_empty());
                                mine.extend(r);
                            }
                        }
                        mine
                    })
                })
                .collect();
            workers.into_iter().map(|w| w.join().unwrap()).collect()
        });
        let mut all: Vec<usize> = claimed.concat();
        all.sort_unstable();
        assert_eq!(all, (0..n).collect::<Vec<_>>(), "round {round}");
    }
}

/// Homes cover the items once, in order, also with fewer items than threads.
#[test]
fn homes_partition_the_items() {
    for (n, t) in [(10, 3), (2, 4), (0, 2), (64, 1)] {
        let h: Vec<_> = homes(n, t).collect();
        assert_eq!(h.len(), t);
        assert_eq!(h.first().map(|h| h.0), Some(0));
        assert_eq!(h.last().map(|h| h.1), Some(n));
        assert!(h.windows(2).all(|w| w[0].1 == w[1].0 && w[0].0 <= w[0].1));
    }
}

/// Started and joined many times, the pool does every item exactly once per run, whatever
/// the helpers do in between (some runs wait past `HELPER_WAIT`, so helpers return and start
/// again).
#[test]
fn every_item_is_done_exactly_once_per_run() {
    for (n, threads) in [(1000, 4), (64, 2), (7, 3)] {
        let pool = WorkerPool::new(threads, n).unwrap();
        let work = Count::new(n);
        for k in 1..=50 {
            assert!(run(&pool, work).is_none());
            assert!(
                work.hits().iter().all(|&h| h == k),
                "n {n} threads {threads} run {k}"
            );
            if k % 10 == 0 {
                std::thread::sleep(super::HELPER_WAIT * 2);
            }
        }
    }
}

/// Fewer items than threads: threads with empty homes steal or do nothing, every item once.
#[test]
fn fewer_items_than_threads() {
    for n in [1, 2, 3] {
        let pool = WorkerPool::new(4, n).unwrap();
        let work = Count::new(n);
        for k in 1..=20 {
            assert!(run(&pool, work).is_none());
            assert_eq!(work.hits(), vec![k; n]);
        }
    }
}

/// The first error by index comes back; the other items are still done.
#[test]
fn the_first_error_by_index_is_reported() {
    let n = 200;
    let pool = WorkerPool::new(3, n).unwrap();
    let work = Count {
        fail_at: Some(150),
        ..Count::new(n)
    };
    assert_eq!(run(&pool, work), Some((150, "failed")));
    assert_eq!(work.hits(), vec![1; n]);
    assert!(
        run(
            &pool,
            Count {
                fail_at: None,
                ..work
            }
        )
        .is_none()
    );
}

/// A panic in any thread (the item's home may be a helper's) is re-raised in the caller once
/// the run is over; the pool then runs on as before.
#[test]
fn a_panic_in_a_thread_is_the_callers_and_the_pool_runs_on() {
    let n = 64;
    let pool = WorkerPool::new(2, n).unwrap();
    for at in [0, n / 2 + 3, n - 1] {
        let work = Count {
            panic_at: Some(at),
            ..Count::new(n)
        };
        let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run(&pool, work)));
        let payload = caught.expect_err("the run must panic");
        let message = payload
            .downcast_ref::<String>()
            .cloned()
            .unwrap_or_default();
        assert_eq!(message, format!("deliberate panic in item {at}"));
        let work = Count::new(n);
        assert!(run(&pool, work).is_none());
        assert_eq!(work.hits(), vec![1; n]);
    }
}

/// Dropping the pool lets every helper go: none is left waiting for work.
#[test]
fn dropping_the_pool_lets_every_helper_return() {
    let n = 256;
    let pool = WorkerPool::new(4, n).unwrap();
    let work = Count::new(n);
    assert!(run(&pool, work).is_none());
    let state = std::sync::Arc::clone(&pool.state);
    drop(pool);
    let since = Instant::now();
    while state.helpers.load(Ordering::Acquire) > 0 {
        assert!(
            since.elapsed() < Duration::from_secs(10),
            "a helper kept running"
        );
        std::thread::yield_now();
    }
}
