//! A batch of environments stepped together.
//!
//! [`Batch`] owns N shielded environments ([`Env<Shield>`]) built from one configuration and
//! one [`ScenarioSource`]. One [`Batch::step`] reads N actions, steps every environment and
//! writes the N observations into one contiguous `N x obs_len` buffer given by the caller; the
//! per-environment results stay in [`Batch::outcomes`] and [`Batch::ended`]. Above a work threshold the environments are split into contiguous chunks
//! stepped on a rayon pool sized to the machine (serial below it: a pool call costs about
//! 10 us, worth it only for batches holding more work than that).
//!
//! Autoreset follows Gymnasium's modes ([`Autoreset`]). Episode seeds: environment `i` of
//! `reset(seed)` gets `seed + i`; an autoreset, or a reset naming no seed, continues the
//! environment's own chain with [`next_episode_seed`], exactly as a single environment does,
//! so a batch reproduces N independent environments step for step.
//!
//! Every action is checked before any environment steps, so a bad action leaves the batch as
//! it was. A step interrupted by a panic leaves the batch poisoned until the next full reset.

use rayon::prelude::*;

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
/// quarter of a microsecond each) step serially. Measured on 2 cores with 8 ships and HIVO:
/// two threads lose to one at 64 environments (about 0.9 times) and win from 256 on (1.5-2
/// times), so the pool starts at about 110 such environments.
const PARALLEL_WORK: usize = 1024;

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
    source: ScenarioSource,
    autoreset: Autoreset,
    kind: ActionKind,
    obs_len: usize,
    outcomes: Vec<Option<StepOutcome>>,
    ended: Vec<bool>,
    final_obs: Vec<f32>,
    work_per_env: usize,
    threads: usize,
    pool: Option<(u32, rayon::ThreadPool)>,
    poisoned: bool,
    ready: bool,
}

impl std::fmt::Debug for Batch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Batch")
            .field("num_envs", &self.slots.len())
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
            source,
            autoreset,
            kind,
            obs_len,
            outcomes: vec![None; num_envs],
            ended: vec![false; num_envs],
            final_obs: vec![0.0; num_envs * obs_len],
            work_per_env: 1,
            threads,
            pool: None,
            poisoned: false,
            ready: false,
        })
    }

    /// Number of environments.
    pub fn num_envs(&self) -> usize {
        self.slots.len()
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

    /// Worker threads used above the work threshold.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Whether steps run on the pool (the work threshold is met and there are two threads or
    /// more); the work estimate is the largest world met since the batch was built.
    pub fn parallel(&self) -> bool {
        self.slots.len() * self.work_per_env >= PARALLEL_WORK && self.threads > 1
    }

    /// Environment `index`.
    pub fn env(&self, index: usize) -> Option<&Env<Shield>> {
        self.slots.get(index).map(|s| &s.env)
    }

    /// Seed of each environment's present (or last) episode.
    pub fn seeds(&self) -> impl ExactSizeIterator<Item = u64> + '_ {
        self.slots.iter().map(|s| s.seed)
    }

    /// Makes the next step of environment `index` panic inside the step (on the pool when the
    /// batch runs there): the fault injection behind the tests that a panic in one world is an
    /// error for the caller and poisons the batch.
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
        let expected = self.slots.len() * self.obs_len;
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
        let mask = vec![true; self.slots.len()];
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
        let n = self.slots.len();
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
        let Self { slots, source, .. } = self;
        for (index, ((slot, &seed), row)) in slots
            .iter_mut()
            .zip(seeds)
            .zip(obs_out.chunks_exact_mut(self.obs_len))
            .enumerate()
        {
            if !mask[index] {
                continue;
            }
            let seed = seed.unwrap_or_else(|| next_episode_seed(slot.seed));
            start_episode(slot, source, seed, row).map_err(|e| e.at(index))?;
            work = work.max(slot_work(slot));
        }
        self.work_per_env = self.work_per_env.max(work);
        for (i, &m) in mask.iter().enumerate() {
            if m {
                self.outcomes[i] = None;
                self.ended[i] = false;
            }
        }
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
        let n = self.slots.len();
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
        // Cleared by a step that returns: a panic inside leaves the flag set.
        self.poisoned = true;
        let chunk = if self.parallel() {
            // A few chunks per thread balance environments that reset or turn.
            n.div_ceil(self.threads * 4)
        } else {
            n
        };
        let ctx = StepContext {
            source: &self.source,
            autoreset: self.autoreset,
            obs_len: self.obs_len,
        };
        let Self {
            slots,
            final_obs,
            outcomes,
            ended,
            pool,
            threads,
            ..
        } = self;
        if chunk >= n {
            ctx.run(slots, actions, obs_out, final_obs, outcomes, ended, 0)?;
        } else {
            let obs_len = ctx.obs_len;
            pool_for(pool, *threads)?.install(|| {
                slots
                    .par_chunks_mut(chunk)
                    .zip(actions.par_chunks(chunk))
                    .zip(obs_out.par_chunks_mut(chunk * obs_len))
                    .zip(final_obs.par_chunks_mut(chunk * obs_len))
                    .zip(outcomes.par_chunks_mut(chunk))
                    .zip(ended.par_chunks_mut(chunk))
                    .enumerate()
                    .try_for_each(|(c, (((((s, a), o), f), out), en))| {
                        ctx.run(s, a, o, f, out, en, c * chunk)
                    })
            })?;
        }
        self.poisoned = false;
        Ok(())
    }
}

