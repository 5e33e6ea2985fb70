//! A batch of environments stepped together.
//!
//! [`Batch`] owns N shielded environments ([`Env<Shield>`]) built from one configuration and
//! one [`ScenarioSource`]. One [`Batch::step`] reads N actions, steps every environment and
//! writes the N observations into one contiguous `N x obs_len` buffer given by the caller; the
//! per-environment results stay in [`Batch::outcomes`] and [`Batch::ended`].
//!
//! Above a work threshold a step runs on a crew: the calling thread and `threads - 1` helpers
//! from a rayon pool. Each thread has a home, a contiguous run of environments that stays warm
//! in its core's cache; it claims runs of a few environments from the front of its home, and
//! when that is empty from the back of the others', so that the threads finish together.
//! Every thread writes its environments' observations, outcomes and flags straight into the
//! batch's buffers and the caller's observation buffer (raw views that the step keeps
//! borrowed; each index is claimed by one thread). Helpers keep waiting for the next step for
//! [`HELPER_WAIT`] before they return to the pool: waking a sleeping thread costs tens of
//! microseconds on a virtual machine, as much as stepping a dozen environments, and a caller
//! that stepped every environment itself never waits for one. Below the threshold the caller
//! steps every environment alone.
//!
//! Autoreset follows Gymnasium's modes ([`Autoreset`]). Episode seeds: environment `i` of
//! `reset(seed)` gets `seed + i`; an autoreset, or a reset naming no seed, continues the
//! environment's own chain with [`next_episode_seed`], exactly as a single environment does,
//! so a batch reproduces N independent environments step for step.
//!
//! Every action is checked before any environment steps, so a bad action leaves the batch as
//! it was. A step interrupted by a panic leaves the batch poisoned until the next full reset.

#[allow(unsafe_code)] // the worker pool's views of the columns (see the module docs)
pub mod columns;

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::batch::columns::{ColumnWriter, FlagColumn, OutcomeColumns, Row};
use crate::env::{Action, ActionKind, Env, EnvConfig, EnvError, StepOutcome};
use crate::scenario::ScenarioError;
use crate::scenario::source::{ScenarioSource, next_episode_seed};
use crate::shield::{Shield, ShieldConfig};

/// What a batch does with an environment whose episode ended (Gymnasium's autoreset modes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Autoreset {
    /// The step after the end resets the environment, ignores its action and reports reward 0
    /// with both flags false (Gymnasium's default).
    #[default]
    NextStep,
    /// The ending step resets at once; the last observation is kept in [`Batch::final_obs`]
    /// (stable-baselines3's convention).
    SameStep,
    /// Never: the caller resets ended environments with [`Batch::reset_masked`]; stepping an
    /// ended one is an error.
    Disabled,
}

/// Why a batch call failed.
#[derive(Debug, Clone, PartialEq)]
pub enum BatchError {
    /// A batch argument is invalid (`field` names it).
    Argument {
        /// The argument.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// Environment `index` rejected its input or failed.
    Env {
        /// Index of the environment in the batch.
        index: usize,
        /// Its error.
        error: EnvError,
    },
    /// The scenario source failed for environment `index`.
    Scenario {
        /// Index of the environment in the batch.
        index: usize,
        /// The error.
        error: ScenarioError,
    },
    /// A previous call was interrupted; reset every environment before stepping.
    Poisoned,
}

impl std::fmt::Display for BatchError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Argument { field, reason } => write!(f, "{field}: {reason}"),
            Self::Env { index, error } => write!(f, "environment {index}: {error}"),
            Self::Scenario { index, error } => {
                write!(f, "environment {index}: scenario: {error}")
            }
            Self::Poisoned => write!(
                f,
                "a previous step of this batch was interrupted; call reset() before stepping"
            ),
        }
    }
}

impl std::error::Error for BatchError {}

fn argument(field: &'static str, reason: impl Into<String>) -> BatchError {
    BatchError::Argument {
        field,
        reason: reason.into(),
    }
}

/// Largest batch; beyond it a single process should not hold the worlds.
pub const MAX_ENVS: usize = 1 << 16;

/// Most worker threads a batch takes (far more than cores on any machine it runs on).
pub const MAX_THREADS: usize = 1024;

/// Batches with less work than this (environments times ships and obstacles, about a
/// quarter of a microsecond each) step serially: below it handing environments to a helper
/// costs more than it saves. Measured on 2 cores: with 8 ships and HIVO two threads break even
/// at 8 environments (72) and win 1.4 times at 16; with one ship and no shield they lose at 16
/// environments (32) and win 1.2 times at 64 (128).
const PARALLEL_WORK: usize = 128;

