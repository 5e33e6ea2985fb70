//! The worker pool that steps a batch: the calling thread and `threads - 1` helpers on a rayon
//! pool. Each thread has a home, a contiguous run of items (environments) that stays warm in
//! its core's cache; it claims runs of a few items from the front of its home, and when that
//! is empty from the back of the others', so that the threads finish together. Helpers keep
//! waiting for the next run for [`HELPER_WAIT`] before they return to the rayon pool: waking a
//! sleeping thread costs about as much as stepping a dozen environments, and a caller that
//! did every item itself never waits for one.
//!
//! A panic in any thread is caught, the run completes, and the panic is re-raised in the
//! caller by [`WorkerPool::join`]; the pool stays usable. Errors come back as the first by item
//! index.
//!
//! Owns every `unsafe` of the batch apart from the columns' views: the pool hands raw views of
//! one step's buffers ([`step`]) to its threads. Uses only `batch` and what `batch` uses.

mod step;

pub(super) use step::{StepViews, Stepping};

use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How long an idle helper waits for the next step before it returns to the pool. Longer than
/// the gap between steps of a training loop that steps, reads and acts in Python; short enough
/// that a helper does not hold a core through a policy update.
pub const HELPER_WAIT: Duration = Duration::from_micros(500);

/// Largest run of items a thread claims at once: small enough that the last runs of a step
/// even out between the threads, large enough that claiming costs nothing beside stepping.
const MAX_CHUNK: usize = 4;

/// The pool's homes: thread `t` starts at item `t N / threads`.
pub(super) fn homes(items: usize, threads: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..threads).map(move |t| (t * items / threads, (t + 1) * items / threads))
}

/// Work the pool hands out by runs of item indices.
pub(super) trait Work: Copy + Send + 'static {
    /// An item's error.
    type Error: Send + 'static;

    /// Does items `items`; returns the first error by index (the other items are still done).
    ///
    /// # Safety
    /// No other thread touches items `items` until this returns, and what the work points to
    /// outlives the call.
    unsafe fn run(&self, items: Range<usize>) -> Option<(usize, Self::Error)>;
}

/// The caller and `threads - 1` helpers on a rayon pool (see the module docs).
pub(super) struct WorkerPool<W: Work> {
    /// The process the pool was made in (a forked child inherits no threads).
    pid: u32,
    helpers: rayon::ThreadPool,
    state: Arc<PoolState<W>>,
}

/// The items of one thread's home, not yet claimed this run: `front..back`, packed in one word
/// so that a claim from either end is one compare-and-swap. Padded to its own cache lines,
/// since both threads write it at the end of a run.
#[repr(align(128))]
struct UnclaimedRange(AtomicU64);

impl UnclaimedRange {
    fn new() -> Self {
        Self(AtomicU64::new(0))
    }

    fn set(&self, front: usize, back: usize) {
        self.0.store(Self::pack(front, back), Ordering::Release);
    }

    fn pack(front: usize, back: usize) -> u64 {
        front as u64 | (back as u64) << 32
    }

    fn unpack(v: u64) -> (usize, usize) {
        ((v & 0xffff_ffff) as usize, (v >> 32) as usize)
    }

    /// Claims up to `chunk` items from the front (`from_back`: the back).
    fn claim(&self, chunk: usize, from_back: bool) -> Option<Range<usize>> {
        let mut cur = self.0.load(Ordering::Acquire);
        loop {
            let (front, back) = Self::unpack(cur);
            if front >= back {
                return None;
            }
            let (next, claimed) = if from_back {
                let lo = back.saturating_sub(chunk).max(front);
                (Self::pack(front, lo), lo..back)
            } else {
                let hi = (front + chunk).min(back);
                (Self::pack(hi, back), front..hi)
            };
            match self
                .0
                .compare_exchange_weak(cur, next, Ordering::AcqRel, Ordering::Acquire)
            {
                Ok(_) => return Some(claimed),
                Err(v) => cur = v,
            }
        }
    }
}

/// What the caller and the helpers share during a run.
struct PoolState<W: Work> {
    /// The run in progress (set before its unclaimed ranges are).
    work: Mutex<Option<W>>,
    /// Each thread's home, a contiguous run of items (they stay warm in its core's cache); a
    /// thread done with its own claims from the back of the others'.
    homes: Vec<(usize, usize)>,
    unclaimed: Vec<UnclaimedRange>,
    chunk: usize,
    /// Items done this run.
    done: AtomicUsize,
    /// Bumped once per run, after the unclaimed ranges are set.
    generation: AtomicU64,
    /// Helper jobs running (waiting or working).
    helpers: AtomicUsize,
    /// Set when the pool is dropped: helpers return at once.
    closed: AtomicBool,
    /// The first panic of this run, re-raised in the caller.
    panic: Mutex<Option<Box<dyn std::any::Any + Send>>>,
    /// The first error of this run by item index.
    failed: Mutex<Option<(usize, W::Error)>>,
    threads: usize,
}

