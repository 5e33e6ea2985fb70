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

pub mod observation;
pub mod reward;

use std::fmt;

use serde::{Deserialize, Serialize};

use searoom_geometry::{Vcs, VelocityObstacle, ttc_unchecked};

use crate::Vec2;
use crate::angle::wrap_pi;
use crate::bounds::{MAX_RANGE, MIN_SENSING_RANGE};
use crate::colreg::Encounter;
use crate::env::observation::{
    Candidate, OWN_FEATURES, OwnFeatures, SLOT_FEATURES, Scales, observation_len, write_own,
    write_slot,
};
use crate::env::reward::{ColregRewardConfig, RewardTerms, RewardWeights, RuleViolations};
use crate::error::SimError;
use crate::scenario::{Scenario, ScenarioError};
use crate::shield::{OwnKinematics, Shield};
use crate::traffic::BehaviourKind;
use crate::world::{PairReport, ShipRole, World};

/// Largest number of observation slots.
pub const MAX_K: usize = 1024;

/// Which action space the environment takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionKind {
    /// `[a_speed, a_heading]` in `[-1, 1]^2`.
    #[default]
    Continuous,
    /// An index into [`DISCRETE_ACTIONS`].
    Discrete,
}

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
        self.colreg_rewards.validate().map_err(EnvError::Config)
    }

    /// Length of the observation.
    pub fn observation_len(&self) -> usize {
        observation_len(self.k_obstacles)
    }
}

/// One action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// `[a_speed, a_heading]`, each in `[-1, 1]`.
    Continuous([f64; 2]),
    /// An index into [`DISCRETE_ACTIONS`].
    Discrete(usize),
}

impl Action {
    /// Checks the action against an environment taking `kind` actions, as [`Env::step`] does;
    /// a batch checks every action this way before it steps any environment.
    pub fn validate(&self, kind: ActionKind) -> Result<(), EnvError> {
        match (kind, *self) {
            (ActionKind::Continuous, Action::Continuous(a)) => check_continuous(a),
            (ActionKind::Discrete, Action::Discrete(index)) => {
                if index < DISCRETE_ACTIONS.len() {
                    Ok(())
                } else {
                    Err(EnvError::UnknownDiscreteAction { index })
                }
            }
            (expected, _) => Err(EnvError::WrongActionKind { expected }),
        }
    }
}

fn check_continuous(action: [f64; 2]) -> Result<(), EnvError> {
    for (index, &a) in action.iter().enumerate() {
        if !a.is_finite() {
            return Err(EnvError::NonFiniteAction { index });
        }
        if !(-1.0..=1.0).contains(&a) {
            return Err(EnvError::ActionOutOfRange { index, value: a });
        }
    }
    Ok(())
}

/// A discrete manoeuvre: heading and speed relative to holding the present ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Manoeuvre {
    /// Name.
    pub name: &'static str,
    /// Heading: `None` holds; `Some(f)` moves by `f` times the VCS half-width from the held
    /// heading (positive to port, counter-clockwise), clamped into the VCS.
    pub turn: Option<f64>,
    /// Speed: -1 the slowest reachable, 0 hold, +1 the fastest reachable.
    pub speed: i8,
}

const fn manoeuvre(name: &'static str, turn: Option<f64>, speed: i8) -> Manoeuvre {
    Manoeuvre { name, turn, speed }
}

/// The discrete action set. "Small" is a third of the reachable turn, "large" the whole of it
/// (the VCS edge); "faster" and "slower" the fastest and slowest reachable speed (hardest
/// braking: there is no separate stop, since the VCS bounds what one interval can shed).
pub const DISCRETE_ACTIONS: [Manoeuvre; 9] = [
    manoeuvre("hold", None, 0),
    manoeuvre("starboard_small", Some(-1.0 / 3.0), 0),
    manoeuvre("starboard_large", Some(-2.0), 0),
    manoeuvre("port_small", Some(1.0 / 3.0), 0),
    manoeuvre("port_large", Some(2.0), 0),
    manoeuvre("faster", None, 1),
    manoeuvre("slower", None, -1),
    manoeuvre("starboard_large_slower", Some(-2.0), -1),
    manoeuvre("port_large_slower", Some(2.0), -1),
];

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

