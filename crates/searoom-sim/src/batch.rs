//! A batch of environments stepped together.
//!
//! [`Batch`] owns N shielded environments ([`Env<Shield>`]) built from one configuration and
//! one [`ScenarioSource`]. One [`Batch::step`] reads N actions, steps every environment and
//! writes the N observations into one contiguous `N x obs_len` buffer given by the caller; the
//! per-environment results stay in [`Batch::outcomes`] and [`Batch::ended`].
//!
//! The environments live in a few contiguous parts (four per thread). Above a work threshold a
//! step runs on a crew: the calling thread and `threads - 1` helpers from a rayon pool claim
//! parts, each thread its own parts first (they stay warm in its core's cache), then any left.
//! Helpers keep waiting for the next step for [`HELPER_WAIT`] before they return to the pool:
//! waking a sleeping thread costs tens of microseconds on a virtual machine, as much as
//! stepping a dozen environments, and a caller that stepped every part itself never waits for
//! one. Below the threshold the caller steps every part alone.
//!
//! Autoreset follows Gymnasium's modes ([`Autoreset`]). Episode seeds: environment `i` of
//! `reset(seed)` gets `seed + i`; an autoreset, or a reset naming no seed, continues the
//! environment's own chain with [`next_episode_seed`], exactly as a single environment does,
//! so a batch reproduces N independent environments step for step.
//!
//! Every action is checked before any environment steps, so a bad action leaves the batch as
//! it was. A step interrupted by a panic leaves the batch poisoned until the next full reset.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::env::{Action, ActionKind, Env, EnvConfig, EnvError, StepOutcome};
use crate::scenario::ScenarioError;
use crate::shield::{Shield, ShieldConfig};
use crate::source::{ScenarioSource, next_episode_seed};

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

/// Batches with less work than this (environments times ships and obstacles, about a
/// quarter of a microsecond each) step serially: below it handing parts to a helper costs
/// more than it saves. Measured on 2 cores: with 8 ships and HIVO two threads break even at 8
/// environments (72) and win 1.4 times at 16; with one ship and no shield they lose at 16
/// environments (32) and win 1.2 times at 64 (128).
const PARALLEL_WORK: usize = 128;

/// Parts per thread: enough to even out environments that reset or turn, few enough that a
/// part stays with one core.
const PARTS_PER_THREAD: usize = 4;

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

/// A contiguous run of environments with its own buffers, stepped by one thread at a time.
#[derive(Debug)]
struct Part {
    /// Batch index of the first environment.
    base: usize,
    slots: Vec<Slot>,
    actions: Vec<Action>,
    /// Observations written on a crew step (copied into the caller's buffer after it).
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    outcomes: Vec<Option<StepOutcome>>,
    ended: Vec<bool>,
    source: Arc<ScenarioSource>,
    autoreset: Autoreset,
    obs_len: usize,
    result: Result<(), BatchError>,
}

/// The last step's outcomes of a batch, in environment order.
#[derive(Debug, Clone, Copy)]
pub struct Outcomes<'a> {
    parts: &'a [Part],
    len: usize,
}

impl<'a> Outcomes<'a> {
    /// Number of environments.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the batch is empty (never: a batch holds at least one environment).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The outcome of environment `index` (`None` outside the batch, or where it did not step).
    pub fn get(&self, index: usize) -> Option<&'a StepOutcome> {
        let per = self.parts.first()?.slots.len();
        let part = self.parts.get(index / per)?;
        part.outcomes.get(index % per)?.as_ref()
    }

    /// Every environment's outcome in order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = &'a Option<StepOutcome>> + Clone + 'a {
        OutcomeIter {
            inner: self.parts.iter().flat_map(|p| p.outcomes.iter()),
            left: self.len,
        }
    }
}

impl<'a> std::ops::Index<usize> for Outcomes<'a> {
    type Output = Option<StepOutcome>;

    fn index(&self, index: usize) -> &Option<StepOutcome> {
        let per = self.parts[0].slots.len();
        &self.parts[index / per].outcomes[index % per]
    }
}

#[derive(Clone)]
struct OutcomeIter<I> {
    inner: I,
    left: usize,
}

impl<'a, I: Iterator<Item = &'a Option<StepOutcome>>> Iterator for OutcomeIter<I> {
    type Item = &'a Option<StepOutcome>;

    fn next(&mut self) -> Option<Self::Item> {
        let x = self.inner.next()?;
        self.left -= 1;
        Some(x)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        (self.left, Some(self.left))
    }
}

