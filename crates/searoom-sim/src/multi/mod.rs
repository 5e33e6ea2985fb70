//! Several learning ships in one world: [`MultiEnv`], K agents each with its own goal,
//! observation, action, reward terms, cost and shield, and [`MultiBatch`], W of them stepped
//! together as `W x K` slots.
//!
//! One world steps the truth (agent 0's point of view; the other agents are the ships after
//! it, commanded like own ship). Each agent has an [`Env<Shield>`] whose world is the same
//! scenario seen from that agent: it is own ship, the other agents and the traffic are its
//! targets, in a fixed order. The agents' worlds never step on their own: each takes the
//! truth's states after every step ([`World::follow`]) and advances its own clock,
//! disturbances (the same stream: one seed), events, encounter roles and sensor (a stream of
//! its own). So every agent observes, is shielded and is scored exactly as the single-agent
//! [`Env`] does, from its own point of view, and agent 0 of a one-agent scenario is the
//! single-agent environment, bit for bit.
//!
//! One step: every action is checked before anything moves (an error names the agent) ->
//! each present agent's shield filters its command against its contacts, the other agents
//! among them at their present velocities (IVO and HIVO take each other agent as reciprocating)
//! -> the truth steps all agents at once -> the agents whose episodes end (goal, bounds, or a
//! collision when collisions end episodes) are found on the truth -> every present agent's
//! world follows; the leaving agents' own worlds still see what they hit, the others' no longer
//! see them -> each present agent's reward, flags and observation. Leaving agents are removed
//! (see `world`'s multi-agent docs: they stop and disappear); their observation rows are zeros
//! from then on. The episode ends for all at the time limit, or when no agent is left.
//!
//! Nothing allocates in a step; a reset builds the worlds.
//!
//! Uses `env`, `shield`, `world`, `scenario` and what they use.

mod batch;
mod source;

pub use batch::{MAX_SLOTS, MAX_VIEWS, MultiBatch};
pub use source::MultiSource;

use std::fmt;

use crate::Vec2;
use crate::env::{Action, Env, EnvConfig, EnvError, StepOutcome};
use crate::scenario::{MAX_AGENTS, OwnShipSpec, Scenario, ScenarioError};
use crate::shield::{Shield, ShieldConfig};
use crate::vessel::Command;
use crate::world::{World, WorldConfig};

/// Why a multi-agent environment rejected a call.
#[derive(Debug, Clone, PartialEq)]
pub enum MultiError {
    /// Agent `agent`'s action, environment or step failed.
    Agent {
        /// The agent's index (`agent_{index}`).
        agent: usize,
        /// Its error.
        error: EnvError,
    },
    /// An argument of the multi-agent environment is invalid (`field` names it).
    Argument {
        /// The argument.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The scenario could not be built.
    Scenario(ScenarioError),
}

impl fmt::Display for MultiError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Agent { agent, error } => write!(f, "agent_{agent}: {error}"),
            Self::Argument { field, reason } => write!(f, "{field}: {reason}"),
            Self::Scenario(e) => write!(f, "scenario: {e}"),
        }
    }
}

impl std::error::Error for MultiError {}

impl From<ScenarioError> for MultiError {
    fn from(e: ScenarioError) -> Self {
        Self::Scenario(e)
    }
}

