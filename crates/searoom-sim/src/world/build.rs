//! Building a world from a scenario: ships, behaviours, obstacles, disturbances, the sensor
//! and every buffer a step needs.

use super::{Ship, ShipRole, ShipStepCache, StepEvents, World, WorldConfig};
use crate::Vec2;
use crate::colreg::EncounterTracker;
use crate::scenario::source::splitmix64;
use crate::scenario::{Scenario, ScenarioError};
use crate::sea::disturbance::Disturbance;
use crate::sea::obstacles::Obstacles;
use crate::sea::spatial::HashGrid;
use crate::traffic::{BehaviourKind, Traffic};
use crate::vessel::VesselState;
use crate::vessel::sensor::Sensor;
use crate::vessel::track::Tracker;

fn sim_err(path: &str) -> impl Fn(crate::SimError) -> ScenarioError + '_ {
    move |e| ScenarioError::new(path, e.to_string())
}

impl World {
    /// Builds a world from a scenario with the default [`WorldConfig`]. The seed fixes the
    /// disturbance and sensor noise.
    pub fn new(scenario: &Scenario, seed: u64) -> Result<Self, ScenarioError> {
        Self::with_config(scenario, seed, WorldConfig::default())
    }

    /// Builds a world from a scenario (validated first) with the given parameters.
    pub fn with_config(
        scenario: &Scenario,
        seed: u64,
        config: WorldConfig,
    ) -> Result<Self, ScenarioError> {
        Self::with_sensor_stream(scenario, seed, config, 0)
    }