/// The velocity over ground a continuous action commands in `vcs` (see the module docs).
pub fn continuous_velocity(vcs: &Vcs, action: [f64; 2]) -> Result<Vec2, EnvError> {
    check_continuous(action)?;
    let (lo, hi) = vcs.speed_range();
    // Written so that +-1 give the bounds exactly.
    let speed = 0.5 * ((1.0 - action[0]) * lo + (1.0 + action[0]) * hi);
    Ok(vcs.velocity(speed, action[1] * vcs.half_width()))
}

/// The velocity over ground a discrete action commands in `vcs`, for a ship at `heading` and
/// `speed` through the water.
pub fn discrete_velocity(
    vcs: &Vcs,
    heading: f64,
    speed: f64,
    index: usize,
) -> Result<Vec2, EnvError> {
    let m = DISCRETE_ACTIONS
        .get(index)
        .ok_or(EnvError::UnknownDiscreteAction { index })?;
    let (lo, hi) = vcs.speed_range();
    let hw = vcs.half_width();
    let hold = wrap_pi(heading - vcs.heading()).clamp(-hw, hw);
    let offset = match m.turn {
        None => hold,
        Some(f) => (hold + f * hw).clamp(-hw, hw),
    };
    let s = match m.speed {
        0 => speed.clamp(lo, hi),
        s if s > 0 => hi,
        _ => lo,
    };
    Ok(vcs.velocity(s, offset))
}

/// The filter sees contacts and static discs in the shield's own types.
pub use crate::shield::{ContactDisc, StaticDisc};

/// What a velocity filter is given each step (everything over ground).
#[derive(Debug, Clone, Copy)]
pub struct FilterInput<'a> {
    /// The velocity the action commands (inside `vcs`).
    pub commanded: Vec2,
    /// Own position (m).
    pub position: Vec2,
    /// Own present velocity over ground (m/s).
    pub velocity: Vec2,
    /// Own collision radius (m).
    pub radius: f64,
    /// Own VCS for the coming interval, over ground.
    pub vcs: &'a Vcs,
    /// Every sensed contact.
    pub contacts: &'a [ContactDisc],
    /// Own ship's held encounter role per contact.
    pub roles: &'a [Option<Encounter>],
    /// Static shield discs within the sensing range.
    pub statics: &'a [StaticDisc],
    /// The world, for anything else a filter needs.
    pub world: &'a World,
}

/// What a velocity filter did in one step: the shield's report (the unshielded filter fills
/// it too, so shielded and unshielded runs report on one scale).
pub use crate::shield::ShieldReport as FilterReport;

/// Turns the commanded velocity into the executed one: the shield's place in the step.
pub trait VelocityFilter {
    /// Called by [`Env::reset`] before the first step of an episode.
    fn reset(&mut self) {}

    /// Filters one step's command. Must not allocate once warmed up.
    fn filter(&mut self, input: &FilterInput<'_>) -> Result<FilterReport, SimError>;
}

/// Minimum TTC of `u` against the plain, untruncated VO of every contact and static disc.
pub fn min_ttc_unshielded(u: Vec2, input: &FilterInput<'_>) -> Result<f64, SimError> {
    let mut t = f64::INFINITY;
    for c in input.contacts {
        let vo = VelocityObstacle::vo(
            c.position - input.position,
            c.velocity,
            input.radius + c.radius,
            f64::INFINITY,
        )?;
        t = t.min(vo.time_to_collision(u));
    }
    for s in input.statics {
        let vo = VelocityObstacle::vo(
            s.center - input.position,
            Vec2::zeros(),
            input.radius + s.radius,
            f64::INFINITY,
        )?;
        t = t.min(vo.time_to_collision(u));
    }
    Ok(t)
}

/// No shield: the command is executed as it is; the TTCs are still reported.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Unshielded;

impl VelocityFilter for Unshielded {
    fn filter(&mut self, input: &FilterInput<'_>) -> Result<FilterReport, SimError> {
        let ttc = min_ttc_unshielded(input.commanded, input)?;
        Ok(FilterReport {
            intervened: false,
            commanded: input.commanded,
            executed: input.commanded,
            correction: 0.0,
            infeasible: false,
            rules_relaxed: false,
            stand_on_held: false,
            min_ttc_before: ttc,
            min_ttc_after: ttc,
            cones: 0,
            rules: 0,
        })
    }
}

/// The VO safety shield in the environment's step (mode `off` passes the command through).
impl VelocityFilter for Shield {
    fn reset(&mut self) {
        Shield::reset(self);
    }