/// Largest run of environments a thread claims at once: small enough that the last runs of a
/// step even out between the threads (a run of 8 ships and HIVO takes about 8 us), large
/// enough that claiming costs nothing beside stepping.
const MAX_CHUNK: usize = 4;

/// Environments per cache line of a flag column (one byte each). When the crew's homes split
/// such a line, both threads would write it for every environment they step (at N = 64 on
/// two threads, every flag column is one line): the step then keeps each environment's flags
/// in a word of its own and sets the columns after the join: 13-15 % more env-steps per
/// second at N = 64 with 8 ships and HIVO (`batch_throughput -- 64 8 hivo 1 0`, alternating
/// with the build before, two sets of 8 pairs). At N = 256 the homes split on line
/// boundaries, and the flags are written directly.
const FLAG_LINE: usize = 64;

/// The crew's homes: thread `t` starts at environment `t N / threads`.
fn homes(num_envs: usize, threads: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..threads).map(move |t| (t * num_envs / threads, (t + 1) * num_envs / threads))
}

/// Whether some boundary between the crew's homes falls inside a line of a flag column.
fn homes_split_flag_lines(num_envs: usize, threads: usize) -> bool {
    homes(num_envs, threads).any(|(start, _)| start % FLAG_LINE != 0)
}

// Bit 63 of a flag word is `ended`: the flags must leave it free.
const _: () = assert!(FlagColumn::COUNT < 63);

/// How long an idle helper waits for the next step before it returns to the pool. Longer than
/// the gap between steps of a training loop that steps, reads and acts in Python; short enough
/// that a helper does not hold a core through a policy update.
pub const HELPER_WAIT: Duration = Duration::from_micros(500);

#[derive(Debug, Clone)]
struct Slot {
    env: Env<Shield>,
    /// Seed of the present (or last) episode.
    seed: u64,
    /// Whether an episode has started since the batch was built.
    started: bool,
    /// [`Autoreset::NextStep`]: the episode ended last step; this step resets.
    pending_reset: bool,
    /// Fault injection: the next step of this environment panics.
    panic_next: bool,
}

/// N environments with contiguous outputs (see the module docs).
pub struct Batch {
    slots: Vec<Slot>,
    outcomes: Vec<Option<StepOutcome>>,
    columns: OutcomeColumns,
    ended: Vec<bool>,
    /// Per environment, the step's flag columns as bits and `ended` as bit 63, when the
    /// crew's homes would split a cache line of the flag columns (see [`FLAG_LINE`]); empty
    /// otherwise. Set into the columns after each step.
    flag_words: Vec<u64>,
    final_obs: Vec<f32>,
    source: ScenarioSource,
    num_envs: usize,
    autoreset: Autoreset,
    kind: ActionKind,
    obs_len: usize,
    work_per_env: usize,
    threads: usize,
    crew: Option<Crew>,
    poisoned: bool,
    ready: bool,
}

impl std::fmt::Debug for Batch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Batch")
            .field("num_envs", &self.num_envs)
            .field("autoreset", &self.autoreset)
            .field("threads", &self.threads)
            .finish_non_exhaustive()
    }
}

