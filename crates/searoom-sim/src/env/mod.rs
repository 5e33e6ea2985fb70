//! The environment core: action mapping, the velocity-filter seam, observation, reward terms,
//! cost, termination and truncation, the per-step report and the true-state export. The
//! Gymnasium wrapper is a thin layer over [`Env`].
//!
//! One step: action -> commanded velocity inside own ship's VCS ([`Env::vcs`], over ground) ->
//! [`VelocityFilter::filter`] (the safety shield, or [`Unshielded`]) -> [`World::step_velocity`]
//! with the executed velocity -> reward terms, cost and flags ([`crate::env::reward`]) -> the next
//! observation ([`crate::env::observation`]) written into the caller's buffer.
//!
//! Actions:
//! - continuous `[a_speed, a_heading]`, each in `[-1, 1]`: speed through the water
//!   `0.5 ((1 - a_speed) lo + (1 + a_speed) hi)` over the VCS speed range `[lo, hi]`, heading
//!   `mid + a_heading * half_width` about the VCS sector's middle heading (ENU, so
//!   `a_heading = +1` is the port (counter-clockwise) edge, `-1` the starboard edge); the
//!   velocity over ground adds the drift (the VCS centre). `±1` hit the VCS corners exactly.
//! - discrete: the manoeuvres of [`DISCRETE_ACTIONS`], relative to holding the present speed
//!   and heading (each clamped into the VCS).
//!
//! Out-of-range or non-finite actions are errors, never clipped.
//!
//! Episode end: `terminated` on a collision (unless [`EnvConfig::terminate_on_collision`] is
//! off), the goal or leaving the bounds; `truncated` at the time limit when not terminated.
//! Stepping before [`Env::reset`] or after the end is an error.
//!
//! Nothing allocates in [`Env::step`]; [`Env::reset`] builds the world and sizes the buffers.
//!
//! Here: the configuration, the errors, [`Env`] and the orchestration of one step. Beside it:
//! `action` (action spaces), `filter` (the filter seam), `outcome` (what a step reports),
//! [`observation`] (layout and writer), [`reward`] (terms and weights), `scoring` (the step's
//! terms and the COLREG memory), `state` (the true-state export). Uses `world`, `shield`, `scenario`, `traffic`, `colreg`, `vessel`
//! and the shared files; only `batch` and the crate root use `env`.

mod action;
mod filter;
pub mod observation;
mod outcome;
pub mod reward;
mod scoring;
mod state;

pub use action::{
    Action, ActionKind, DISCRETE_ACTIONS, Manoeuvre, continuous_velocity, discrete_velocity,
};
pub use filter::{
    ContactDisc, FilterInput, FilterReport, StaticDisc, Unshielded, VelocityFilter,
    min_ttc_unshielded,
};
pub use outcome::{EventSummary, StepOutcome};
use outcome::{min_clearance, min_dcpa};
use scoring::ColregMemory;
pub use state::EnvState;

use std::fmt;

use serde::{Deserialize, Serialize};

use searoom_geometry::Vcs;

use crate::Vec2;
use crate::bounds::{MAX_RANGE, MIN_SENSING_RANGE};
use crate::colreg::Encounter;
use crate::colreg::audit::{AuditConfig, ShipSize, StreamAudit};
use crate::env::observation::{Candidate, observation_len};
use crate::env::reward::{ColregRewardConfig, RewardWeights};
use crate::error::SimError;
use crate::scenario::{Scenario, ScenarioError};
use crate::traffic::BehaviourKind;
use crate::world::{ShipRole, World};

/// Largest number of observation slots.
pub const MAX_K: usize = 1024;

/// Environment parameters; every field has a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvConfig {
    /// Obstacle slots `K` in the observation (at most [`MAX_K`]). Default 8.
    pub k_obstacles: usize,
    /// Obstacles farther than this from own ship are not observed, and it is the observation's
    /// distance scale (m, in `[MIN_SENSING_RANGE, MAX_RANGE]`). `None` (the default): the scenario's `colreg.release_range`,
    /// beyond which a pair counts as clear: 1000 m at USV scale, 5 NM for the large-ship
    /// families.
    pub sensing_range: Option<f64>,
    /// Continuous (default) or discrete actions.
    pub action: ActionKind,
    /// End the episode on a collision. Default true.
    pub terminate_on_collision: bool,
    /// Reward weights.
    pub rewards: RewardWeights,
    /// Thresholds of the COLREG reward terms.
    pub colreg_rewards: ColregRewardConfig,
    /// The encounter audit that the `encounter` reward term judges by (the defaults of
    /// `searoom.colregs`).
    pub audit: AuditConfig,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            k_obstacles: 8,
            sensing_range: None,
            action: ActionKind::Continuous,
            terminate_on_collision: true,
            rewards: RewardWeights::default(),
            colreg_rewards: ColregRewardConfig::default(),
            audit: AuditConfig::default(),
        }
    }
}