impl<W: Work> PoolState<W> {
    /// Claims and does items, `thread`'s home first, until none is left unclaimed. The work is
    /// read and the items done are counted once per run, not per claim: the lock and the
    /// counter are shared by every thread, and each touch of them moves a cache line between
    /// cores.
    fn work(&self, thread: usize) {
        let t = self.threads;
        let mut order = std::iter::once(thread).chain((1..t).map(|k| (thread + k) % t));
        let mut home = order.next();
        let mut work = None;
        let mut claimed = 0;
        while let Some(h) = home {
            let Some(range) = self.unclaimed[h].claim(self.chunk, h != thread) else {
                home = order.next();
                continue;
            };
            // A claim made means this run is in progress and lasts until its items are counted
            // done below.
            let work =
                *work.get_or_insert_with(|| lock(&self.work).expect("a claimable range has work"));
            claimed += range.len();
            let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                // SAFETY: the claimed range is this thread's alone (the unclaimed ranges hand
                // each index out once per run) and the caller keeps the buffers until the run
                // is joined.
                unsafe { work.run(range) }
            }));
            match run {
                Ok(Some((index, e))) => {
                    let mut failed = lock(&self.failed);
                    if failed.as_ref().is_none_or(|(i, _)| index < *i) {
                        *failed = Some((index, e));
                    }
                }
                Ok(None) => {}
                Err(payload) => {
                    lock(&self.panic).get_or_insert(payload);
                }
            }
        }
        if claimed > 0 {
            self.done.fetch_add(claimed, Ordering::AcqRel);
        }
    }

    /// A helper: works each new run until none comes for [`HELPER_WAIT`].
    fn helper(self: Arc<Self>, thread: usize, mut seen: u64) {
        loop {
            self.work(thread);
            let since = Instant::now();
            let mut spins = 0u32;
            loop {
                if self.closed.load(Ordering::Acquire) {
                    self.helpers.fetch_sub(1, Ordering::AcqRel);
                    return;
                }
                let g = self.generation.load(Ordering::Acquire);
                if g != seen {
                    seen = g;
                    break;
                }
                if spins < 256 {
                    spins += 1;
                    std::hint::spin_loop();
                } else if since.elapsed() < HELPER_WAIT {
                    std::thread::yield_now();
                } else {
                    // The caller does every item itself if this helper is gone.
                    self.helpers.fetch_sub(1, Ordering::AcqRel);
                    return;
                }
            }
        }
    }
}

/// Locks a mutex whose data stays consistent across a panic (it holds plain values).
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl<W: Work> WorkerPool<W> {
    /// A pool of `threads` (the caller included, at least 1) for runs of `items` items.
    pub(super) fn new(threads: usize, items: usize) -> Result<Self, rayon::ThreadPoolBuildError> {
        let helpers = rayon::ThreadPoolBuilder::new()
            .num_threads(threads - 1)
            .thread_name(|i| format!("searoom-batch-{i}"))
            .build()?;
        Ok(Self {
            pid: std::process::id(),
            helpers,
            state: Arc::new(PoolState {
                work: Mutex::new(None),
                homes: homes(items, threads).collect(),
                unclaimed: (0..threads).map(|_| UnclaimedRange::new()).collect(),
                chunk: (items / (16 * threads)).clamp(1, MAX_CHUNK),
                done: AtomicUsize::new(0),
                generation: AtomicU64::new(0),
                helpers: AtomicUsize::new(0),
                closed: AtomicBool::new(false),
                panic: Mutex::new(None),
                failed: Mutex::new(None),
                threads,
            }),
        })
    }

    /// The pool in `pool`, built anew when there is none or the process has forked since it
    /// was made.
    pub(super) fn reuse_or_build(
        pool: &mut Option<Self>,
        threads: usize,
        items: usize,
    ) -> Result<&Self, rayon::ThreadPoolBuildError> {
        let pid = std::process::id();
        if pool.as_ref().is_none_or(|p| p.pid != pid) {
            *pool = Some(Self::new(threads, items)?);
        }
        Ok(pool.as_ref().expect("the pool was just built"))
    }

    /// Hands `work` to the pool: the helpers start on it at once.
    ///
    /// # Safety
    /// What `work` points to must hold the pool's items, touched by nothing else until
    /// [`WorkerPool::join`] returns.
    pub(super) unsafe fn start(&self, work: W) {
        let sh = &self.state;
        sh.done.store(0, Ordering::Release);
        *lock(&sh.work) = Some(work);
        for (range, &(lo, hi)) in sh.unclaimed.iter().zip(&sh.homes) {
            range.set(lo, hi);
        }
        let generation = sh.generation.fetch_add(1, Ordering::AcqRel) + 1;
        let running = sh.helpers.load(Ordering::Acquire);
        for thread in (running + 1)..sh.threads {
            sh.helpers.fetch_add(1, Ordering::AcqRel);
            let state = Arc::clone(sh);
            // A helper seeing this generation as already seen still finds the ranges.
            self.helpers.spawn(move || state.helper(thread, generation));
        }
    }

    /// Does the caller's share of the started work and waits for the rest; re-raises a panic
    /// of any thread.
    ///
    /// # Safety
    /// Only after [`WorkerPool::start`], once per start.
    pub(super) unsafe fn join(&self) -> Option<(usize, W::Error)> {
        let sh = &self.state;
        let n = sh.homes.last().map_or(0, |h| h.1);
        sh.work(0);
        let mut spins = 0u32;
        while sh.done.load(Ordering::Acquire) < n {
            if spins < 1024 {
                spins += 1;
                std::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
        // Every claim is finished: no thread holds the work any longer.
        *lock(&sh.work) = None;
        if let Some(payload) = lock(&sh.panic).take() {
            std::panic::resume_unwind(payload);
        }
        lock(&sh.failed).take()
    }
}

impl<W: Work> Drop for WorkerPool<W> {
    fn drop(&mut self) {
        self.state.closed.store(true, Ordering::Release);
    }
}

#[cfg(test)]
mod tests;