    fn filter(&mut self, input: &FilterInput<'_>) -> Result<FilterReport, SimError> {
        self.set_bounds(input.world.bounds().map(|b| (b.min, b.max)));
        let own = OwnKinematics {
            position: input.position,
            velocity_over_ground: input.velocity,
            radius: input.radius,
        };
        Shield::filter(
            self,
            input.commanded,
            &own,
            input.vcs,
            input.contacts,
            input.statics,
            input.roles,
        )
    }
}

/// The events of a step, summarised.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventSummary {
    /// Own ship collided with anything.
    pub collision: bool,
    /// Bodies own ship overlaps.
    pub collisions: usize,
    /// Own ship came within `d_safe` of something without colliding.
    pub near_miss: bool,
    /// Bodies it came that close to.
    pub near_misses: usize,
    /// The goal is reached.
    pub goal_reached: bool,
    /// Own ship is outside the bounds.
    pub out_of_bounds: bool,
    /// The time limit is reached.
    pub time_limit: bool,
    /// Distance to the goal (m).
    pub goal_distance: f64,
    /// Intervals done.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Smallest surface gap to any target ship at the end of the step: centre distance minus
    /// both collision radii (m; negative on overlap, +inf without targets).
    pub min_clearance: f64,
    /// Smallest DCPA over the targets still approaching (tcpa > 0; m, +inf when none).
    pub min_dcpa: f64,
}

fn min_clearance(world: &World) -> f64 {
    let own = world.own();
    // The pairs' ranges are the centre distances of this state, one per target in order.
    world
        .targets()
        .iter()
        .zip(world.events().pairs())
        .map(|(t, p)| p.range - t.radius - own.radius)
        .fold(f64::INFINITY, f64::min)
}

fn min_dcpa(pairs: &[PairReport]) -> f64 {
    pairs
        .iter()
        .filter(|p| p.tcpa > 0.0)
        .map(|p| p.dcpa)
        .fold(f64::INFINITY, f64::min)
}

/// The result of one step (no heap data: returned by value).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// `sum(terms)`.
    pub reward: f64,
    /// The episode ended on its own terms.
    pub terminated: bool,
    /// The time limit cut the episode (and it did not terminate).
    pub truncated: bool,
    /// 1 on a collision, a near miss or a rule violation, else 0.
    pub cost: f64,
    /// Weighted reward terms (they sum to `reward`).
    pub terms: RewardTerms,
    /// Unweighted reward terms.
    pub raw_terms: RewardTerms,
    /// Rules broken this step.
    pub violations: RuleViolations,
    /// The filter's report.
    pub filter: FilterReport,
    /// The step's events.
    pub events: EventSummary,
}

/// Codes of [`EnvState::ship_role`], by index.
pub const SHIP_ROLE_NAMES: [&str; 7] = [
    "own",
    "constant_velocity",
    "waypoints",
    "colreg",
    "ignore",
    "wrong_way",
    "anchored",
];

fn role_code(role: ShipRole) -> u8 {
    match role {
        ShipRole::Own => 0,
        ShipRole::Target(k) => match k {
            BehaviourKind::ConstantVelocity => 1,
            BehaviourKind::Waypoints => 2,
            BehaviourKind::Colreg => 3,
            BehaviourKind::Ignore => 4,
            BehaviourKind::WrongWay => 5,
            BehaviourKind::Anchored => 6,
        },
    }
}

