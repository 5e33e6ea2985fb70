//! A batch of environments stepped together.
//!
//! [`Batch`] owns N shielded environments ([`Env<Shield>`]) built from one configuration and
//! one [`ScenarioSource`]. One [`Batch::step`] reads N actions, steps every environment and
//! writes the N observations into one contiguous `N x obs_len` buffer given by the caller; the
//! per-environment results stay in [`Batch::outcomes`] and [`Batch::ended`].
//!
//! Above a work threshold a step runs on the pool's threads (the caller and `threads - 1`
//! helpers): every thread writes its environments' observations, outcomes and flags straight
//! into the batch's buffers and the caller's observation buffer (raw views that the step keeps
//! borrowed; each index is claimed by one thread). Below the threshold the caller steps every
//! environment alone.
//!
//! Autoreset follows Gymnasium's modes ([`Autoreset`]). Episode seeds: environment `i` of
//! `reset(seed)` gets `seed + i`; an autoreset, or a reset naming no seed, continues the
//! environment's own chain with [`next_episode_seed`], exactly as a single environment does,
//! so a batch reproduces N independent environments step for step.
//!
//! Every action is checked before any environment steps, so a bad action leaves the batch as
//! it was. A step interrupted by a panic leaves the batch poisoned until the next full reset.

//!
//! Uses `env`, `shield`, `scenario` (the source) and what they use; nothing uses `batch` but
//! the crate root.

#[allow(unsafe_code)] // the pool's writes into the columns (see `ColumnWriter`)
pub mod columns;
#[allow(unsafe_code)] // raw views of one step's buffers, shared by the pool's threads
mod pool;

pub use pool::HELPER_WAIT;

use crate::batch::columns::{FlagColumn, OutcomeColumns, Row};
use crate::env::{Action, ActionKind, Env, EnvConfig, EnvError, StepOutcome};
use crate::scenario::ScenarioError;
use crate::scenario::source::{ScenarioSource, next_episode_seed};
use crate::shield::{Shield, ShieldConfig};
use pool::{StepViews, Stepping, WorkerPool, homes};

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

/// Batches with less work than this (environments times ships and obstacles) step serially:
/// below it handing environments to a helper costs more than it saves (the `batch` bench's
/// small groups measure the break-even).
const PARALLEL_WORK: usize = 128;

/// Environments per cache line of a flag column (one byte each). When the pool's homes split
/// such a line, both threads would write it for every environment they step (at N = 64 on
/// two threads, every flag column is one line): the step then keeps each environment's flags
/// in a word of its own and sets the columns after the join (measured by the
/// `batch_throughput` example at N = 64). At N = 256 the homes split on line boundaries, and
/// the flags are written directly.
const FLAG_LINE: usize = 64;

/// Whether some boundary between the pool's homes falls inside a line of a flag column.
fn homes_split_flag_lines(num_envs: usize, threads: usize) -> bool {
    homes(num_envs, threads).any(|(start, _)| start % FLAG_LINE != 0)
}

// Bit 63 of a flag word is `ended`: the flags must leave it free.
const _: () = assert!(FlagColumn::COUNT < 63);

#[derive(Debug, Clone)]
struct Slot {
    env: Env<Shield>,
    /// Seed of the present (or last) episode.
    seed: u64,
    /// Whether an episode has started since the batch was built.
    started: bool,
    /// [`Autoreset::NextStep`]: the episode ended last step; this step resets.
    pending_reset: bool,
    /// The next step of this environment panics (fault injection).
    #[cfg(feature = "fault-injection")]
    panic_next: bool,
}

/// N environments with contiguous outputs (see the module docs).
pub struct Batch {
    slots: Vec<Slot>,
    outcomes: Vec<Option<StepOutcome>>,
    columns: OutcomeColumns,
    ended: Vec<bool>,
    /// Per environment, the step's flag columns as bits and `ended` as bit 63, when the
    /// pool's homes would split a cache line of the flag columns (see [`FLAG_LINE`]); empty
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
    pool: Option<WorkerPool<StepViews>>,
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
    /// `source`; `threads = 0` sizes the pool to the machine's cores. Call [`Batch::reset`]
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
            #[cfg(feature = "fault-injection")]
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
            pool: None,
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

    /// Whether steps run on the pool (the work threshold is met and there are two threads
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
    #[cfg(feature = "fault-injection")]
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

    /// Starts a step: checks every action, sets the pool going (above the work threshold) and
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
        Stepping::start(self, actions, obs_out)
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
    #[cfg(feature = "fault-injection")]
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

#[cfg(test)]
mod tests;