impl EnvConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), EnvError> {
        if self.k_obstacles > MAX_K {
            return Err(EnvError::Config(SimError::Invalid {
                field: "k_obstacles",
                reason: "must be at most 1024",
            }));
        }
        if self
            .sensing_range
            .is_some_and(|r| !(MIN_SENSING_RANGE..=MAX_RANGE).contains(&r))
        {
            return Err(EnvError::Config(SimError::Invalid {
                field: "sensing_range",
                reason: "must be in [1, 1e8] m",
            }));
        }
        self.rewards.validate().map_err(EnvError::Config)?;
        self.colreg_rewards.validate().map_err(EnvError::Config)?;
        self.audit.validate().map_err(EnvError::Config)
    }

    /// Length of the observation.
    pub fn observation_len(&self) -> usize {
        observation_len(self.k_obstacles)
    }
}

/// Why the environment rejected a call.
#[derive(Debug, Clone, PartialEq)]
pub enum EnvError {
    /// `step` or `state` before any `reset`.
    NotReset,
    /// `step` after the episode terminated or was truncated.
    EpisodeOver,
    /// The action's kind is not the configured one.
    WrongActionKind {
        /// The configured kind.
        expected: ActionKind,
    },
    /// A continuous action component is NaN or infinite.
    NonFiniteAction {
        /// Component (0 speed, 1 heading).
        index: usize,
    },
    /// A continuous action component is outside `[-1, 1]`.
    ActionOutOfRange {
        /// Component (0 speed, 1 heading).
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A discrete action is not an index of [`DISCRETE_ACTIONS`].
    UnknownDiscreteAction {
        /// The index given.
        index: usize,
    },
    /// The observation buffer has the wrong length.
    ObservationLength {
        /// [`EnvConfig::observation_len`].
        expected: usize,
        /// The buffer's length.
        found: usize,
    },
    /// A configuration field is invalid.
    Config(SimError),
    /// The scenario could not be built into a world.
    Scenario(ScenarioError),
    /// The simulation or the filter rejected a derived value.
    Sim(SimError),
}

impl fmt::Display for EnvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EnvError::NotReset => write!(f, "call reset before step"),
            EnvError::EpisodeOver => {
                write!(
                    f,
                    "the episode has ended (terminated or truncated); call reset"
                )
            }
            EnvError::WrongActionKind { expected } => {
                write!(f, "this environment takes {expected:?} actions")
            }
            EnvError::NonFiniteAction { index } => {
                write!(f, "action[{index}] is NaN or infinite")
            }
            EnvError::ActionOutOfRange { index, value } => {
                write!(f, "action[{index}] = {value} is outside [-1, 1]")
            }
            EnvError::UnknownDiscreteAction { index } => write!(
                f,
                "discrete action {index} is not in 0..{}",
                DISCRETE_ACTIONS.len()
            ),
            EnvError::ObservationLength { expected, found } => write!(
                f,
                "observation buffer holds {found} values, expected {expected}"
            ),
            EnvError::Config(e) => write!(f, "config: {e}"),
            EnvError::Scenario(e) => write!(f, "scenario: {e}"),
            EnvError::Sim(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for EnvError {}

impl From<ScenarioError> for EnvError {
    fn from(e: ScenarioError) -> Self {
        EnvError::Scenario(e)
    }
}

impl From<SimError> for EnvError {
    fn from(e: SimError) -> Self {
        EnvError::Sim(e)
    }
}

/// Codes of [`EnvState::ship_role`], by index.
pub const SHIP_ROLE_NAMES: [&str; 9] = [
    "own",
    "constant_velocity",
    "waypoints",
    "colreg",
    "ignore",
    "wrong_way",
    "anchored",
    "rogue",
    "agent",
];

fn role_code(role: ShipRole) -> u8 {
    match role {
        ShipRole::Own => 0,
        ShipRole::Agent => 8,
        ShipRole::Target(k) => match k {
            BehaviourKind::ConstantVelocity => 1,
            BehaviourKind::Waypoints => 2,
            BehaviourKind::Colreg => 3,
            BehaviourKind::Ignore => 4,
            BehaviourKind::WrongWay => 5,
            BehaviourKind::Anchored => 6,
            BehaviourKind::Rogue => 7,
        },
    }
}

/// Code of an encounter: its index in [`Encounter::ALL`] (0 none).
pub fn encounter_code(e: Encounter) -> u8 {
    Encounter::ALL.iter().position(|&x| x == e).unwrap_or(0) as u8
}

/// What [`Env::plan`] hands to [`Env::conclude`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Planned {
    commanded: Vec2,
    pub(crate) report: FilterReport,
    before: crate::VesselState,
    goal_before: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Status {
    NotReset,
    Running,
    Over,
}

/// One environment. `F` is the velocity filter (the shield's place).
#[derive(Debug, Clone)]
pub struct Env<F: VelocityFilter = Unshielded> {
    config: EnvConfig,
    filter: F,
    world: Option<World>,
    status: Status,
    /// Own VCS for the coming interval (refreshed with each observation).
    vcs: Option<Vcs>,
    initial_goal_distance: f64,
    /// The sensing range of the episode (m).
    range: f64,
    prev_commanded: Vec2,
    memory: ColregMemory,
    /// Own ship's encounters judged as the episode goes, for the `encounter` term.
    audit: Option<StreamAudit>,
    contacts: Vec<ContactDisc>,
    roles: Vec<Option<Encounter>>,
    statics: Vec<StaticDisc>,
    candidates: Vec<Candidate>,
    /// The candidates' danger ranks ([`Candidate::danger_rank`]), the shown ones first in
    /// order; the low 32 bits are the candidate's position.
    ranked: Vec<u128>,
    /// Per scenario obstacle: its most dangerous disc in range (TTC, gap, disc index).
    best_static: Vec<Option<(f64, f64, usize)>>,
}

impl<F: VelocityFilter> Env<F> {
    /// An environment with a validated configuration; call [`Env::reset`] before stepping.
    pub fn new(config: EnvConfig, filter: F) -> Result<Self, EnvError> {
        config.validate()?;
        Ok(Self {
            config,
            filter,
            world: None,
            status: Status::NotReset,
            vcs: None,
            initial_goal_distance: 1.0,
            range: 1.0,
            prev_commanded: Vec2::zeros(),
            memory: ColregMemory::default(),
            audit: None,
            contacts: Vec::new(),
            roles: Vec::new(),
            statics: Vec::new(),
            candidates: Vec::new(),
            ranked: Vec::new(),
            best_static: Vec::new(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// Observation length.
    pub fn observation_len(&self) -> usize {
        self.config.observation_len()
    }

    /// The filter.
    pub fn filter(&self) -> &F {
        &self.filter
    }

    /// The filter, to reconfigure it between episodes.
    pub fn filter_mut(&mut self) -> &mut F {
        &mut self.filter
    }

    /// The sensing range of the present episode (m).
    pub fn sensing_range(&self) -> f64 {
        self.range
    }

    /// The world of the present episode.
    pub fn world(&self) -> Option<&World> {
        self.world.as_ref()
    }

    /// The world, for a multi-agent world to move it between [`Env::plan`] and
    /// [`Env::conclude`].
    pub(crate) fn world_mut(&mut self) -> Option<&mut World> {
        self.world.as_mut()
    }

    /// Own VCS for the coming interval (over ground), which the next action maps into.
    pub fn vcs(&self) -> Option<&Vcs> {
        self.vcs.as_ref()
    }

    /// Whether the episode has ended (or none has begun).
    pub fn is_over(&self) -> bool {
        self.status != Status::Running
    }

    /// Starts an episode of `scenario` (the seed fixes disturbance and sensor noise) and writes
    /// the first observation into `obs_out`.
    pub fn reset(
        &mut self,
        scenario: &Scenario,
        seed: u64,
        obs_out: &mut [f32],
    ) -> Result<(), EnvError> {
        // A failed reset leaves no episode to step.
        self.status = Status::NotReset;
        self.check_obs(obs_out)?;
        if !scenario.agents.is_empty() {
            // Its other learning ships would have no policy here.
            return Err(EnvError::Scenario(ScenarioError::new(
                "agents",
                "a single-agent environment takes no further learning ships; step this \
                 scenario in a multi-agent environment",
            )));
        }
        let world = World::new(scenario, seed)?;
        self.reset_with_world(world, obs_out)
    }

    /// [`Env::reset`] with a world already built (a multi-agent world seen from one agent).
    pub(crate) fn reset_with_world(
        &mut self,
        world: World,
        obs_out: &mut [f32],
    ) -> Result<(), EnvError> {
        self.status = Status::NotReset;
        self.check_obs(obs_out)?;
        let range = self
            .config
            .sensing_range
            .unwrap_or(world.colreg().release_range);
        if !(MIN_SENSING_RANGE..=MAX_RANGE).contains(&range) {
            return Err(EnvError::Config(SimError::Invalid {
                field: "sensing_range",
                reason: "must be in [1, 1e8] m; the scenario's colreg.release_range is not",
            }));
        }
        self.range = range;
        let n_targets = world.targets().len();
        let n_obstacles = world.obstacles().len();
        let n_discs = world.obstacles().shield_disc_count();
        // Cleared, then reserved: capacity kept from earlier episodes is reused.
        self.contacts.clear();
        self.contacts.reserve(n_targets);
        self.roles.clear();
        self.roles.reserve(n_targets);
        self.statics.clear();
        self.statics.reserve(n_discs);
        self.candidates.clear();
        self.candidates.reserve(n_targets + n_obstacles);
        self.ranked.clear();
        self.ranked.reserve(n_targets + n_obstacles);
        self.best_static.clear();
        self.best_static.resize(n_obstacles, None);
        self.memory.give_way_ref = None;
        self.memory.stand_on_ref = None;
        self.memory.rule17.clear();
        self.memory.rule17.resize(n_targets, false);
        self.memory.side.clear();
        self.memory.side.resize(n_targets, 0.0);
        self.initial_goal_distance = world.events().goal_distance().max(1e-9);
        self.prev_commanded = world.own().velocity;
        let size = |s: &crate::world::Ship| ShipSize {
            length: s.preset.length,
            radius: s.radius,
        };
        if self.config.rewards.encounter > 0.0 {
            let sizes: Vec<ShipSize> = world.targets().iter().map(size).collect();
            self.audit = Some(
                StreamAudit::new(&self.config.audit, size(world.own()), &sizes)
                    .map_err(EnvError::Config)?,
            );
        }
        self.world = Some(world);
        if self.config.rewards.encounter > 0.0 {
            self.audit_sample()?;
        } else {
            self.audit = None;
        }
        self.filter.reset();
        self.update_sides();
        self.observe(obs_out)?;
        self.status = Status::Running;
        Ok(())
    }

    fn check_obs(&self, obs_out: &[f32]) -> Result<(), EnvError> {
        let expected = self.observation_len();
        if obs_out.len() != expected {
            return Err(EnvError::ObservationLength {
                expected,
                found: obs_out.len(),
            });
        }
        Ok(())
    }

    /// The velocity over ground `action` commands now (inside [`Env::vcs`]).
    pub fn commanded_velocity(&self, action: Action) -> Result<Vec2, EnvError> {
        let (world, vcs) = match (&self.world, &self.vcs) {
            (Some(w), Some(v)) => (w, v),
            _ => return Err(EnvError::NotReset),
        };
        match (self.config.action, action) {
            (ActionKind::Continuous, Action::Continuous(a)) => continuous_velocity(vcs, a),
            (ActionKind::Discrete, Action::Discrete(i)) => {
                let s = world.own().state;
                discrete_velocity(vcs, s.heading, s.speed, i)
            }
            (expected, _) => Err(EnvError::WrongActionKind { expected }),
        }
    }

    /// Advances one decision interval and writes the next observation into `obs_out`.
    ///
    /// A rejected action or buffer leaves the episode as it was. An error once the world has
    /// begun to move (or a step whose reward or goal distance would not be finite) ends the
    /// episode: the next step asks for a reset.
    pub fn step(&mut self, action: Action, obs_out: &mut [f32]) -> Result<StepOutcome, EnvError> {
        let commanded = self.check_step(action, obs_out)?;
        let planned = self.plan(commanded)?;
        self.world
            .as_mut()
            .ok_or(EnvError::NotReset)?
            .step_velocity_turning(planned.report.executed, planned.report.rest_heading);
        self.conclude(planned, obs_out)
    }

    /// The checks of a step that change nothing: the episode runs, the buffer fits, the
    /// action is valid; gives the velocity it commands.
    pub(crate) fn check_step(&self, action: Action, obs_out: &[f32]) -> Result<Vec2, EnvError> {
        match self.status {
            Status::NotReset => return Err(EnvError::NotReset),
            Status::Over => return Err(EnvError::EpisodeOver),
            Status::Running => {}
        }
        self.check_obs(obs_out)?;
        self.commanded_velocity(action)
    }

    /// The first half of a step: the filter's report on `commanded` and the state the step
    /// starts from. The world is then stepped with `report.executed` (by [`Env::step`], or
    /// with the other agents of a multi-agent world) before [`Env::conclude`].
    pub(crate) fn plan(&mut self, commanded: Vec2) -> Result<Planned, EnvError> {
        // Over until the step completes: an error on the way leaves it so.
        self.status = Status::Over;
        let Self {
            filter,
            world,
            vcs,
            contacts,
            roles,
            statics,
            ..
        } = self;
        let (world, vcs) = (world.as_mut().ok_or(EnvError::NotReset)?, vcs.as_ref());
        let vcs = vcs.ok_or(EnvError::NotReset)?;
        let own = world.own();
        let report = filter.filter(&FilterInput {
            commanded,
            position: own.state.position,
            velocity: own.velocity,
            radius: own.radius,
            vcs,
            contacts,
            roles,
            statics,
            world,
        })?;
        if !(report.executed.x.is_finite() && report.executed.y.is_finite()) {
            return Err(EnvError::Sim(SimError::Invalid {
                field: "filter.executed",
                reason: "must be finite",
            }));
        }
        let before = world.own().state;
        let goal_before = world.events().goal_distance();
        Ok(Planned {
            commanded,
            report,
            before,
            goal_before,
        })
    }

    /// The second half of a step, once the world has moved: reward terms, cost, flags and the
    /// next observation.
    pub(crate) fn conclude(
        &mut self,
        planned: Planned,
        obs_out: &mut [f32],
    ) -> Result<StepOutcome, EnvError> {
        let Planned {
            commanded,
            report,
            before,
            goal_before,
        } = planned;
        let (raw, violations) = self.score(&before, goal_before, &report);
        self.prev_commanded = commanded;
        self.update_sides();
        self.observe(obs_out)?;

        let world = self.world.as_ref().ok_or(EnvError::NotReset)?;
        let ev = world.events();
        let events = EventSummary {
            collision: ev.collided(),
            collisions: ev.collisions().len(),
            near_miss: !ev.near_misses().is_empty(),
            near_misses: ev.near_misses().len(),
            goal_reached: ev.goal_reached(),
            out_of_bounds: ev.out_of_bounds(),
            time_limit: ev.time_limit(),
            goal_distance: ev.goal_distance(),
            step: ev.step(),
            time: ev.time(),
            min_clearance: min_clearance(world),
            min_dcpa: min_dcpa(ev.pairs()),
        };
        let terminated = (events.collision && self.config.terminate_on_collision)
            || events.goal_reached
            || events.out_of_bounds;
        let truncated = events.time_limit && !terminated;
        let mut raw = raw;
        // The audit costs about a tenth of a step: left out when its term has no weight.
        if self.config.rewards.encounter > 0.0 {
            raw.encounter = self.audit_sample()?;
            if terminated || truncated {
                raw.encounter += self.audit_finish();
            }
        }
        let terms = raw.weighted(&self.config.rewards);
        let reward = terms.total();
        // Unreachable within the configuration's ranges; never handed on if it happens.
        if !(reward.is_finite() && events.goal_distance.is_finite()) {
            return Err(EnvError::Sim(SimError::Invalid {
                field: "step.reward",
                reason: "must be finite",
            }));
        }
        let cost = if events.collision || events.near_miss || violations.any() {
            1.0
        } else {
            0.0
        };
        if !(terminated || truncated) {
            self.status = Status::Running;
        }
        Ok(StepOutcome {
            reward,
            terminated,
            truncated,
            cost,
            terms,
            raw_terms: raw,
            violations,
            filter: report,
            events,
        })
    }
}