impl<'a, I: Iterator<Item = &'a Option<StepOutcome>>> ExactSizeIterator for OutcomeIter<I> {}

/// N environments with contiguous outputs (see the module docs).
pub struct Batch {
    parts: Vec<Part>,
    num_envs: usize,
    /// Environments per part (the last part may hold fewer).
    per_part: usize,
    autoreset: Autoreset,
    kind: ActionKind,
    obs_len: usize,
    ended: Vec<bool>,
    final_obs: Vec<f32>,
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
        let source = Arc::new(source);
        let per_part = num_envs.div_ceil(threads * PARTS_PER_THREAD);
        let parts = (0..num_envs)
            .step_by(per_part)
            .map(|base| {
                let len = per_part.min(num_envs - base);
                Part {
                    base,
                    slots: vec![slot.clone(); len],
                    actions: vec![Action::Discrete(0); len],
                    obs: vec![0.0; len * obs_len],
                    final_obs: vec![0.0; len * obs_len],
                    outcomes: vec![None; len],
                    ended: vec![false; len],
                    source: Arc::clone(&source),
                    autoreset,
                    obs_len,
                    result: Ok(()),
                }
            })
            .collect();
        Ok(Self {
            parts,
            num_envs,
            per_part,
            autoreset,
            kind,
            obs_len,
            ended: vec![false; num_envs],
            final_obs: vec![0.0; num_envs * obs_len],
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

    /// Whether steps run on the crew (the work threshold is met, there are two threads or
    /// more and two parts or more); the work estimate is the largest world met since the batch
    /// was built.
    pub fn parallel(&self) -> bool {
        self.num_envs * self.work_per_env >= PARALLEL_WORK
            && self.threads > 1
            && self.parts.len() > 1
    }

    fn slot(&self, index: usize) -> Option<&Slot> {
        self.parts
            .get(index / self.per_part)?
            .slots
            .get(index % self.per_part)
    }

    fn slot_mut(&mut self, index: usize) -> Option<&mut Slot> {
        let per = self.per_part;
        self.parts.get_mut(index / per)?.slots.get_mut(index % per)
    }

    fn slots(&self) -> impl Iterator<Item = &Slot> {
        self.parts.iter().flat_map(|p| p.slots.iter())
    }

    /// Environment `index`.
    pub fn env(&self, index: usize) -> Option<&Env<Shield>> {
        self.slot(index).map(|s| &s.env)
    }

    /// Seed of each environment's present (or last) episode.
    pub fn seeds(&self) -> impl Iterator<Item = u64> + '_ {
        self.slots().map(|s| s.seed)
    }

    /// Makes the next step of environment `index` panic inside the step (on a helper when
    /// its part runs there): the fault injection behind the tests that a panic in one world
    /// is an error for the caller and poisons the batch.
    #[doc(hidden)]
    pub fn inject_panic(&mut self, index: usize) {
        if let Some(slot) = self.slot_mut(index) {
            slot.panic_next = true;
        }
    }

    /// Replaces the scenario source; it applies from the next reset of each environment.
    pub fn set_source(&mut self, source: ScenarioSource) {
        let source = Arc::new(source);
        for part in &mut self.parts {
            part.source = Arc::clone(&source);
        }
    }

    /// The last step's result of each environment: `None` where it did not step (reset by
    /// [`Autoreset::NextStep`]: reward 0, both flags false) or since a reset.
    pub fn outcomes(&self) -> Outcomes<'_> {
        Outcomes {
            parts: &self.parts,
            len: self.num_envs,
        }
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
        for (index, (slot, &seed)) in self.slots().zip(seeds).enumerate() {
            if mask[index] && seed.is_none() && !slot.started {
                return Err(argument(
                    "seeds",
                    format!("environment {index} has never been reset; give it a seed"),
                ));
            }
        }
        let mut work = 0;
        let mut rows = obs_out.chunks_exact_mut(self.obs_len);
        for part in &mut self.parts {
            for (k, (slot, row)) in part.slots.iter_mut().zip(rows.by_ref()).enumerate() {
                let index = part.base + k;
                if !mask[index] {
                    continue;
                }
                let seed = seeds[index].unwrap_or_else(|| next_episode_seed(slot.seed));
                start_episode(slot, &part.source, seed, row).map_err(|e| e.at(index))?;
                work = work.max(slot_work(slot));
                part.outcomes[k] = None;
                part.ended[k] = false;
                self.ended[index] = false;
            }
        }
        self.work_per_env = self.work_per_env.max(work);
        Ok(())
    }