/// Code of an encounter: its index in [`Encounter::ALL`] (0 none).
pub fn encounter_code(e: Encounter) -> u8 {
    Encounter::ALL.iter().position(|&x| x == e).unwrap_or(0) as u8
}

/// The true state of every ship and obstacle, as flat arrays (ships: own ship first, then the
/// targets in scenario order).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EnvState {
    /// Simulated time (s).
    pub time: f64,
    /// Scenario ids.
    pub ship_id: Vec<u32>,
    /// Codes of [`SHIP_ROLE_NAMES`].
    pub ship_role: Vec<u8>,
    /// Own ship's held encounter role with each ship ([`encounter_code`]; 0 for own ship).
    pub ship_encounter: Vec<u8>,
    /// Position east (m).
    pub x: Vec<f64>,
    /// Position north (m).
    pub y: Vec<f64>,
    /// Heading (rad, ENU).
    pub heading: Vec<f64>,
    /// Speed through the water (m/s).
    pub speed: Vec<f64>,
    /// Yaw rate (rad/s, counter-clockwise positive).
    pub yaw_rate: Vec<f64>,
    /// Velocity over ground east (m/s).
    pub vx: Vec<f64>,
    /// Velocity over ground north (m/s).
    pub vy: Vec<f64>,
    /// Length overall (m).
    pub length: Vec<f64>,
    /// Beam (m).
    pub beam: Vec<f64>,
    /// Collision radius (m).
    pub radius: Vec<f64>,
    /// Outline discs (buoys and chain discs): the scenario obstacle each belongs to.
    pub disc_obstacle: Vec<u32>,
    /// Their centres east (m).
    pub disc_x: Vec<f64>,
    /// Their centres north (m).
    pub disc_y: Vec<f64>,
    /// Their radii (m).
    pub disc_radius: Vec<f64>,
    /// Polygon obstacles: the scenario obstacle of each.
    pub polygon_obstacle: Vec<u32>,
    /// Vertex offsets: polygon `i` has vertices `polygon_start[i]..polygon_start[i + 1]`.
    pub polygon_start: Vec<u32>,
    /// Vertices east (m).
    pub polygon_x: Vec<f64>,
    /// Vertices north (m).
    pub polygon_y: Vec<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Status {
    NotReset,
    Running,
    Over,
}

/// The per-episode bookkeeping of the COLREG terms.
#[derive(Debug, Clone, Default)]
struct ColregMemory {
    /// Own heading when the present run of give-way roles began.
    give_way_ref: Option<f64>,
    /// Own heading and speed when the present run of stand-on roles began.
    stand_on_ref: Option<(f64, f64)>,
    /// Per target: Rule 17 has applied since its stand-on role began.
    rule17: Vec<bool>,
    /// Per target: which side of the target's heading line own ship is on (`det`, > 0 port).
    side: Vec<f64>,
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
        let world = World::new(scenario, seed)?;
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
        self.world = Some(world);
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
        match self.status {
            Status::NotReset => return Err(EnvError::NotReset),
            Status::Over => return Err(EnvError::EpisodeOver),
            Status::Running => {}
        }
        self.check_obs(obs_out)?;
        let commanded = self.commanded_velocity(action)?;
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
        world.step_velocity(report.executed);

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

    /// Which side of each target's heading line own ship is on now.
    fn update_sides(&mut self) {
        let Some(world) = &self.world else { return };
        let p = world.own().state.position;
        for (i, (side, t)) in self.memory.side.iter_mut().zip(world.targets()).enumerate() {
            let u = world.heading_unit(i + 1);
            let d = p - t.state.position;
            *side = u.x * d.y - u.y * d.x;
        }
    }