impl Batch {
    /// `num_envs` environments of `config` with the shield `shield`, drawing scenarios from
    /// `source`; `threads = 0` sizes the crew to the machine's cores. Call [`Batch::reset`]
    /// before stepping.
    pub fn new(
        num_envs: usize,
        config: EnvConfig,
        shield: ShieldConfig,
        source: ScenarioSource,
        autoreset: Autoreset,
        threads: usize,
    ) -> Result<Self, BatchError> {
        if !(1..=MAX_ENVS).contains(&num_envs) {
            return Err(argument(
                "num_envs",
                format!("must be in 1..={MAX_ENVS}, found {num_envs}"),
            ));
        }
        if threads > MAX_THREADS {
            return Err(argument(
                "threads",
                format!("must be in 0..={MAX_THREADS} (0: one per core), found {threads}"),
            ));
        }
        let threads = if threads == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            threads
        };
        let kind = config.action;
        let env = Env::new(
            config,
            Shield::new(shield)
                .map_err(EnvError::Config)
                .map_err(|error| BatchError::Env { index: 0, error })?,
        )
        .map_err(|error| BatchError::Env { index: 0, error })?;
        let obs_len = env.observation_len();
        let slot = Slot {
            env,
            seed: 0,
            started: false,
            pending_reset: false,
            panic_next: false,
        };
        Ok(Self {
            slots: vec![slot; num_envs],
            outcomes: vec![None; num_envs],
            columns: OutcomeColumns::new(num_envs),
            ended: vec![false; num_envs],
            flag_words: if homes_split_flag_lines(num_envs, threads) {
                vec![0; num_envs]
            } else {
                Vec::new()
            },
            final_obs: vec![0.0; num_envs * obs_len],
            source,
            num_envs,
            autoreset,
            kind,
            obs_len,
            work_per_env: 1,
            threads,
            crew: None,
            poisoned: false,
            ready: false,
        })
    }

    /// Number of environments.
    pub fn num_envs(&self) -> usize {
        self.num_envs
    }

    /// Length of one observation.
    pub fn observation_len(&self) -> usize {
        self.obs_len
    }

    /// The action kind every environment takes.
    pub fn action_kind(&self) -> ActionKind {
        self.kind
    }

    /// The autoreset mode.
    pub fn autoreset(&self) -> Autoreset {
        self.autoreset
    }

    /// Threads that step the batch above the work threshold (the caller and its helpers).
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Whether steps run on the crew (the work threshold is met and there are two threads
    /// or more); the work estimate is the largest world met since the batch was built.
    pub fn parallel(&self) -> bool {
        self.num_envs * self.work_per_env >= PARALLEL_WORK && self.threads > 1 && self.num_envs > 1
    }

    /// Environment `index`.
    pub fn env(&self, index: usize) -> Option<&Env<Shield>> {
        self.slots.get(index).map(|s| &s.env)
    }

    /// Seed of each environment's present (or last) episode.
    pub fn seeds(&self) -> impl Iterator<Item = u64> + '_ {
        self.slots.iter().map(|s| s.seed)
    }

    /// Makes the next step of environment `index` panic inside the step (on a helper when
    /// its part runs there): the fault injection behind the tests that a panic in one world
    /// is an error for the caller and poisons the batch.
    #[doc(hidden)]
    pub fn inject_panic(&mut self, index: usize) {
        if let Some(slot) = self.slots.get_mut(index) {
            slot.panic_next = true;
        }
    }

    /// Replaces the scenario source; it applies from the next reset of each environment.
    pub fn set_source(&mut self, source: ScenarioSource) {
        self.source = source;
    }

    /// The last step's result of each environment: `None` where it did not step (reset by
    /// [`Autoreset::NextStep`]: reward 0, both flags false) or since a reset.
    pub fn outcomes(&self) -> &[Option<StepOutcome>] {
        &self.outcomes
    }

    /// The last step's outcomes as columns (zeros where an environment did not step).
    pub fn columns(&self) -> &OutcomeColumns {
        &self.columns
    }

    /// Which environments ended an episode in the last step.
    pub fn ended(&self) -> &[bool] {
        &self.ended
    }

    /// [`Autoreset::SameStep`]: the last observation of each environment that ended in the
    /// last step (row `i` of `N x obs_len`; other rows are stale).
    pub fn final_obs(&self) -> &[f32] {
        &self.final_obs
    }

    fn check_obs(&self, obs_out: &[f32]) -> Result<(), BatchError> {
        let expected = self.num_envs * self.obs_len;
        if obs_out.len() != expected {
            return Err(argument(
                "obs_out",
                format!("holds {} values, expected {expected}", obs_out.len()),
            ));
        }
        Ok(())
    }

    /// Resets every environment: `seeds[i]` is environment `i`'s episode seed, `None`
    /// continuing its chain (an environment that never ran needs a seed). Writes the first
    /// observations into `obs_out` (`N x obs_len`).
    pub fn reset(&mut self, seeds: &[Option<u64>], obs_out: &mut [f32]) -> Result<(), BatchError> {
        self.ready = false;
        let mask = vec![true; self.num_envs];
        self.reset_masked(&mask, seeds, obs_out)?;
        self.poisoned = false;
        self.ready = true;
        Ok(())
    }

    /// Resets the environments where `mask` holds, as [`Batch::reset`]; the rows of the others
    /// in `obs_out` are left untouched.
    pub fn reset_masked(
        &mut self,
        mask: &[bool],
        seeds: &[Option<u64>],
        obs_out: &mut [f32],
    ) -> Result<(), BatchError> {
        let n = self.num_envs;
        if mask.len() != n {
            return Err(argument(
                "reset_mask",
                format!("has {} entries, expected {n}", mask.len()),
            ));
        }
        if seeds.len() != n {
            return Err(argument(
                "seeds",
                format!("has {} entries, expected {n}", seeds.len()),
            ));
        }
        self.check_obs(obs_out)?;
        if self.poisoned && !mask.iter().all(|&m| m) {
            return Err(BatchError::Poisoned);
        }
        for (index, (slot, &seed)) in self.slots.iter().zip(seeds).enumerate() {
            if mask[index] && seed.is_none() && !slot.started {
                return Err(argument(
                    "seeds",
                    format!("environment {index} has never been reset; give it a seed"),
                ));
            }
        }
        let mut work = 0;
        let rows = obs_out.chunks_exact_mut(self.obs_len);
        for (index, (slot, row)) in self.slots.iter_mut().zip(rows).enumerate() {
            if !mask[index] {
                continue;
            }
            let seed = seeds[index].unwrap_or_else(|| next_episode_seed(slot.seed));
            start_episode(slot, &self.source, seed, row).map_err(|e| e.at(index))?;
            work = work.max(slot_work(slot));
            self.outcomes[index] = None;
            self.columns.set(index, &Row::of(None));
            self.ended[index] = false;
        }
        self.work_per_env = self.work_per_env.max(work);
        Ok(())
    }

    /// Steps every environment with `actions[i]` and writes the observations into `obs_out`
    /// (`N x obs_len`). Every action is checked first: on a bad one nothing has stepped.
    pub fn step(&mut self, actions: &[Action], obs_out: &mut [f32]) -> Result<(), BatchError> {
        self.begin_step(actions, obs_out)?.finish()
    }

    /// [`Batch::step`] with work of the caller's overlapping the helpers': above the work
    /// threshold the helpers start stepping, `during` runs on the calling thread (building the
    /// objects a step returns), then `finish` is handed the join, which steps the caller's
    /// share and waits for the rest (call it where the wait may block, e.g. with a lock
    /// released; calls after the first do nothing). Below the threshold every environment
    /// steps in the join. Whatever `during` and `finish` do, the step is joined before this
    /// returns (by this function if `finish` did not, or while unwinding if `during`
    /// panicked, which leaves the batch poisoned). Returns both closures' values, or the
    /// step's error.
    pub fn step_overlapped<T, R>(
        &mut self,
        actions: &[Action],
        obs_out: &mut [f32],
        during: impl FnOnce() -> T,
        finish: impl FnOnce(&mut (dyn FnMut() -> Result<(), BatchError> + Send)) -> R,
    ) -> Result<(T, R), BatchError> {
        let mut stepping = self.begin_step(actions, obs_out)?;
        let value = during();
        let mut result = None;
        let done = finish(&mut || {
            let r = stepping.finish_in_place();
            result.get_or_insert(r).clone()
        });
        let result = match result {
            Some(r) => r,
            None => stepping.finish_in_place(),
        };
        result.map(|()| (value, done))
    }

    /// Starts a step: checks every action, sets the crew going (above the work threshold) and
    /// returns the step in progress, which the caller joins. Private: a `Stepping` leaked
    /// without being joined or dropped would leave helpers writing into buffers whose borrow
    /// has ended, so it never leaves [`Batch::step`] and [`Batch::step_overlapped`].
    fn begin_step<'a>(
        &'a mut self,
        actions: &'a [Action],
        obs_out: &'a mut [f32],
    ) -> Result<Stepping<'a>, BatchError> {
        if self.poisoned {
            return Err(BatchError::Poisoned);
        }
        if !self.ready {
            return Err(BatchError::Env {
                index: 0,
                error: EnvError::NotReset,
            });
        }
        let n = self.num_envs;
        if actions.len() != n {
            return Err(argument(
                "actions",
                format!(
                    "has {} entries, expected one per environment ({n})",
                    actions.len()
                ),
            ));
        }
        self.check_obs(obs_out)?;
        for (index, (a, slot)) in actions.iter().zip(&self.slots).enumerate() {
            a.validate(self.kind)
                .map_err(|error| BatchError::Env { index, error })?;
            if self.autoreset == Autoreset::Disabled && slot.env.is_over() {
                return Err(BatchError::Env {
                    index,
                    error: EnvError::EpisodeOver,
                });
            }
        }
        let job = Job {
            slots: self.slots.as_mut_ptr(),
            outcomes: self.outcomes.as_mut_ptr(),
            columns: self.columns.writer(),
            ended: self.ended.as_mut_ptr(),
            flag_words: if self.flag_words.is_empty() {
                std::ptr::null_mut()
            } else {
                self.flag_words.as_mut_ptr()
            },
            actions: actions.as_ptr(),
            obs: obs_out.as_mut_ptr(),
            final_obs: self.final_obs.as_mut_ptr(),
            obs_len: self.obs_len,
            source: &self.source,
            autoreset: self.autoreset,
        };
        let crew = if self.parallel() {
            let crew = crew_for(&mut self.crew, self.threads, n)?;
            // SAFETY: `job` points into buffers of length `n` (times `obs_len` for the rows)
            // that the returned `Stepping` borrows, and it joins the crew before it lets them
            // go (in `finish` or on drop); the spans hand out each index to one thread.
            unsafe { crew.start(job) };
            true
        } else {
            false
        };
        // Cleared by a step that finishes: a panic inside, or a drop, leaves the flag set.
        self.poisoned = true;
        Ok(Stepping {
            batch: self,
            job,
            crew,
            joined: false,
            _buffers: std::marker::PhantomData,
        })
    }
}

