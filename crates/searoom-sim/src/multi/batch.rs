//! [`MultiBatch`]: W multi-agent worlds of K agents stepped together as `W x K` slots (slot
//! `w K + i` is agent `i` of world `w`), for one policy shared by every vessel.
//!
//! Slots follow the convention of PettingZoo's `black_death` wrapper as SuperSuit's
//! `pettingzoo_env_to_vec_env_v1` and `concat_vec_envs_v1` chain it, so that the two are
//! equal slot for slot:
//! - a slot whose agent is present at the start of a step gets that agent's observation and
//!   reward, and is never done on its own (also in the step its agent leaves);
//! - a slot whose agent has left gets a zero observation and reward 0;
//! - once a world's episode is over (every agent has left, or the time limit truncated it),
//!   its next step is its closing step: actions ignored, every slot done with reward 0 and a
//!   zero terminal observation, and the world resets at once (stable-baselines3's same-step
//!   autoreset) with the next seed of its chain.
//!
//! Seeds: world `w` of `reset(seed)` gets `seed + w`; an autoreset, or a reset naming no seed,
//! continues the world's chain with [`next_episode_seed`], as a single environment does.
//!
//! Worlds step on a pool of threads (the caller's rayon pool is not used) above a small
//! amount of work; every action is checked before any world steps, so a bad action leaves the
//! batch as it was. Nothing allocates in a step.

use rayon::prelude::*;

use super::{MultiEnv, MultiError, MultiSource};
use crate::env::{Action, EnvConfig, StepOutcome};
use crate::scenario::source::next_episode_seed;
use crate::shield::ShieldConfig;

/// Most slots (worlds times agents) in one batch.
pub const MAX_SLOTS: usize = 1 << 14;

/// Most learning ships seen in all of a batch's worlds (worlds times agents squared: each
/// agent's world holds every agent), which bounds its memory (a few hundred MiB).
pub const MAX_VIEWS: usize = 1 << 20;

/// Agents below which a step runs on the calling thread alone.
const PARALLEL_AGENTS: usize = 32;

/// One world's part of a step: its index, itself, its observation rows, rewards and dones.
type WorldItem<'a> = (
    usize,
    (
        (&'a mut Slotted, &'a mut [f32]),
        (&'a mut [f32], &'a mut [bool]),
    ),
);

/// One world with its slots' state.
#[derive(Debug, Clone)]
struct Slotted {
    env: MultiEnv,
    seed: u64,
    /// The world's episode is over: the next step closes it.
    closing: bool,
    /// The last step was its closing step.
    closed: bool,
    outcomes: Vec<Option<StepOutcome>>,
    error: Option<MultiError>,
}

/// W multi-agent worlds as `W x K` slots (see the module docs).
pub struct MultiBatch {
    worlds: Vec<Slotted>,
    source: MultiSource,
    n_agents: usize,
    obs_len: usize,
    rewards: Vec<f32>,
    dones: Vec<bool>,
    /// Per world: this step was its closing step (its slots' terminal observations are zeros).
    closed: Vec<bool>,
    actions: Vec<Action>,
    pool: Option<(u32, rayon::ThreadPool)>,
    threads: usize,
    ready: bool,
}

impl MultiBatch {
    /// `n_worlds` worlds of `source`'s scenarios with `n_agents` agents each, every agent behind
    /// a shield of `shield`; steps on `threads` threads.
    pub fn new(
        config: EnvConfig,
        shield: ShieldConfig,
        source: MultiSource,
        n_worlds: usize,
        n_agents: usize,
        threads: usize,
    ) -> Result<Self, MultiError> {
        let slots = n_worlds.saturating_mul(n_agents);
        let views = slots.saturating_mul(n_agents);
        if n_worlds == 0 || slots > MAX_SLOTS || views > MAX_VIEWS {
            return Err(MultiError::Argument {
                field: "n_worlds",
                reason: format!(
                    "must be at least 1, with worlds x agents at most {MAX_SLOTS} and worlds x \
                     agents x agents at most {MAX_VIEWS}; found {n_worlds} x {n_agents}"
                ),
            });
        }
        if !(1..=crate::batch::MAX_THREADS).contains(&threads) {
            return Err(MultiError::Argument {
                field: "threads",
                reason: format!(
                    "must be in 1..={}, found {threads}",
                    crate::batch::MAX_THREADS
                ),
            });
        }
        let env = MultiEnv::new(config, shield, n_agents)?;
        let obs_len = env.observation_len();
        let world = Slotted {
            env,
            seed: 0,
            closing: false,
            closed: false,
            outcomes: vec![None; n_agents],
            error: None,
        };
        Ok(Self {
            worlds: vec![world; n_worlds],
            source,
            n_agents,
            obs_len,
            rewards: vec![0.0; slots],
            dones: vec![false; slots],
            closed: vec![false; n_worlds],
            actions: Vec::with_capacity(slots),
            pool: None,
            threads,
            ready: false,
        })
    }