    /// The step's unweighted reward terms and violations; the world's previous pairs and
    /// `self.memory.side` still hold the state at the start of the step.
    fn score(
        &mut self,
        before: &crate::VesselState,
        goal_before: f64,
        report: &FilterReport,
    ) -> (RewardTerms, RuleViolations) {
        let Some(world) = &self.world else {
            return Default::default();
        };
        let cr = &self.config.colreg_rewards;
        let ev = world.events();
        let own = world.own();
        let after = own.state;
        let speed_max = own.preset.speed_max.max(1e-9);
        let mut t = RewardTerms {
            progress: (goal_before - ev.goal_distance()) / (speed_max * world.dt()),
            goal: if ev.goal_reached() { 1.0 } else { 0.0 },
            collision: if ev.collided() { -1.0 } else { 0.0 },
            out_of_bounds: if ev.out_of_bounds() { -1.0 } else { 0.0 },
            shield: -report.correction / speed_max,
            smoothness: -(report.commanded - self.prev_commanded).norm() / speed_max,
            ..Default::default()
        };
        t.near_miss = ev
            .near_misses()
            .iter()
            .map(|n| -((n.d_safe - n.distance) / n.d_safe.max(1e-9)).clamp(0.0, 1.0))
            .fold(0.0, f64::min);

        let mut v = RuleViolations::default();
        let clear = cr.clear_turn_deg.to_radians();
        let tol = cr.port_tolerance_deg.to_radians();
        let dh = wrap_pi(after.heading - before.heading);
        let port_excess = (dh - tol).max(0.0);
        let t_max = world.colreg().t_max;
        let act_tcpa = cr
            .stand_on_act_tcpa
            .unwrap_or(world.config().traffic.stand_on_act_tcpa);

        // Give-way and head-on roles held before CPA.
        let (mut head_on, mut crossing, mut tcpa_min) = (false, false, f64::INFINITY);
        let pairs_before = world.previous_pairs();
        for p in pairs_before {
            if p.tcpa > 0.0 {
                match p.encounter {
                    Encounter::HeadOn => head_on = true,
                    Encounter::CrossingGiveWay => crossing = true,
                    _ => continue,
                }
                tcpa_min = tcpa_min.min(p.tcpa);
            }
        }
        if head_on || crossing {
            let reference = *self.memory.give_way_ref.get_or_insert(before.heading);
            let a_before = -wrap_pi(before.heading - reference);
            let a_after = -wrap_pi(after.heading - reference);
            let early = (tcpa_min / (cr.early_fraction * t_max)).clamp(0.0, 1.0);
            t.give_way_starboard =
                early * (a_after.min(clear) - a_before.max(0.0)).max(0.0) / clear;
            t.give_way_port = -port_excess / clear;
            v.rule14 = head_on && port_excess > 0.0;
            v.rule16 = crossing && port_excess > 0.0;
        } else {
            self.memory.give_way_ref = None;
        }

        // Crossing ahead of a crossing give-way target: a change of side of its heading line
        // while ahead of it.
        let p_own = after.position;
        for (i, ((p, target), side_before)) in pairs_before
            .iter()
            .zip(world.targets())
            .zip(&self.memory.side)
            .enumerate()
        {
            if p.encounter != Encounter::CrossingGiveWay {
                continue;
            }
            // The world keeps unit(heading) of the state it stepped to.
            let u = world.heading_unit(i + 1);
            let d = p_own - target.state.position;
            let side_after = u.x * d.y - u.y * d.x;
            if (side_after > 0.0) != (*side_before > 0.0) && u.dot(&d) > 0.0 {
                t.crossing_ahead -= 1.0;
                v.rule15 = true;
            }
        }

        // Stand-on roles before Rule 17 applies.
        let mut standing = false;
        for (p, latched) in pairs_before.iter().zip(self.memory.rule17.iter_mut()) {
            if !p.encounter.is_stand_on() {
                *latched = false;
                continue;
            }
            if p.risk && p.tcpa <= act_tcpa {
                *latched = true;
            }
            standing |= !*latched && p.tcpa > 0.0;
        }
        if standing {
            let (h_ref, s_ref) = *self
                .memory
                .stand_on_ref
                .get_or_insert((before.heading, before.speed));
            let dev = wrap_pi(after.heading - h_ref).abs() / cr.keep_heading_deg.to_radians()
                + (after.speed - s_ref).abs() / (cr.keep_speed_fraction * speed_max);
            t.stand_on = 1.0 - dev.min(2.0);
            v.rule17 = dev > 1.0;
        } else {
            self.memory.stand_on_ref = None;
        }
        (t, v)
    }