/// What a chunk of environments needs besides its own slots.
struct StepContext<'a> {
    source: &'a ScenarioSource,
    autoreset: Autoreset,
    obs_len: usize,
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

impl StepContext<'_> {
    /// Steps a contiguous run of environments, the first being batch index `base`.
    #[allow(clippy::too_many_arguments)] // the parallel chunks of each buffer
    fn run(
        &self,
        slots: &mut [Slot],
        actions: &[Action],
        obs: &mut [f32],
        final_obs: &mut [f32],
        outcomes: &mut [Option<StepOutcome>],
        ended: &mut [bool],
        base: usize,
    ) -> Result<(), BatchError> {
        let rows = obs.chunks_exact_mut(self.obs_len);
        let final_rows = final_obs.chunks_exact_mut(self.obs_len);
        for (k, ((((slot, &a), row), fin), (out, end))) in slots
            .iter_mut()
            .zip(actions)
            .zip(rows)
            .zip(final_rows)
            .zip(outcomes.iter_mut().zip(ended.iter_mut()))
            .enumerate()
        {
            (*out, *end) = self
                .step_one(slot, a, row, fin)
                .map_err(|e| e.at(base + k))?;
        }
        Ok(())
    }

    /// Steps (or, after an ended episode under [`Autoreset::NextStep`], resets) one
    /// environment; returns its outcome (none for a reset) and whether its episode ended.
    fn step_one(
        &self,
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
            start_episode(slot, self.source, seed, row)?;
            return Ok((None, false));
        }
        let outcome = slot.env.step(action, row).map_err(SlotError::Env)?;
        let ended = outcome.terminated || outcome.truncated;
        if ended {
            match self.autoreset {
                Autoreset::NextStep => slot.pending_reset = true,
                Autoreset::SameStep => {
                    final_row.copy_from_slice(row);
                    let seed = next_episode_seed(slot.seed);
                    start_episode(slot, self.source, seed, row)?;
                }
                Autoreset::Disabled => {}
            }
        }
        Ok((Some(outcome), ended))
    }
}

/// The batch's pool, rebuilt when the process has forked since it was made (a forked child
/// inherits no worker threads).
fn pool_for(
    pool: &mut Option<(u32, rayon::ThreadPool)>,
    threads: usize,
) -> Result<&rayon::ThreadPool, BatchError> {
    let pid = std::process::id();
    if pool.as_ref().is_none_or(|(p, _)| *p != pid) {
        let built = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("searoom-batch-{i}"))
            .build()
            .map_err(|e| argument("threads", format!("cannot start the pool: {e}")))?;
        *pool = Some((pid, built));
    }
    Ok(&pool.as_ref().expect("pool was just built").1)
}