fn agent_error(agent: usize) -> impl Fn(EnvError) -> MultiError {
    move |error| MultiError::Agent { agent, error }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Status {
    NotReset,
    Running,
    Over,
}

/// K learning ships in one world (see the module docs).
#[derive(Debug, Clone)]
pub struct MultiEnv {
    config: EnvConfig,
    agents: Vec<Env<Shield>>,
    truth: Option<World>,
    /// Per agent: its goal and goal radius.
    goals: Vec<(Vec2, f64)>,
    /// Per agent: ship `j` of its world is ship `orders[i][j]` of the truth.
    orders: Vec<Vec<usize>>,
    present: Vec<bool>,
    /// Per ship of the truth: its agent's episode ends in this step.
    leaving: Vec<bool>,
    commanded: Vec<Vec2>,
    commands: Vec<Command>,
    planned: Vec<Option<crate::env::Planned>>,
    status: Status,
}

impl MultiEnv {
    /// `n_agents` agents (1..=[`MAX_AGENTS`]), each with an environment of `config` behind a
    /// shield of `shield`.
    pub fn new(
        config: EnvConfig,
        shield: ShieldConfig,
        n_agents: usize,
    ) -> Result<Self, MultiError> {
        if !(1..=MAX_AGENTS).contains(&n_agents) {
            return Err(MultiError::Argument {
                field: "n_agents",
                reason: format!("must be in 1..={MAX_AGENTS}, found {n_agents}"),
            });
        }
        let agents = (0..n_agents)
            .map(|i| {
                let shield =
                    Shield::new(shield).map_err(|e| agent_error(i)(EnvError::Config(e)))?;
                Env::new(config.clone(), shield).map_err(agent_error(i))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            config,
            agents,
            truth: None,
            goals: vec![(Vec2::zeros(), 0.0); n_agents],
            orders: vec![Vec::new(); n_agents],
            present: vec![false; n_agents],
            leaving: Vec::new(),
            commanded: vec![Vec2::zeros(); n_agents],
            commands: vec![
                Command {
                    speed: 0.0,
                    heading: 0.0
                };
                n_agents
            ],
            planned: vec![None; n_agents],
            status: Status::NotReset,
        })
    }

    /// Number of agents.
    pub fn n_agents(&self) -> usize {
        self.agents.len()
    }

    /// One agent's observation length.
    pub fn observation_len(&self) -> usize {
        self.config.observation_len()
    }

    /// The environment configuration every agent shares.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// Agent `agent`'s environment (its world is the scenario seen from it).
    pub fn agent(&self, agent: usize) -> &Env<Shield> {
        &self.agents[agent]
    }

    /// Whether agent `agent` is still in the world.
    pub fn is_present(&self, agent: usize) -> bool {
        self.present.get(agent).copied().unwrap_or(false)
    }

    /// The world that steps the truth (agent 0's point of view).
    pub fn truth(&self) -> Option<&World> {
        self.truth.as_ref()
    }

    /// Whether the episode has ended for all (or none has begun).
    pub fn is_over(&self) -> bool {
        self.status != Status::Running
    }

    /// Starts an episode of `scenario`, which must hold [`MultiEnv::n_agents`] learning ships
    /// (`own_ship` and `agents`), and writes the `K x obs_len` first observations into `obs_out`
    /// (agent-major).
    pub fn reset(
        &mut self,
        scenario: &Scenario,
        seed: u64,
        obs_out: &mut [f32],
    ) -> Result<(), MultiError> {
        self.status = Status::NotReset;
        let k = self.n_agents();
        self.check_obs(obs_out)?;
        let found = scenario.agents.len() + 1;
        if found != k {
            return Err(MultiError::Scenario(ScenarioError::new(
                "agents",
                format!(
                    "the scenario has {found} learning ships (own_ship and agents), the environment {k}"
                ),
            )));
        }
        let truth = World::with_sensor_stream(scenario, seed, WorldConfig::default(), 0)?;
        let n_ships = truth.ships().len();
        let learners: Vec<&OwnShipSpec> = std::iter::once(&scenario.own_ship)
            .chain(&scenario.agents)
            .collect();
        let obs_len = self.observation_len();
        for (i, (env, row)) in self
            .agents
            .iter_mut()
            .zip(obs_out.chunks_exact_mut(obs_len))
            .enumerate()
        {
            let own = learners[i];
            let seen = Scenario {
                own_ship: own.clone(),
                agents: (0..k)
                    .filter(|&j| j != i)
                    .map(|j| learners[j].clone())
                    .collect(),
                ..scenario.clone()
            };
            let world = World::with_sensor_stream(&seen, seed, WorldConfig::default(), i as u64)?;
            let order = &mut self.orders[i];
            order.clear();
            order.push(i);
            order.extend((0..k).filter(|&j| j != i));
            order.extend(k..n_ships);
            self.goals[i] = (Vec2::new(own.goal[0], own.goal[1]), own.goal_radius);
            env.reset_with_world(world, row).map_err(agent_error(i))?;
        }
        self.leaving.clear();
        self.leaving.resize(n_ships, false);
        self.present.fill(true);
        self.planned.fill(None);
        self.truth = Some(truth);
        self.status = Status::Running;
        Ok(())
    }

    fn check_obs(&self, obs_out: &[f32]) -> Result<(), MultiError> {
        let expected = self.n_agents() * self.observation_len();
        if obs_out.len() != expected {
            return Err(MultiError::Argument {
                field: "obs_out",
                reason: format!("holds {} values, expected {expected}", obs_out.len()),
            });
        }
        Ok(())
    }

    /// Checks every present agent's action, changing nothing but the kept commands
    /// [`MultiEnv::step_checked`] then executes.
    pub fn check_actions(&mut self, actions: &[Action], obs_out: &[f32]) -> Result<(), MultiError> {
        match self.status {
            Status::NotReset => return Err(agent_error(0)(EnvError::NotReset)),
            Status::Over => return Err(agent_error(0)(EnvError::EpisodeOver)),
            Status::Running => {}
        }
        self.check_obs(obs_out)?;
        if actions.len() != self.n_agents() {
            return Err(MultiError::Argument {
                field: "actions",
                reason: format!(
                    "holds {} actions, expected one per agent ({})",
                    actions.len(),
                    self.n_agents()
                ),
            });
        }
        let obs_len = self.observation_len();
        for (i, env) in self.agents.iter().enumerate() {
            if self.present[i] {
                let row = &obs_out[i * obs_len..(i + 1) * obs_len];
                self.commanded[i] = env.check_step(actions[i], row).map_err(agent_error(i))?;
            }
        }
        Ok(())
    }

    /// Advances every present agent one interval and writes the next observations into
    /// `obs_out` (zeros for agents not present); `outcomes[i]` is agent `i`'s step, `None` for
    /// an agent that had left before it. A rejected action leaves everything as it was.
    pub fn step(
        &mut self,
        actions: &[Action],
        obs_out: &mut [f32],
        outcomes: &mut [Option<StepOutcome>],
    ) -> Result<(), MultiError> {
        self.check_actions(actions, obs_out)?;
        self.step_checked(obs_out, outcomes)
    }

    /// [`MultiEnv::step`] with the actions [`MultiEnv::check_actions`] accepted last.
    pub fn step_checked(
        &mut self,
        obs_out: &mut [f32],
        outcomes: &mut [Option<StepOutcome>],
    ) -> Result<(), MultiError> {
        if self.status != Status::Running {
            return Err(agent_error(0)(EnvError::EpisodeOver));
        }
        self.check_obs(obs_out)?;
        if outcomes.len() != self.n_agents() {
            return Err(MultiError::Argument {
                field: "outcomes",
                reason: format!(
                    "holds {} slots, expected {}",
                    outcomes.len(),
                    self.n_agents()
                ),
            });
        }
        // Over until the step completes: an error on the way leaves it so.
        self.status = Status::Over;
        let Self {
            config,
            agents,
            truth,
            goals,
            orders,
            present,
            leaving,
            commanded,
            commands,
            planned,
            status,
        } = self;
        let truth = truth.as_mut().ok_or(agent_error(0)(EnvError::NotReset))?;
        for (i, env) in agents.iter_mut().enumerate() {
            if !present[i] {
                continue;
            }
            let p = env.plan(commanded[i]).map_err(agent_error(i))?;
            commands[i] = truth.agent_command(i, p.report.executed, p.report.rest_heading);
            planned[i] = Some(p);
        }
        truth.step_agents(commands);
        for (i, &(goal, radius)) in goals.iter().enumerate() {
            leaving[i] =
                present[i] && truth.agent_ends(i, goal, radius, config.terminate_on_collision);
        }
        let obs_len = config.observation_len();
        let rows = obs_out.chunks_exact_mut(obs_len);
        for (i, ((env, row), out)) in agents
            .iter_mut()
            .zip(rows)
            .zip(outcomes.iter_mut())
            .enumerate()
        {
            *out = None;
            let Some(p) = planned[i].take() else {
                row.fill(0.0);
                continue;
            };
            let world = env.world_mut().ok_or(agent_error(i)(EnvError::NotReset))?;
            let gone: &[bool] = if leaving[i] { &[] } else { leaving };
            world.follow(truth, &orders[i], gone);
            let outcome = env.conclude(p, row).map_err(agent_error(i))?;
            // The truth's verdict and the agent's own events are the same tests on the same
            // numbers; a disagreement would make the worlds drift apart.
            debug_assert_eq!(outcome.terminated, leaving[i], "agent_{i}");
            *out = Some(outcome);
        }
        let mut any = false;
        for (i, &l) in leaving[..present.len()].iter().enumerate() {
            if l {
                truth.remove_ship(i);
                present[i] = false;
            }
            any |= present[i];
        }
        if any && !truth.events().time_limit() {
            *status = Status::Running;
        }
        Ok(())
    }
}