    /// Refreshes the VCS, the filter's inputs and writes the observation.
    fn observe(&mut self, out: &mut [f32]) -> Result<(), EnvError> {
        let vcs = self
            .world
            .as_mut()
            .ok_or(EnvError::NotReset)?
            .own_vcs_kept()?;
        let world = self.world.as_ref().ok_or(EnvError::NotReset)?;
        let own = world.own();
        let (own_p, own_v) = (own.state.position, own.velocity);
        let range = self.range;
        let colreg = world.colreg();
        let (t_max, d_min) = (colreg.t_max, colreg.d_min);
        let pairs = world.events().pairs();

        self.contacts.clear();
        self.roles.clear();
        self.candidates.clear();
        for c in world.contacts() {
            let target = &world.targets()[c.index];
            let encounter = pairs.get(c.index).map_or(Encounter::None, |p| p.encounter);
            self.contacts.push(ContactDisc {
                position: c.position,
                velocity: c.velocity,
                radius: target.radius,
            });
            self.roles.push(Some(encounter));
            if (c.position - own_p).norm_squared() <= range * range {
                self.candidates.push(Candidate::new(
                    c.index,
                    false,
                    c.position,
                    c.velocity,
                    own.radius + target.radius,
                    encounter,
                    own_p,
                    own_v,
                    t_max,
                    d_min,
                ));
            }
        }
        // A linear scan in disc order: cheaper than the indexed query, whose result must be
        // sorted, for the few hundred discs of a harbour.
        self.statics.clear();
        for slot in &mut self.best_static {
            *slot = None;
        }
        for (j, d) in world.obstacles().shield_discs().iter().enumerate() {
            let p = d.disc.center - own_p;
            let reach = range + d.disc.radius;
            if p.norm_squared() > reach * reach {
                continue;
            }
            self.statics.push(StaticDisc {
                center: d.disc.center,
                radius: d.disc.radius,
            });
            // Per obstacle, the disc the present velocity hits first, else the nearest.
            let r = own.radius + d.disc.radius;
            let key = (ttc_unchecked(p, own_v, r), p.norm() - r);
            let best = &mut self.best_static[d.obstacle];
            if best.is_none_or(|(t, g, _)| key.0 < t || (key.0 == t && key.1 < g)) {
                *best = Some((key.0, key.1, j));
            }
        }
        let discs = world.obstacles().shield_discs();
        for &(_, _, j) in self.best_static.iter().flatten() {
            let d = &discs[j];
            self.candidates.push(Candidate::new(
                d.obstacle,
                true,
                d.disc.center,
                Vec2::zeros(),
                own.radius + d.disc.radius,
                Encounter::None,
                own_p,
                own_v,
                t_max,
                d_min,
            ));
        }
        let k = self.config.k_obstacles;
        self.ranked.clear();
        self.ranked.extend(
            self.candidates
                .iter()
                .zip(0u32..)
                .map(|(c, j)| c.danger_rank(j)),
        );
        if self.ranked.len() > k && k > 0 {
            self.ranked.select_nth_unstable(k - 1);
        }
        let shown = self.ranked.len().min(k);
        self.ranked[..shown].sort_unstable();

        let speed_max = own.preset.speed_max.max(1e-9);
        let (lo, hi) = vcs.speed_range();
        let goal = world.goal().0;
        let to_goal = goal - own_p;
        let fwd = world.heading_unit(0);
        let port = Vec2::new(-fwd.y, fwd.x);
        // The goal's bearing relative to own heading, as its sine and cosine: the goal's unit
        // vector in own frame (no angle, so no arctangent and no sine of it).
        let goal_norm = to_goal.norm();
        let (goal_sin, goal_cos) = if goal_norm > 0.0 {
            (
                port.dot(&to_goal) / goal_norm,
                fwd.dot(&to_goal) / goal_norm,
            )
        } else {
            (0.0, 1.0)
        };
        write_own(
            &mut out[..OWN_FEATURES],
            &OwnFeatures {
                speed: own.state.speed / speed_max,
                yaw_rate: own.state.yaw_rate / own.preset.yaw_rate_max.max(1e-9),
                goal_sin,
                goal_cos,
                goal_distance: world.events().goal_distance() / self.initial_goal_distance,
                sog_fwd: own_v.dot(&fwd) / speed_max,
                sog_port: own_v.dot(&port) / speed_max,
                vcs_lo: lo / speed_max,
                vcs_hi: hi / speed_max,
                vcs_mid: wrap_pi(vcs.heading() - own.state.heading) / std::f64::consts::PI,
                vcs_half: vcs.half_width() / std::f64::consts::PI,
                time_fraction: world.step_count() as f64 / world.limit_steps().max(1) as f64,
            },
        );
        let scales = Scales::new(range, 2.0 * speed_max, t_max);
        let slots = out[OWN_FEATURES..].chunks_exact_mut(SLOT_FEATURES);
        for (i, slot) in slots.enumerate() {
            match self.ranked[..shown]
                .get(i)
                .map(|&r| &self.candidates[r as u32 as usize])
            {
                Some(c) => write_slot(slot, c, own_p, own_v, fwd, port, &scales),
                None => slot.fill(0.0),
            }
        }
        self.vcs = Some(vcs);
        Ok(())
    }

