//! One step of a batch on the pool: raw views of the step's buffers, handed to the pool's
//! threads, and the started step that borrows those buffers until it is joined.

use super::{Work, WorkerPool};
use crate::batch::columns::{ColumnWriter, Row};
use crate::batch::{Autoreset, Batch, BatchError, Slot, SlotError, argument, step_one};
use crate::env::{Action, StepOutcome};
use crate::scenario::source::ScenarioSource;

/// A step started by [`Batch::begin_step`]: it borrows the batch and the step's buffers until
/// it is joined (or dropped, which joins it and discards its results, leaving the batch
/// poisoned).
pub(in crate::batch) struct Stepping<'a> {
    batch: &'a mut Batch,
    views: StepViews,
    /// Whether the step runs on the pool (started), else on the caller in the join.
    on_pool: bool,
    joined: bool,
    _buffers: std::marker::PhantomData<(&'a [Action], &'a mut [f32])>,
}

// SAFETY: a `Stepping` holds the batch and the step's buffers borrowed mutably, as `&mut`
// references would be (which are `Send`); the views' pointers are into those.
unsafe impl Send for Stepping<'_> {}

impl<'a> Stepping<'a> {
    /// Starts the step of `batch` whose actions have been checked: the pool goes (above the
    /// work threshold), and the batch stays poisoned unless the step finishes.
    pub(in crate::batch) fn start(
        batch: &'a mut Batch,
        actions: &'a [Action],
        obs_out: &'a mut [f32],
    ) -> Result<Self, BatchError> {
        let n = batch.num_envs;
        let views = StepViews {
            slots: batch.slots.as_mut_ptr(),
            outcomes: batch.outcomes.as_mut_ptr(),
            columns: batch.columns.writer(),
            ended: batch.ended.as_mut_ptr(),
            flag_words: if batch.flag_words.is_empty() {
                std::ptr::null_mut()
            } else {
                batch.flag_words.as_mut_ptr()
            },
            actions: actions.as_ptr(),
            obs: obs_out.as_mut_ptr(),
            final_obs: batch.final_obs.as_mut_ptr(),
            obs_len: batch.obs_len,
            source: &batch.source,
            autoreset: batch.autoreset,
        };
        let on_pool = if batch.parallel() {
            let pool = WorkerPool::reuse_or_build(&mut batch.pool, batch.threads, n)
                .map_err(|e| argument("threads", format!("cannot start the helpers: {e}")))?;
            // SAFETY: `views` points into buffers of length `n` (times `obs_len` for the rows)
            // that the returned `Stepping` borrows, and it joins the pool before it lets them
            // go (in `finish` or on drop); the pool hands out each index to one thread.
            unsafe { pool.start(views) };
            true
        } else {
            false
        };
        // Cleared by a step that finishes: a panic inside, or a drop, leaves the flag set.
        batch.poisoned = true;
        Ok(Stepping {
            batch,
            views,
            on_pool,
            joined: false,
            _buffers: std::marker::PhantomData,
        })
    }

    /// Steps the caller's share, waits for the helpers and reports the step: the first error
    /// by environment index, or a panic of any world re-raised here.
    pub(in crate::batch) fn finish(mut self) -> Result<(), BatchError> {
        self.finish_in_place()
    }

    /// [`Stepping::finish`] through a reference; after the first call, `Ok` and nothing more.
    pub(in crate::batch) fn finish_in_place(&mut self) -> Result<(), BatchError> {
        if self.joined {
            return Ok(());
        }
        let failed = self.join();
        if let Some((index, e)) = failed {
            return Err(e.at(index));
        }
        self.batch.poisoned = false;
        Ok(())
    }

    fn join(&mut self) -> Option<(usize, SlotError)> {
        self.joined = true;
        let n = self.batch.num_envs;
        let failed = if self.on_pool {
            let pool = self
                .batch
                .pool
                .as_ref()
                .expect("a started step has its pool");
            // SAFETY: the pool was started with these views, whose buffers `self` borrows.
            unsafe { pool.join() }
        } else {
            // SAFETY: the views' buffers are borrowed by `self`, on this thread alone.
            unsafe { self.views.run(0..n) }
        };
        // Every environment wrote its word this step (a panic above skips this; the batch
        // is poisoned then).
        let b = &mut *self.batch;
        if !b.flag_words.is_empty() {
            b.columns.set_flags(&b.flag_words);
            for (e, &word) in b.ended.iter_mut().zip(&b.flag_words) {
                *e = word >> 63 != 0;
            }
        }
        failed
    }
}

impl Drop for Stepping<'_> {
    fn drop(&mut self) {
        if !self.joined {
            // The helpers may still write into the buffers: finish before they are let go.
            // A panic of a world is dropped with the results; the batch stays poisoned.
            let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| self.join()));
        }
    }
}

/// Raw views of one step's buffers, read and written by the threads of a step: environment
/// `i`'s slot, outcome, flag, action and rows. Each index is claimed by one thread per step
/// (see [`UnclaimedRange`](super::UnclaimedRange)), which alone touches what belongs to it.
#[derive(Clone, Copy)]
pub(in crate::batch) struct StepViews {
    slots: *mut Slot,
    outcomes: *mut Option<StepOutcome>,
    columns: ColumnWriter,
    ended: *mut bool,
    /// The batch's flag words, or null when it writes the flag columns directly.
    flag_words: *mut u64,
    actions: *const Action,
    obs: *mut f32,
    final_obs: *mut f32,
    obs_len: usize,
    source: *const ScenarioSource,
    autoreset: Autoreset,
}

// SAFETY: the views only travel to the pool's threads during the step that borrows its buffers,
// and what it points to is `Send` (slots, outcomes) or plain numbers.
unsafe impl Send for StepViews {}

impl Work for StepViews {
    type Error = SlotError;

    /// Steps environments `range`; returns the first error by index (the others still step).
    /// Every index of `range` must be in the buffers (the source must not change meanwhile).
    unsafe fn run(&self, range: std::ops::Range<usize>) -> Option<(usize, SlotError)> {
        let d = self.obs_len;
        let mut failed = None;
        for i in range {
            // SAFETY: the caller's contract: index `i` and its rows are this thread's alone.
            let (slot, action, row, final_row, source) = unsafe {
                (
                    &mut *self.slots.add(i),
                    *self.actions.add(i),
                    std::slice::from_raw_parts_mut(self.obs.add(i * d), d),
                    std::slice::from_raw_parts_mut(self.final_obs.add(i * d), d),
                    &*self.source,
                )
            };
            // SAFETY: as above.
            let outcome = unsafe { &mut *self.outcomes.add(i) };
            // The outcome is written in place: it is a few hundred bytes.
            let ended = match step_one(
                source,
                self.autoreset,
                slot,
                action,
                row,
                final_row,
                outcome,
            ) {
                Ok(ended) => ended,
                Err(e) => {
                    *outcome = None;
                    failed = failed.or(Some((i, e)));
                    false
                }
            };
            let row = Row::of(outcome.as_ref());
            // SAFETY: as above (the flag words have one entry per environment when not null).
            unsafe {
                if self.flag_words.is_null() {
                    self.columns.write(i, &row);
                    *self.ended.add(i) = ended;
                } else {
                    self.columns.write_unflagged(i, &row);
                    *self.flag_words.add(i) = row.flag_bits() | u64::from(ended) << 63;
                }
            }
        }
        failed
    }
}