/// A step started by [`Batch::begin_step`]: it borrows the batch and the step's buffers until
/// it is joined (or dropped, which joins it and discards its results, leaving the batch
/// poisoned).
struct Stepping<'a> {
    batch: &'a mut Batch,
    job: Job,
    /// Whether the step runs on the crew (started), else on the caller in the join.
    crew: bool,
    joined: bool,
    _buffers: std::marker::PhantomData<(&'a [Action], &'a mut [f32])>,
}

// SAFETY: a `Stepping` holds the batch and the step's buffers borrowed mutably, as `&mut`
// references would be (which are `Send`); the job's pointers are into those.
unsafe impl Send for Stepping<'_> {}

impl Stepping<'_> {
    /// Steps the caller's share, waits for the helpers and reports the step: the first error
    /// by environment index, or a panic of any world re-raised here.
    fn finish(mut self) -> Result<(), BatchError> {
        self.finish_in_place()
    }

    /// [`Stepping::finish`] through a reference; after the first call, `Ok` and nothing more.
    fn finish_in_place(&mut self) -> Result<(), BatchError> {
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
        let failed = if self.crew {
            let crew = self
                .batch
                .crew
                .as_ref()
                .expect("a started step has its crew");
            // SAFETY: the crew was started with this job, whose buffers this borrows.
            unsafe { crew.join() }
        } else {
            // SAFETY: the job's buffers are borrowed by `self`, on this thread alone.
            unsafe { self.job.run(0..n) }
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

/// An error of one environment, before its batch index is known.
enum SlotError {
    Env(EnvError),
    Scenario(ScenarioError),
}

impl SlotError {
    fn at(self, index: usize) -> BatchError {
        match self {
            Self::Env(error) => BatchError::Env { index, error },
            Self::Scenario(error) => BatchError::Scenario { index, error },
        }
    }
}

fn start_episode(
    slot: &mut Slot,
    source: &ScenarioSource,
    seed: u64,
    row: &mut [f32],
) -> Result<(), SlotError> {
    let scenario = source.scenario(seed).map_err(SlotError::Scenario)?;
    slot.env
        .reset(&scenario, seed, row)
        .map_err(SlotError::Env)?;
    slot.seed = seed;
    slot.started = true;
    slot.pending_reset = false;
    Ok(())
}

/// Ships and obstacles of a slot's world: the proxy of its step cost.
fn slot_work(slot: &Slot) -> usize {
    slot.env.world().map_or(1, |w| {
        1 + w.targets().len() + w.obstacles().shield_disc_count()
    })
}

/// Raw views of one step's buffers, read and written by the threads of a step: environment
/// `i`'s slot, outcome, flag, action and rows. Each index is claimed by one thread per step
/// (see [`Span`]), which alone touches what belongs to it.
#[derive(Clone, Copy)]
struct Job {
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

// SAFETY: a job only travels to the crew's threads during the step that borrows its buffers,
// and what it points to is `Send` (slots, outcomes) or plain numbers.
unsafe impl Send for Job {}

impl Job {
    /// Steps environments `range`; returns the first error by index (the others still step).
    ///
    /// # Safety
    /// Every index of `range` must be in the buffers and touched by no other thread until
    /// this returns; the source must not change meanwhile.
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

/// Steps (or, after an ended episode under [`Autoreset::NextStep`], resets) one environment;
/// writes its outcome into `outcome` (none for a reset) and returns whether its episode ended.
fn step_one(
    source: &ScenarioSource,
    autoreset: Autoreset,
    slot: &mut Slot,
    action: Action,
    row: &mut [f32],
    final_row: &mut [f32],
    outcome: &mut Option<StepOutcome>,
) -> Result<bool, SlotError> {
    if std::mem::take(&mut slot.panic_next) {
        panic!("deliberate panic in a world (fault injection)");
    }
    if slot.pending_reset {
        *outcome = None;
        let seed = next_episode_seed(slot.seed);
        start_episode(slot, source, seed, row)?;
        return Ok(false);
    }
    let o = outcome.insert(slot.env.step(action, row).map_err(SlotError::Env)?);
    let ended = o.terminated || o.truncated;
    if ended {
        match autoreset {
            Autoreset::NextStep => slot.pending_reset = true,
            Autoreset::SameStep => {
                final_row.copy_from_slice(row);
                let seed = next_episode_seed(slot.seed);
                start_episode(slot, source, seed, row)?;
            }
            Autoreset::Disabled => {}
        }
    }
    Ok(ended)
}

/// The threads of a batch's crew steps: the caller and `threads - 1` helpers on a rayon pool.
struct Crew {
    /// The process the pool was made in (a forked child inherits no threads).
    pid: u32,
    pool: rayon::ThreadPool,
    shared: Arc<Shared>,
}

/// The environments of one thread's home, not yet claimed this step: `front..back`, packed in
/// one word so that a claim from either end is one compare-and-swap. Padded to its own cache
/// lines, since both threads write it at the end of a step.
#[repr(align(128))]
struct Span(AtomicU64);

impl Span {
    fn pack(front: usize, back: usize) -> u64 {
        front as u64 | (back as u64) << 32
    }

    fn unpack(v: u64) -> (usize, usize) {
        ((v & 0xffff_ffff) as usize, (v >> 32) as usize)
    }

    /// Claims up to `chunk` environments from the front (`from_back`: the back).
    fn claim(&self, chunk: usize, from_back: bool) -> Option<std::ops::Range<usize>> {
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

/// What the caller and the helpers share during a step.
struct Shared {
    /// The step in progress (set before its spans are).
    job: Mutex<Option<Job>>,
    /// Each thread's home, a contiguous run of environments (they stay warm in its core's
    /// cache); a thread done with its own claims from the back of the others'.
    homes: Vec<(usize, usize)>,
    spans: Vec<Span>,
    chunk: usize,
    /// Environments stepped this step.
    done: AtomicUsize,
    /// Bumped once per step, after the spans are set.
    generation: AtomicU64,
    /// Helper jobs running (waiting or working).
    helpers: AtomicUsize,
    /// Set when the batch is dropped: helpers return at once.
    closed: AtomicBool,
    /// The first panic of this step, re-raised in the caller.
    panic: Mutex<Option<Box<dyn std::any::Any + Send>>>,
    /// The first error of this step by environment index.
    failed: Mutex<Option<(usize, SlotError)>>,
    threads: usize,
}

impl Shared {
    /// Claims and steps environments, `thread`'s home first, until none is left unclaimed.
    /// The job is read and the environments stepped are counted once per step, not per
    /// claim: the lock and the counter are shared by every thread, and each touch of them
    /// moves a cache line between cores.
    fn work(&self, thread: usize) {
        let t = self.threads;
        let mut order = std::iter::once(thread).chain((1..t).map(|k| (thread + k) % t));
        let mut home = order.next();
        let mut job = None;
        let mut stepped = 0;
        while let Some(h) = home {
            let Some(range) = self.spans[h].claim(self.chunk, h != thread) else {
                home = order.next();
                continue;
            };
            // A claim made means the step of this job is in progress and lasts until its
            // environments are counted done below.
            let job =
                *job.get_or_insert_with(|| lock(&self.job).expect("a claimable span has a job"));
            stepped += range.len();
            let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                // SAFETY: the claimed range is this thread's alone (the spans hand each index
                // out once per step) and the caller keeps the buffers until it is done.
                unsafe { job.run(range) }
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
        if stepped > 0 {
            self.done.fetch_add(stepped, Ordering::AcqRel);
        }
    }

    /// A helper: works each new step until none comes for [`HELPER_WAIT`].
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
                    // The caller steps every environment itself if this helper is gone.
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

impl Crew {
    fn new(threads: usize, num_envs: usize) -> Result<Self, BatchError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads - 1)
            .thread_name(|i| format!("searoom-batch-{i}"))
            .build()
            .map_err(|e| argument("threads", format!("cannot start the helpers: {e}")))?;
        let homes = homes(num_envs, threads).collect();
        Ok(Self {
            pid: std::process::id(),
            pool,
            shared: Arc::new(Shared {
                job: Mutex::new(None),
                homes,
                spans: (0..threads).map(|_| Span(AtomicU64::new(0))).collect(),
                chunk: (num_envs / (16 * threads)).clamp(1, MAX_CHUNK),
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

    /// Hands `job` to the crew: the helpers start on it at once.
    ///
    /// # Safety
    /// `job` must point at buffers holding the crew's `num_envs` environments that nothing
    /// else touches until [`Crew::join`] returns.
    unsafe fn start(&self, job: Job) {
        let sh = &self.shared;
        sh.done.store(0, Ordering::Release);
        *lock(&sh.job) = Some(job);
        for (span, &(lo, hi)) in sh.spans.iter().zip(&sh.homes) {
            span.0.store(Span::pack(lo, hi), Ordering::Release);
        }
        let generation = sh.generation.fetch_add(1, Ordering::AcqRel) + 1;
        let running = sh.helpers.load(Ordering::Acquire);
        for thread in (running + 1)..sh.threads {
            sh.helpers.fetch_add(1, Ordering::AcqRel);
            let shared = Arc::clone(sh);
            // A helper seeing this generation as already seen still finds the spans.
            self.pool.spawn(move || shared.helper(thread, generation));
        }
    }

    /// Steps the caller's share of the started job and waits for the rest; re-raises a panic
    /// of any world.
    ///
    /// # Safety
    /// Only after [`Crew::start`], once per start.
    unsafe fn join(&self) -> Option<(usize, SlotError)> {
        let sh = &self.shared;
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
        // Every claim is finished: no thread holds the job any longer.
        *lock(&sh.job) = None;
        if let Some(payload) = lock(&sh.panic).take() {
            std::panic::resume_unwind(payload);
        }
        lock(&sh.failed).take()
    }
}

impl Drop for Crew {
    fn drop(&mut self) {
        self.shared.closed.store(true, Ordering::Release);
    }
}

/// The batch's crew, rebuilt when the process has forked since it was made.
fn crew_for(crew: &mut Option<Crew>, threads: usize, num_envs: usize) -> Result<&Crew, BatchError> {
    let pid = std::process::id();
    if crew.as_ref().is_none_or(|c| c.pid != pid) {
        *crew = Some(Crew::new(threads, num_envs)?);
    }
    Ok(crew.as_ref().expect("crew was just built"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Threads claiming from both ends of every span, as a crew does, hand out each index
    /// exactly once per round.
    #[test]
    fn claims_from_both_ends_hand_out_each_environment_once() {
        let n = 1003;
        let homes = [(0, 500), (500, n)];
        let spans: Vec<Span> = (0..2).map(|_| Span(AtomicU64::new(0))).collect();
        for round in 0..200 {
            for (span, &(lo, hi)) in spans.iter().zip(&homes) {
                span.0.store(Span::pack(lo, hi), Ordering::Release);
            }
            let chunk = 1 + round % 5;
            let claimed: Vec<Vec<usize>> = std::thread::scope(|s| {
                let workers: Vec<_> = (0..2)
                    .map(|t| {
                        let spans = &spans;
                        s.spawn(move || {
                            let mut mine = Vec::new();
                            for h in [t, 1 - t] {
                                while let Some(r) = spans[h].claim(chunk, h != t) {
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

    fn crew_batch(n: usize, threads: usize) -> (Batch, Vec<f32>) {
        let params = crate::FamilyParams {
            n_ships: 3,
            ..Default::default()
        };
        let source = ScenarioSource::parse("multi_ship", &params).unwrap();
        let mut b = Batch::new(
            n,
            EnvConfig::default(),
            ShieldConfig::default(),
            source,
            Autoreset::NextStep,
            threads,
        )
        .unwrap();
        let mut obs = vec![0.0; n * b.observation_len()];
        let seeds: Vec<Option<u64>> = (0..n as u64).map(Some).collect();
        b.reset(&seeds, &mut obs).unwrap();
        (b, obs)
    }

    /// Where the homes split a flag line the step keeps flags and `ended` as words and sets
    /// them after the join: the columns and `ended` are those of a batch that writes them
    /// directly, step by step, across episode ends and shield interventions.
    #[test]
    fn flag_words_give_the_flags_written_directly() {
        assert!(homes_split_flag_lines(64, 2) && homes_split_flag_lines(200, 3));
        assert!(!homes_split_flag_lines(256, 2) && !homes_split_flag_lines(64, 1));
        let n = 64;
        let (mut words, mut obs_w) = crew_batch(n, 2);
        let (mut direct, mut obs_d) = crew_batch(n, 1);
        assert!(!words.flag_words.is_empty() && direct.flag_words.is_empty());
        assert!(words.parallel());
        let (mut ends, mut interventions) = (0, 0);
        for step in 0..1500 {
            let actions: Vec<Action> = (0..n)
                .map(|i| {
                    let x = (i * 7 + step) as f64;
                    Action::Continuous([(x * 0.37).sin(), (x * 0.11).cos()])
                })
                .collect();
            words.step(&actions, &mut obs_w).unwrap();
            direct.step(&actions, &mut obs_d).unwrap();
            assert_eq!(words.ended(), direct.ended(), "step {step}");
            let (w, d) = (words.columns(), direct.columns());
            assert_eq!(w.flag_block(), d.flag_block(), "step {step}");
            for (i, o) in words.outcomes().iter().enumerate() {
                let flag = |c: FlagColumn| w.flag(c)[i];
                assert_eq!(
                    (flag(FlagColumn::Terminated), flag(FlagColumn::Intervened)),
                    o.as_ref()
                        .map_or((false, false), |o| (o.terminated, o.filter.intervened)),
                    "env {i} step {step}"
                );
            }
            ends += words.ended().iter().filter(|&&e| e).count();
            interventions += w
                .flag(FlagColumn::Intervened)
                .iter()
                .filter(|&&f| f)
                .count();
        }
        assert!(
            ends > 0 && interventions > 0,
            "{ends} ends, {interventions} interventions"
        );
    }

    /// An overlapped step is the step: the caller's work in between (here a sleep, as long as
    /// the helper needs for its whole share) changes nothing, serial or on the crew, and the
    /// step is joined even when `finish` does not join it; a panic of `during` still
    /// completes the step, and poisons the batch.
    #[test]
    fn an_overlapped_step_is_the_step_and_a_panic_during_it_poisons() {
        for (n, threads) in [(64, 2), (64, 1), (5, 2)] {
            let (mut a, mut obs_a) = crew_batch(n, threads);
            let (mut b, mut obs_b) = crew_batch(n, threads);
            let actions: Vec<Action> = (0..n)
                .map(|i| Action::Continuous([(i as f64 * 0.37).sin(), (i as f64 * 0.11).cos()]))
                .collect();
            for k in 0..30 {
                a.step(&actions, &mut obs_a).unwrap();
                let sleep = || {
                    if k % 3 == 0 {
                        std::thread::sleep(Duration::from_micros(300));
                    }
                    k
                };
                let (during, joined) = if k % 2 == 0 {
                    b.step_overlapped(&actions, &mut obs_b, sleep, |join| join())
                        .unwrap()
                } else {
                    // Not joined by `finish` (or joined twice): the step is joined all the same.
                    let (during, _) = b
                        .step_overlapped(&actions, &mut obs_b, sleep, |_| ())
                        .unwrap();
                    let twice = |join: &mut (dyn FnMut() -> Result<(), BatchError> + Send)| {
                        join().and_then(|()| join())
                    };
                    a.step(&actions, &mut obs_a).unwrap();
                    let (_, second) = b
                        .step_overlapped(&actions, &mut obs_b, || (), twice)
                        .unwrap();
                    (during, second)
                };
                assert_eq!(during, k);
                assert!(joined.is_ok());
                assert_eq!(obs_a, obs_b, "n {n} threads {threads} step {k}");
                assert_eq!(a.outcomes(), b.outcomes());
            }
            let before: Vec<u64> = b.seeds().collect();
            let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                b.step_overlapped(&actions, &mut obs_b, || panic!("during"), |join| join())
            }));
            assert!(caught.is_err());
            assert_eq!(b.step(&actions, &mut obs_b), Err(BatchError::Poisoned));
            // The abandoned step ran: its episodes moved on.
            a.step(&actions, &mut obs_a).unwrap();
            assert_eq!(obs_a, obs_b, "the abandoned step completed");
            let seeds: Vec<Option<u64>> = before.iter().map(|&s| Some(s)).collect();
            b.reset(&seeds, &mut obs_b).unwrap();
            b.step(&actions, &mut obs_b).unwrap();
        }
    }

    /// A panic in one world on the crew comes back to the caller as that panic, leaves the
    /// batch poisoned until a full reset, and the crew steps on after it.
    #[test]
    fn a_panic_on_the_crew_is_the_callers_and_poisons_the_batch() {
        let n = 64;
        let (mut b, mut obs) = crew_batch(n, 2);
        assert!(b.parallel());
        let hold = vec![Action::Continuous([0.0, 0.0]); n];
        b.step(&hold, &mut obs).unwrap();
        for index in [0, n / 2 + 3, n - 1] {
            b.inject_panic(index);
            let caught =
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| b.step(&hold, &mut obs)));
            let payload = caught.expect_err("the step must panic");
            let message = payload.downcast_ref::<&str>().copied().unwrap_or_default();
            assert!(message.contains("deliberate panic"), "{message:?}");
            assert_eq!(b.step(&hold, &mut obs), Err(BatchError::Poisoned));
            let seeds: Vec<Option<u64>> = (0..n as u64).map(Some).collect();
            b.reset(&seeds, &mut obs).unwrap();
            for _ in 0..5 {
                b.step(&hold, &mut obs).unwrap();
            }
        }
    }
}