    /// Steps every environment with `actions[i]` and writes the observations into `obs_out`
    /// (`N x obs_len`). Every action is checked first: on a bad one nothing has stepped.
    pub fn step(&mut self, actions: &[Action], obs_out: &mut [f32]) -> Result<(), BatchError> {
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
        for (index, (a, slot)) in actions.iter().zip(self.slots()).enumerate() {
            a.validate(self.kind)
                .map_err(|error| BatchError::Env { index, error })?;
            if self.autoreset == Autoreset::Disabled && slot.env.is_over() {
                return Err(BatchError::Env {
                    index,
                    error: EnvError::EpisodeOver,
                });
            }
        }
        // Cleared by a step that returns: a panic inside leaves the flag set.
        self.poisoned = true;
        if self.parallel() {
            // Helpers cannot borrow the caller's actions: each part gets a copy.
            for part in &mut self.parts {
                let len = part.slots.len();
                part.actions
                    .copy_from_slice(&actions[part.base..part.base + len]);
            }
            let crew = crew_for(&mut self.crew, self.threads, self.parts.len())?;
            crew.step(&mut self.parts)?;
            for part in &self.parts {
                let rows = part.base * self.obs_len..(part.base + part.slots.len()) * self.obs_len;
                obs_out[rows].copy_from_slice(&part.obs);
            }
        } else {
            let mut rows = obs_out.chunks_mut(self.per_part * self.obs_len);
            for (part, acts) in self.parts.iter_mut().zip(actions.chunks(self.per_part)) {
                let obs = rows.next().expect("one chunk per part");
                part.run(Some((acts, obs)));
                std::mem::replace(&mut part.result, Ok(()))?;
            }
        }
        for part in &self.parts {
            let d = self.obs_len;
            for (k, &e) in part.ended.iter().enumerate() {
                let index = part.base + k;
                self.ended[index] = e;
                if e && self.autoreset == Autoreset::SameStep {
                    self.final_obs[index * d..(index + 1) * d]
                        .copy_from_slice(&part.final_obs[k * d..(k + 1) * d]);
                }
            }
        }
        self.poisoned = false;
        Ok(())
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

impl Part {
    /// Steps every environment of the part with the caller's actions, writing the
    /// observations into the caller's rows (`len x obs_len`), or for a crew step (`None`) with
    /// its own copy of the actions into its own buffer; the first error stops the part and is
    /// kept in `result`.
    fn run(&mut self, caller: Option<(&[Action], &mut [f32])>) {
        let Self {
            base,
            slots,
            actions,
            obs,
            final_obs,
            outcomes,
            ended,
            source,
            autoreset,
            obs_len,
            result,
        } = self;
        let (actions, obs) = match caller {
            Some((a, o)) => (a, o),
            None => (&actions[..], &mut obs[..]),
        };
        let rows = obs.chunks_exact_mut(*obs_len);
        let final_rows = final_obs.chunks_exact_mut(*obs_len);
        for (k, ((((slot, &a), row), fin), (out, end))) in slots
            .iter_mut()
            .zip(actions.iter())
            .zip(rows)
            .zip(final_rows)
            .zip(outcomes.iter_mut().zip(ended.iter_mut()))
            .enumerate()
        {
            match step_one(source, *autoreset, slot, a, row, fin) {
                Ok(r) => (*out, *end) = r,
                Err(e) => {
                    *result = Err(e.at(*base + k));
                    return;
                }
            }
        }
    }
}

/// Steps (or, after an ended episode under [`Autoreset::NextStep`], resets) one environment;
/// returns its outcome (none for a reset) and whether its episode ended.
fn step_one(
    source: &ScenarioSource,
    autoreset: Autoreset,
    slot: &mut Slot,
    action: Action,
    row: &mut [f32],
    final_row: &mut [f32],
) -> Result<(Option<StepOutcome>, bool), SlotError> {
    if std::mem::take(&mut slot.panic_next) {
        panic!("deliberate panic in a world (fault injection)");
    }
    if slot.pending_reset {
        let seed = next_episode_seed(slot.seed);
        start_episode(slot, source, seed, row)?;
        return Ok((None, false));
    }
    let outcome = slot.env.step(action, row).map_err(SlotError::Env)?;
    let ended = outcome.terminated || outcome.truncated;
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
    Ok((Some(outcome), ended))
}

/// The threads of a batch's crew steps: the caller and `threads - 1` helpers on a rayon pool.
struct Crew {
    /// The process the pool was made in (a forked child inherits no threads).
    pid: u32,
    pool: rayon::ThreadPool,
    shared: Arc<Shared>,
}

/// What the caller and the helpers share during a step.
struct Shared {
    /// The parts of the step in progress, moved in by the caller and back out after it.
    parts: Vec<Mutex<Option<Part>>>,
    /// Whether part `k` has been taken by a thread this step.
    claimed: Vec<AtomicBool>,
    /// Parts stepped this step.
    done: AtomicUsize,
    /// Bumped once per step, after the parts are in place.
    generation: AtomicU64,
    /// Helper jobs running (waiting or working).
    helpers: AtomicUsize,
    /// Set when the batch is dropped: helpers return at once.
    closed: AtomicBool,
    /// The first panic of a part this step, re-raised in the caller.
    panic: Mutex<Option<Box<dyn std::any::Any + Send>>>,
    threads: usize,
}

impl Shared {
    /// Claims and steps parts, `thread`'s own first, until none is left unclaimed.
    fn work(&self, thread: usize) {
        let n = self.parts.len();
        let home = (thread * PARTS_PER_THREAD..(thread + 1) * PARTS_PER_THREAD).filter(|&k| k < n);
        for k in home.chain(0..n) {
            if self.claimed[k].swap(true, Ordering::AcqRel) {
                continue;
            }
            let taken = lock(&self.parts[k]).take();
            if let Some(mut part) = taken {
                let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    part.run(None);
                }));
                if let Err(payload) = run {
                    lock(&self.panic).get_or_insert(payload);
                }
                *lock(&self.parts[k]) = Some(part);
            }
            self.done.fetch_add(1, Ordering::AcqRel);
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
                    // The caller steps every part itself if it saw this helper as running.
                    self.helpers.fetch_sub(1, Ordering::AcqRel);
                    return;
                }
            }
        }
    }
}