    /// Number of slots (worlds times agents).
    pub fn n_slots(&self) -> usize {
        self.worlds.len() * self.n_agents
    }

    /// Number of worlds.
    pub fn n_worlds(&self) -> usize {
        self.worlds.len()
    }

    /// Agents per world.
    pub fn n_agents(&self) -> usize {
        self.n_agents
    }

    /// One slot's observation length.
    pub fn observation_len(&self) -> usize {
        self.obs_len
    }

    /// World `w`.
    pub fn world(&self, w: usize) -> &MultiEnv {
        &self.worlds[w].env
    }

    /// The last step's rewards per slot.
    pub fn rewards(&self) -> &[f32] {
        &self.rewards
    }

    /// The last step's done flags per slot.
    pub fn dones(&self) -> &[bool] {
        &self.dones
    }

    /// Per world: the last step closed it (and it reset).
    pub fn closed(&self) -> &[bool] {
        &self.closed
    }

    /// The last step's outcome of slot `slot` (`None` for an agent that was not present).
    pub fn outcome(&self, slot: usize) -> Option<&StepOutcome> {
        self.worlds[slot / self.n_agents].outcomes[slot % self.n_agents].as_ref()
    }

    /// The seed of world `w`'s present episode.
    pub fn seed(&self, w: usize) -> u64 {
        self.worlds[w].seed
    }

    /// The pool, built on first use and again in a forked child (which inherits no threads).
    fn ensure_pool(&mut self) -> Result<(), MultiError> {
        let pid = std::process::id();
        if self.pool.as_ref().is_none_or(|(p, _)| *p != pid) {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(self.threads)
                .build()
                .map_err(|e| MultiError::Argument {
                    field: "threads",
                    reason: e.to_string(),
                })?;
            self.pool = Some((pid, pool));
        }
        Ok(())
    }

    fn check_obs(&self, obs_out: &[f32]) -> Result<(), MultiError> {
        let expected = self.n_slots() * self.obs_len;
        if obs_out.len() != expected {
            return Err(MultiError::Argument {
                field: "obs_out",
                reason: format!("holds {} values, expected {expected}", obs_out.len()),
            });
        }
        Ok(())
    }

    /// Resets every world (world `w` with `seed + w`, or its chain's next seed when `seed` is
    /// `None`) and writes the first observations.
    pub fn reset(&mut self, seed: Option<u64>, obs_out: &mut [f32]) -> Result<(), MultiError> {
        self.check_obs(obs_out)?;
        self.ready = false;
        let chunk = self.n_agents * self.obs_len;
        for (w, (world, rows)) in self
            .worlds
            .iter_mut()
            .zip(obs_out.chunks_exact_mut(chunk))
            .enumerate()
        {
            world.seed = match seed {
                Some(s) => s.wrapping_add(w as u64),
                None => next_episode_seed(world.seed),
            };
            let scenario = self.source.scenario(world.seed)?;
            world.env.reset(&scenario, world.seed, rows)?;
            world.closing = false;
            world.outcomes.fill(None);
        }
        self.rewards.fill(0.0);
        self.dones.fill(false);
        self.closed.fill(false);
        self.ready = true;
        Ok(())
    }