    /// The true state of every ship and obstacle, written into `out` (its buffers reused).
    pub fn state_into(&self, out: &mut EnvState) -> Result<(), EnvError> {
        let world = self.world.as_ref().ok_or(EnvError::NotReset)?;
        out.time = world.time();
        macro_rules! fill {
            ($($field:ident),*) => { $(out.$field.clear();)* };
        }
        fill!(
            ship_id,
            ship_role,
            ship_encounter,
            x,
            y,
            heading,
            speed,
            yaw_rate,
            vx,
            vy,
            length,
            beam,
            radius,
            disc_obstacle,
            disc_x,
            disc_y,
            disc_radius,
            polygon_obstacle,
            polygon_start,
            polygon_x,
            polygon_y
        );
        let pairs = world.events().pairs();
        for (i, s) in world.ships().iter().enumerate() {
            out.ship_id.push(s.id);
            out.ship_role.push(role_code(s.role));
            let e = if i == 0 {
                Encounter::None
            } else {
                pairs.get(i - 1).map_or(Encounter::None, |p| p.encounter)
            };
            out.ship_encounter.push(encounter_code(e));
            out.x.push(s.state.position.x);
            out.y.push(s.state.position.y);
            out.heading.push(s.state.heading);
            out.speed.push(s.state.speed);
            out.yaw_rate.push(s.state.yaw_rate);
            out.vx.push(s.velocity.x);
            out.vy.push(s.velocity.y);
            out.length.push(s.preset.length);
            out.beam.push(s.preset.beam);
            out.radius.push(s.radius);
        }
        for d in world.obstacles().outline_discs() {
            out.disc_obstacle.push(d.obstacle as u32);
            out.disc_x.push(d.disc.center.x);
            out.disc_y.push(d.disc.center.y);
            out.disc_radius.push(d.disc.radius);
        }
        out.polygon_start.push(0);
        for (obstacle, vs) in world.obstacles().polygons() {
            out.polygon_obstacle.push(obstacle as u32);
            out.polygon_x.extend(vs.iter().map(|v| v.x));
            out.polygon_y.extend(vs.iter().map(|v| v.y));
            out.polygon_start.push(out.polygon_x.len() as u32);
        }
        Ok(())
    }

    /// [`Env::state_into`] into a new value.
    pub fn state(&self) -> Result<EnvState, EnvError> {
        let mut s = EnvState::default();
        self.state_into(&mut s)?;
        Ok(s)
    }
}