/// Locks a mutex whose data stays consistent across a panic (parts are put back whole).
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl Crew {
    fn new(threads: usize, n_parts: usize) -> Result<Self, BatchError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads - 1)
            .thread_name(|i| format!("searoom-batch-{i}"))
            .build()
            .map_err(|e| argument("threads", format!("cannot start the helpers: {e}")))?;
        Ok(Self {
            pid: std::process::id(),
            pool,
            shared: Arc::new(Shared {
                parts: (0..n_parts).map(|_| Mutex::new(None)).collect(),
                claimed: (0..n_parts).map(|_| AtomicBool::new(true)).collect(),
                done: AtomicUsize::new(0),
                generation: AtomicU64::new(0),
                helpers: AtomicUsize::new(0),
                closed: AtomicBool::new(false),
                panic: Mutex::new(None),
                threads,
            }),
        })
    }

    /// Steps `parts` on the crew and puts them back; re-raises a panic of any part.
    fn step(&self, parts: &mut Vec<Part>) -> Result<(), BatchError> {
        let sh = &self.shared;
        let n = parts.len();
        sh.done.store(0, Ordering::Release);
        for (k, part) in parts.drain(..).enumerate() {
            *lock(&sh.parts[k]) = Some(part);
            sh.claimed[k].store(false, Ordering::Release);
        }
        let generation = sh.generation.fetch_add(1, Ordering::AcqRel) + 1;
        let running = sh.helpers.load(Ordering::Acquire);
        for thread in (running + 1)..sh.threads {
            sh.helpers.fetch_add(1, Ordering::AcqRel);
            let shared = Arc::clone(sh);
            // A helper seeing this generation as already seen still finds the parts.
            self.pool.spawn(move || shared.helper(thread, generation));
        }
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
        parts.extend(
            sh.parts
                .iter()
                .map(|m| lock(m).take().expect("every part is put back")),
        );
        if let Some(payload) = lock(&sh.panic).take() {
            std::panic::resume_unwind(payload);
        }
        for part in parts.iter_mut() {
            std::mem::replace(&mut part.result, Ok(()))?;
        }
        Ok(())
    }
}

impl Drop for Crew {
    fn drop(&mut self) {
        self.shared.closed.store(true, Ordering::Release);
    }
}

/// The batch's crew, rebuilt when the process has forked since it was made.
fn crew_for(crew: &mut Option<Crew>, threads: usize, n_parts: usize) -> Result<&Crew, BatchError> {
    let pid = std::process::id();
    if crew.as_ref().is_none_or(|c| c.pid != pid) {
        *crew = Some(Crew::new(threads, n_parts)?);
    }
    Ok(crew.as_ref().expect("crew was just built"))
}