    /// Steps every world with `actions` (one per slot; those of absent agents and closing
    /// worlds are ignored) and writes the next observations; see the module docs.
    pub fn step(&mut self, actions: &[Action], obs_out: &mut [f32]) -> Result<(), MultiError> {
        if !self.ready {
            return Err(MultiError::Argument {
                field: "reset",
                reason: "call reset before step (or after a failed step)".into(),
            });
        }
        self.check_obs(obs_out)?;
        if actions.len() != self.n_slots() {
            return Err(MultiError::Argument {
                field: "actions",
                reason: format!(
                    "holds {} actions, expected {}",
                    actions.len(),
                    self.n_slots()
                ),
            });
        }
        let (k, obs_len) = (self.n_agents, self.obs_len);
        for (w, world) in self.worlds.iter_mut().enumerate() {
            if !world.closing {
                let rows = &obs_out[w * k * obs_len..(w + 1) * k * obs_len];
                world
                    .env
                    .check_actions(&actions[w * k..(w + 1) * k], rows)
                    .map_err(|e| in_world(w, k, e))?;
            }
        }
        let parallel = self.threads > 1 && self.worlds.len() * k >= PARALLEL_AGENTS;
        if parallel {
            self.ensure_pool()?;
        }
        self.ready = false;
        let source = &self.source;
        let run = |(_, ((world, rows), (rewards, dones))): WorldItem<'_>| {
            step_world(world, source, rows, rewards, dones);
        };
        let items = self
            .worlds
            .par_iter_mut()
            .zip(obs_out.par_chunks_exact_mut(k * obs_len))
            .zip(
                self.rewards
                    .par_chunks_exact_mut(k)
                    .zip(self.dones.par_chunks_exact_mut(k)),
            )
            .enumerate();
        let pool = self.pool.as_ref().filter(|_| parallel).map(|(_, p)| p);
        if let Some(pool) = pool {
            pool.install(|| items.with_min_len(2).for_each(run));
        } else {
            items.for_each(run);
        }
        for (w, world) in self.worlds.iter_mut().enumerate() {
            self.closed[w] = world.closed;
            if let Some(e) = world.error.take() {
                return Err(in_world(w, k, e));
            }
        }
        self.ready = true;
        Ok(())
    }

    /// [`MultiBatch::step`] with actions from a flat buffer: `2` values per slot (continuous)
    /// or one index per slot (discrete), read into a reused buffer.
    pub fn step_flat(
        &mut self,
        continuous: Option<&[f64]>,
        discrete: Option<&[i64]>,
        obs_out: &mut [f32],
    ) -> Result<(), MultiError> {
        let mut actions = std::mem::take(&mut self.actions);
        actions.clear();
        let bad = |reason: String| MultiError::Argument {
            field: "actions",
            reason,
        };
        match (continuous, discrete) {
            (Some(c), None) if c.len() == 2 * self.n_slots() => {
                actions.extend(c.chunks_exact(2).map(|a| Action::Continuous([a[0], a[1]])));
            }
            (None, Some(d)) if d.len() == self.n_slots() => {
                for &i in d {
                    let i = usize::try_from(i)
                        .map_err(|_| bad(format!("discrete action {i} is negative")));
                    match i {
                        Ok(i) => actions.push(Action::Discrete(i)),
                        Err(e) => {
                            self.actions = actions;
                            return Err(e);
                        }
                    }
                }
            }
            _ => {
                self.actions = actions;
                return Err(bad(format!(
                    "expected one action per slot ({})",
                    self.n_slots()
                )));
            }
        }
        let r = self.step(&actions, obs_out);
        self.actions = actions;
        r
    }
}

/// An agent's error as its slot's.
fn in_world(w: usize, k: usize, e: MultiError) -> MultiError {
    match e {
        MultiError::Agent { agent, error } => MultiError::Agent {
            agent: w * k + agent,
            error,
        },
        other => other,
    }
}

fn step_world(
    world: &mut Slotted,
    source: &MultiSource,
    rows: &mut [f32],
    rewards: &mut [f32],
    dones: &mut [bool],
) {
    rewards.fill(0.0);
    world.closed = world.closing;
    if world.closing {
        dones.fill(true);
        world.outcomes.fill(None);
        world.seed = next_episode_seed(world.seed);
        let reset = source
            .scenario(world.seed)
            .map_err(MultiError::from)
            .and_then(|s| world.env.reset(&s, world.seed, rows));
        world.closing = false;
        if let Err(e) = reset {
            world.error = Some(e);
        }
        return;
    }
    dones.fill(false);
    if let Err(e) = world.env.step_checked(rows, &mut world.outcomes) {
        world.error = Some(e);
        return;
    }
    for (r, o) in rewards.iter_mut().zip(&world.outcomes) {
        if let Some(o) = o {
            *r = o.reward as f32;
        }
    }
    world.closing = world.env.is_over();
}