    /// [`World::with_config`] with the sensor's noise drawn from stream `stream` of the seed
    /// (stream 0 is [`World::with_config`]'s): each agent of a multi-agent world senses with
    /// noise of its own while the disturbances, drawn from the seed alone, are shared.
    pub fn with_sensor_stream(
        scenario: &Scenario,
        seed: u64,
        config: WorldConfig,
        stream: u64,
    ) -> Result<Self, ScenarioError> {
        scenario.validate()?;
        let positive = |x: f64| x.is_finite() && x > 0.0;
        let checks = [
            ("config.near_miss_time", config.near_miss_time >= 0.0),
            (
                "config.near_miss_accel",
                config.near_miss_accel.is_none_or(|a| a >= 0.0),
            ),
            (
                "config.obstacles.polygon_disc_radius",
                positive(config.obstacles.polygon_disc_radius),
            ),
            (
                "config.traffic.awareness_range",
                config.traffic.awareness_range >= 0.0,
            ),
            (
                "config.traffic.stand_on_act_tcpa",
                config.traffic.stand_on_act_tcpa >= 0.0,
            ),
            (
                "config.traffic.pass_distance",
                config.traffic.pass_distance.is_none_or(|d| d >= 0.0),
            ),
            (
                "config.traffic.lookahead_lengths",
                positive(config.traffic.lookahead_lengths),
            ),
            (
                "config.traffic.acceptance_lengths",
                config.traffic.acceptance_lengths >= 0.0,
            ),
            (
                "config.traffic.static_horizon",
                config.traffic.static_horizon >= 0.0,
            ),
        ];
        for (path, ok) in checks {
            if !ok {
                return Err(ScenarioError::new(path, "out of range"));
            }
        }
        let own_spec = &scenario.own_ship.ship;
        let own_preset = own_spec.resolve_preset("own_ship.ship")?;
        let n_agents = scenario.agents.len() + 1;
        let mut ships = Vec::with_capacity(scenario.targets.len() + n_agents);
        let state_of = |spec: &crate::scenario::ShipSpec| {
            VesselState::new(spec.position(), spec.heading, spec.speed)
        };
        ships.push(Ship {
            id: own_spec.id.unwrap_or(0),
            name: own_spec.name.clone(),
            role: ShipRole::Own,
            preset: own_preset,
            state: state_of(own_spec),
            velocity: Vec2::zeros(),
            radius: own_preset.collision_radius(),
        });
        let mut taken: Vec<u32> = scenario
            .agents
            .iter()
            .map(|a| &a.ship)
            .chain(scenario.targets.iter().map(|t| &t.ship))
            .filter_map(|s| s.id)
            .collect();
        let mut next_id = 1;
        for (i, a) in scenario.agents.iter().enumerate() {
            let preset = a.ship.resolve_preset(&format!("agents[{i}].ship"))?;
            let id = a.ship.id.unwrap_or_else(|| {
                while taken.contains(&next_id) || next_id == ships[0].id {
                    next_id += 1;
                }
                taken.push(next_id);
                next_id
            });
            ships.push(Ship {
                id,
                name: a.ship.name.clone(),
                role: ShipRole::Agent,
                preset,
                state: state_of(&a.ship),
                velocity: Vec2::zeros(),
                radius: preset.collision_radius(),
            });
        }
        let mut specs = Vec::with_capacity(scenario.targets.len());
        for (i, t) in scenario.targets.iter().enumerate() {
            let preset = t.ship.resolve_preset(&format!("targets[{i}].ship"))?;
            let id = t.ship.id.unwrap_or_else(|| {
                while taken.contains(&next_id) || next_id == ships[0].id {
                    next_id += 1;
                }
                taken.push(next_id);
                next_id
            });
            let mut state = state_of(&t.ship);
            if matches!(t.behaviour, crate::scenario::Behaviour::Anchored) {
                state.speed = 0.0;
            }
            specs.push((preset, state, &t.behaviour));
            ships.push(Ship {
                id,
                name: t.ship.name.clone(),
                role: ShipRole::Target(BehaviourKind::ConstantVelocity),
                preset,
                state,
                velocity: Vec2::zeros(),
                radius: preset.collision_radius(),
            });
        }
        let obstacles = Obstacles::new(&scenario.obstacles, &config.obstacles);
        let traffic = Traffic::new(
            &specs,
            &obstacles,
            &scenario.colreg,
            &config.traffic,
            scenario.dt,
        )
        .map_err(sim_err("targets"))?;
        for (ship, agent) in ships[n_agents..].iter_mut().zip(traffic.agents()) {
            ship.role = ShipRole::Target(agent.kind());
        }
        let disturbance = Disturbance::new(scenario.disturbances, splitmix64(seed ^ 0x6469_7374))
            .map_err(sim_err("disturbances"))?;
        let sensor_seed = seed ^ 0x7365_6e73 ^ stream.wrapping_mul(0x9e37_79b9_7f4a_7c15);
        let sensor =
            Sensor::new(scenario.sensor, splitmix64(sensor_seed)).map_err(sim_err("sensor"))?;
        let n = ships.len();
        let n_targets = n - 1;
        let tracker = match scenario.sensor.tracking {
            Some(t) => {
                Some(Tracker::new(t, &scenario.sensor, n_targets).map_err(sim_err("sensor"))?)
            }
            None => None,
        };
        let max_radius = ships.iter().map(|s| s.radius).fold(0.0, f64::max);
        // Cells the size of the behaviours' search range keep those queries to a few cells;
        // collision queries are much smaller and touch one to four.
        let cell = config
            .traffic
            .awareness_range
            .max(4.0 * max_radius)
            .max(1.0);
        let limit_steps = ((scenario.time_limit / scenario.dt) - 1e-9).ceil().max(1.0) as u64;
        let step_cache = (0..n)
            .map(|i| match i.checked_sub(n_agents) {
                None => ShipStepCache::UNSET,
                Some(t) => ShipStepCache {
                    anchored: traffic.is_anchored(t),
                    command: traffic
                        .fixed_command(t)
                        .unwrap_or(ShipStepCache::UNSET.command),
                    ..ShipStepCache::UNSET
                },
            })
            .collect();
        let deciding = (0..n - n_agents)
            .filter(|&t| traffic.fixed_command(t).is_none())
            .collect();
        let tracked = tracker.is_some();
        let mut world = Self {
            config,
            colreg: scenario.colreg,
            dt: scenario.dt,
            limit_steps,
            goal: Vec2::new(scenario.own_ship.goal[0], scenario.own_ship.goal[1]),
            goal_radius: scenario.own_ship.goal_radius,
            bounds: scenario.bounds,
            ships,
            n_agents,
            absent: vec![false; n],
            traffic,
            disturbance,
            sensor,
            tracker,
            trackers: vec![EncounterTracker::new(); n_targets],
            step: 0,
            events: StepEvents::with_capacity(n_targets, obstacles.len()),
            previous_pairs: Vec::with_capacity(n_targets),
            obstacles,
            views: Vec::with_capacity(n),
            positions: Vec::with_capacity(n),
            deciding,
            contacts: Vec::with_capacity(n_targets),
            detections: Vec::with_capacity(if tracked { n_targets } else { 0 }),
            gaps: Vec::with_capacity(scenario.obstacles.len() + 1),
            grid: HashGrid::new(n, cell),
            max_radius,
            own_reach: None,
            step_cache,
        };
        world.refresh();
        world.evaluate(0.0);
        Ok(world)
    }
}
