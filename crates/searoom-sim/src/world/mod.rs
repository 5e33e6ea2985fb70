//! The world an episode steps: own ship, target ships with their behaviours, static obstacles,
//! disturbances, the sensor and the per-pair encounter roles, advanced one decision interval
//! at a time with the events of each step.
//!
//! Order within [`World::step`] (all targets decide on the same snapshot, so the result does
//! not depend on their order):
//! 1. the drift for the interval is read from the disturbances (held over it, as the VCS
//!    assumes);
//! 2. every target decides its command ([`crate::traffic`]) from the true states at the start;
//! 3. own ship and the targets advance by [`crate::advance`] with their presets (a steady ship
//!    asked to hold its heading and speed moves along the straight line that `advance` would
//!    integrate, in closed form): own ship drifts
//!    with current plus wind leeway; targets drift with the current only when
//!    [`WorldConfig::targets_drift`] (the default: a uniform current moves every hull alike and
//!    so leaves relative motion unchanged; leeway is configured for own ship); anchored targets
//!    do not move;
//! 4. the disturbances advance, velocities over ground are refreshed with the next interval's
//!    drift, the spatial index is rebuilt;
//! 5. events are computed from the true states, the encounter trackers of every (own, target)
//!    pair are updated, and the sensor observes the targets.
//!
//! Definitions used by the events:
//! - collision: hull discs overlap, centre distance `< r_own + r_target` with the collision
//!   radius [`VesselPreset::collision_radius`] (`sqrt(L^2 + B^2) / 2`); with a static obstacle,
//!   own ship's centre closer than `r_own` to the obstacle's outline (see [`crate::sea::obstacles`]);
//! - near miss (no collision): centre distance below eq. 4's
//!   `d_safe = r_OR + v_OR T + a_max T^2 / 2`, with `v_OR` the relative speed over ground,
//!   `T = WorldConfig::near_miss_time` and `a_max` the target's `accel_max` (or
//!   `WorldConfig::near_miss_accel`); for a static obstacle the distance is measured from own
//!   ship's centre to the outline, with `r_OR = r_own`, `v_OR` own speed over ground, `a_max = 0`;
//! - goal reached: own ship's centre within `goal_radius` of the goal;
//! - out of bounds: own ship's centre outside the scenario's bounds;
//! - time limit: `time_limit / dt` intervals done (rounded up).
//!
//! Nothing allocates after [`World::new`]: every buffer is sized there.

use searoom_geometry::{Vcs, d_safe_unchecked};

use crate::Vec2;
use crate::angle::{course_difference, relative_bearing, unit, wrap_pi};
use crate::colreg::{
    ColregConfig, Encounter, EncounterTracker, Pose, assess_for_tracker, classify_sector,
};
use crate::scenario::source::splitmix64;
use crate::scenario::{Bounds, Scenario, ScenarioError};
use crate::sea::disturbance::Disturbance;
use crate::sea::obstacles::{ObstacleConfig, Obstacles};
use crate::sea::spatial::{HashGrid, LINEAR_MAX};
use crate::traffic::{BehaviourKind, Context, ShipView, Traffic, TrafficConfig};
use crate::vessel::dynamics::execute_from;
use crate::vessel::reach::ReachableSet;
use crate::vessel::sensor::{Contact, Kinematics, Sensor};
use crate::vessel::{Command, VesselPreset, VesselState};

/// World parameters that are not part of a scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldConfig {
    /// `T` of eq. 4 for the near-miss check (s). Default 5 s: a few decision intervals, so a
    /// near miss is a pair that a short sudden manoeuvre could bring into contact.
    pub near_miss_time: f64,
    /// `a_max` of eq. 4 for the near-miss check (m/s^2); `None`: the target's `accel_max`.
    pub near_miss_accel: Option<f64>,
    /// Whether targets drift with the current.
    pub targets_drift: bool,
    /// Static-obstacle discs.
    pub obstacles: ObstacleConfig,
    /// Target behaviours.
    pub traffic: TrafficConfig,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            near_miss_time: 5.0,
            near_miss_accel: None,
            targets_drift: true,
            obstacles: ObstacleConfig::default(),
            traffic: TrafficConfig::default(),
        }
    }
}

/// Own ship or a target with its behaviour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShipRole {
    /// The ship the policy commands.
    Own,
    /// A target ship.
    Target(BehaviourKind),
}

/// A ship's identity, parameters and true state.
#[derive(Debug, Clone, PartialEq)]
pub struct Ship {
    /// Identifier from the scenario (own ship 0 unless given; targets in order otherwise).
    pub id: u32,
    /// Name from the scenario.
    pub name: Option<String>,
    /// Own ship or target.
    pub role: ShipRole,
    /// Size and manoeuvring parameters (length, beam, limits).
    pub preset: VesselPreset,
    /// True state (position, heading, speed through the water, yaw rate).
    pub state: VesselState,
    /// Velocity over ground for the coming interval (through the water plus its drift).
    pub velocity: Vec2,
    /// Collision radius (m), [`VesselPreset::collision_radius`].
    pub radius: f64,
}

/// Who own ship (or a target) met.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OtherBody {
    /// A target ship: its index in [`World::targets`] and its id.
    Target {
        /// Index in [`World::targets`].
        index: usize,
        /// Scenario id.
        id: u32,
    },
    /// A static obstacle: its index in the scenario's `obstacles`.
    Obstacle {
        /// Index in the scenario's obstacles.
        index: usize,
    },
}

/// Own ship's hull overlaps another body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collision {
    /// With whom.
    pub other: OtherBody,
    /// Centre distance to the target, or own centre to the obstacle's outline (m).
    pub distance: f64,
}

/// Own ship came closer than `d_safe` without colliding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearMiss {
    /// With whom.
    pub other: OtherBody,
    /// Centre distance to the target, or own centre to the obstacle's outline (m).
    pub distance: f64,
    /// The eq. 4 threshold it fell below (m).
    pub d_safe: f64,
}

/// Two targets, or a target and an obstacle, overlap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrafficCollision {
    /// Index of the first target in [`World::targets`].
    pub target: usize,
    /// The other body (a target with a larger index, or an obstacle).
    pub other: OtherBody,
}

/// Own ship and one target at the end of a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairReport {
    /// Index of the target in [`World::targets`].
    pub index: usize,
    /// Its id.
    pub id: u32,
    /// Centre distance (m).
    pub range: f64,
    /// Time to the closest point of approach (s; negative when diverging).
    pub tcpa: f64,
    /// Distance at the closest point of approach from now on (m).
    pub dcpa: f64,
    /// Whether the risk gate holds now.
    pub risk: bool,
    /// The role held with hysteresis ([`EncounterTracker`]), own ship's point of view.
    pub encounter: Encounter,
}

/// The events of one step, in buffers sized when the world was built.
#[derive(Debug, Clone, Default)]
pub struct StepEvents {
    step: u64,
    time: f64,
    collisions: Vec<Collision>,
    near_misses: Vec<NearMiss>,
    traffic_collisions: Vec<TrafficCollision>,
    traffic_collisions_dropped: usize,
    pairs: Vec<PairReport>,
    goal_distance: f64,
    goal_reached: bool,
    out_of_bounds: bool,
    time_limit: bool,
}

impl StepEvents {
    fn with_capacity(n_targets: usize, n_obstacles: usize) -> Self {
        Self {
            collisions: Vec::with_capacity(n_targets + n_obstacles),
            near_misses: Vec::with_capacity(n_targets + n_obstacles),
            traffic_collisions: Vec::with_capacity(4 * n_targets + n_obstacles + 4),
            pairs: Vec::with_capacity(n_targets),
            ..Default::default()
        }
    }

    fn clear(&mut self) {
        self.collisions.clear();
        self.near_misses.clear();
        self.traffic_collisions.clear();
        self.traffic_collisions_dropped = 0;
        self.pairs.clear();
    }

    /// Intervals done.
    pub fn step(&self) -> u64 {
        self.step
    }
    /// Simulated time at the end of the step (s).
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Own ship's collisions (at most one per body).
    pub fn collisions(&self) -> &[Collision] {
        &self.collisions
    }
    /// Own ship's near misses (bodies it collides with are not listed here).
    pub fn near_misses(&self) -> &[NearMiss] {
        &self.near_misses
    }
    /// Collisions among the traffic (not involving own ship).
    pub fn traffic_collisions(&self) -> &[TrafficCollision] {
        &self.traffic_collisions
    }
    /// Traffic collisions beyond the buffer's capacity, counted but not listed.
    pub fn traffic_collisions_dropped(&self) -> usize {
        self.traffic_collisions_dropped
    }
    /// One report per target, in target order.
    pub fn pairs(&self) -> &[PairReport] {
        &self.pairs
    }
    /// Own ship's centre distance to the goal (m).
    pub fn goal_distance(&self) -> f64 {
        self.goal_distance
    }
    /// Own ship is within the goal radius.
    pub fn goal_reached(&self) -> bool {
        self.goal_reached
    }
    /// Own ship is outside the bounds.
    pub fn out_of_bounds(&self) -> bool {
        self.out_of_bounds
    }
    /// The time limit is reached.
    pub fn time_limit(&self) -> bool {
        self.time_limit
    }
    /// Whether own ship collided with anything.
    pub fn collided(&self) -> bool {
        !self.collisions.is_empty()
    }
    /// Collision, goal or out of bounds: the episode ends on its own terms.
    pub fn terminated(&self) -> bool {
        self.collided() || self.goal_reached || self.out_of_bounds
    }
}

/// A running world. See the module docs for what a step does.
#[derive(Debug, Clone)]
pub struct World {
    config: WorldConfig,
    colreg: ColregConfig,
    dt: f64,
    limit_steps: u64,
    goal: Vec2,
    goal_radius: f64,
    bounds: Option<Bounds>,
    /// Own ship first, then the targets in scenario order.
    ships: Vec<Ship>,
    traffic: Traffic,
    obstacles: Obstacles,
    disturbance: Disturbance,
    sensor: Sensor,
    trackers: Vec<EncounterTracker>,
    step: u64,
    events: StepEvents,
    /// The pairs of the state before the last step (swapped with `events.pairs`, not copied).
    previous_pairs: Vec<PairReport>,
    // Per-step buffers.
    views: Vec<ShipView>,
    positions: Vec<Vec2>,
    /// The targets that decide their command each step.
    deciding: Vec<usize>,
    contacts: Vec<Contact>,
    gaps: Vec<(usize, f64)>,
    grid: HashGrid,
    max_radius: f64,
    /// Own ship's reachable set for the coming interval once [`World::own_vcs_kept`] has built
    /// it, for the next step's dynamics.
    own_reach: Option<ReachableSet>,
    /// Per ship, what every step reads besides the ship itself, in one buffer (each separate
    /// buffer costs a cache miss per step once many worlds share the caches).
    step_cache: Vec<ShipStepCache>,
}

/// Per ship: its heading and speed at the last refresh with what they give (reused while it
/// holds them: most targets, most steps), whether it is anchored and its command.
#[derive(Debug, Clone, Copy)]
struct ShipStepCache {
    heading: f64,
    speed: f64,
    /// `unit(heading)`.
    unit: Vec2,
    /// `unit(heading) * speed`.
    velocity: Vec2,
    /// A target that stays where it is.
    anchored: bool,
    /// A target's command for the coming interval (a fixed one is set once, at the start).
    command: Command,
}

impl ShipStepCache {
    const UNSET: Self = Self {
        heading: f64::NAN,
        speed: f64::NAN,
        unit: Vec2::new(f64::NAN, f64::NAN),
        velocity: Vec2::new(f64::NAN, f64::NAN),
        anchored: false,
        command: Command {
            speed: 0.0,
            heading: 0.0,
        },
    };

    fn update(&mut self, s: &VesselState) {
        if self.heading != s.heading {
            self.heading = s.heading;
            self.unit = unit(s.heading);
            self.speed = f64::NAN;
        }
        if self.speed != s.speed {
            self.speed = s.speed;
            // As `VesselState::velocity_through_water`.
            self.velocity = self.unit * s.speed;
        }
    }
}

/// Rounding-level agreement that counts as "already there" for [`advance_ship`].
const STEADY_TOL: f64 = 1e-12;

/// [`crate::advance`] (with `reach`, the ship's reachable set for `dt`, when known), with a
/// steady ship asked to hold (yaw rate, speed and heading already those of the command, to
/// rounding) moved along the straight line the dynamics integrate, in closed form: the result
/// agrees with `advance` to rounding and costs no integration. `cache` holds the ship's
/// [`VesselState::velocity_through_water`] and heading unit vector, kept from the last refresh.
fn advance_ship(
    preset: &VesselPreset,
    state: &VesselState,
    cache: &ShipStepCache,
    command: &Command,
    dt: f64,
    drift: Vec2,
    reach: Option<&ReachableSet>,
) -> VesselState {
    let steady = state.yaw_rate.abs() <= STEADY_TOL
        && (command.speed - state.speed).abs() <= STEADY_TOL * (1.0 + state.speed)
        && {
            let dh = command.heading - state.heading;
            dh.abs() <= STEADY_TOL || wrap_pi(dh).abs() <= STEADY_TOL
        }
        && state.speed >= preset.speed_min
        && state.speed <= preset.speed_max;
    if steady {
        let mut next = *state;
        next.position += (cache.velocity + drift) * dt;
        return next;
    }
    let reach = match reach {
        Some(r) => *r,
        None => match ReachableSet::new(preset, state, dt) {
            Ok(r) => r,
            Err(_) => return *state,
        },
    };
    // The kept unit is unit(heading) of this very state (refresh follows every change).
    let unit = (cache.heading == state.heading).then_some(cache.unit);
    execute_from(preset, state, unit, &reach.plan(command), drift)
}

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
        let mut ships = Vec::with_capacity(scenario.targets.len() + 1);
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
        let mut taken: Vec<u32> = scenario.targets.iter().filter_map(|t| t.ship.id).collect();
        let mut next_id = 1;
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
        );
        for (ship, agent) in ships[1..].iter_mut().zip(traffic.agents()) {
            ship.role = ShipRole::Target(agent.kind());
        }
        let disturbance = Disturbance::new(scenario.disturbances, splitmix64(seed ^ 0x6469_7374))
            .map_err(sim_err("disturbances"))?;
        let sensor = Sensor::new(scenario.sensor, splitmix64(seed ^ 0x7365_6e73))
            .map_err(sim_err("sensor"))?;
        let n = ships.len();
        let n_targets = n - 1;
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
            .map(|i| match i.checked_sub(1) {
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
        let deciding = (0..n_targets)
            .filter(|&t| traffic.fixed_command(t).is_none())
            .collect();
        let mut world = Self {
            config,
            colreg: scenario.colreg,
            dt: scenario.dt,
            limit_steps,
            goal: Vec2::new(scenario.own_ship.goal[0], scenario.own_ship.goal[1]),
            goal_radius: scenario.own_ship.goal_radius,
            bounds: scenario.bounds,
            ships,
            traffic,
            disturbance,
            sensor,
            trackers: vec![EncounterTracker::new(); n_targets],
            step: 0,
            events: StepEvents::with_capacity(n_targets, obstacles.len()),
            previous_pairs: Vec::with_capacity(n_targets),
            obstacles,
            views: Vec::with_capacity(n),
            positions: Vec::with_capacity(n),
            deciding,
            contacts: Vec::with_capacity(n_targets),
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

    fn target_drift(&self) -> Vec2 {
        if self.config.targets_drift {
            self.disturbance.current()
        } else {
            Vec2::zeros()
        }
    }

    /// Velocities over ground for the coming interval, the views (for the targets that
    /// decide) and the index. A world whose traffic never decides builds no views, and one
    /// with few ships no positions (its index scans every ship): both would be written every
    /// step and read by nothing.
    fn refresh(&mut self) {
        let own_drift = self.disturbance.drift();
        let target_drift = self.target_drift();
        for (i, (ship, cache)) in self.ships.iter_mut().zip(&mut self.step_cache).enumerate() {
            cache.update(&ship.state);
            ship.velocity = if i == 0 {
                cache.velocity + own_drift
            } else if cache.anchored {
                Vec2::zeros()
            } else {
                cache.velocity + target_drift
            };
        }
        self.views.clear();
        if !self.deciding.is_empty() {
            self.views.extend(self.ships.iter().map(|ship| ShipView {
                state: ship.state,
                velocity: ship.velocity,
                radius: ship.radius,
            }));
        }
        self.positions.clear();
        if self.ships.len() > LINEAR_MAX {
            self.positions
                .extend(self.ships.iter().map(|s| s.state.position));
            self.grid.rebuild(&self.positions);
        } else {
            self.grid.rebuild_linear(self.ships.len());
        }
        self.own_reach = None;
    }

    /// Advances one decision interval with own ship following `command` (speed through the
    /// water and heading, clamped by the autopilot to what is reachable).
    pub fn step(&mut self, command: Command) -> &StepEvents {
        let own_drift = self.disturbance.drift();
        let target_drift = self.target_drift();
        let cx = Context {
            colreg: &self.colreg,
            traffic: &self.config.traffic,
            dt: self.dt,
        };
        for &t in &self.deciding {
            self.step_cache[t + 1].command = self.traffic.decide(
                t,
                t + 1,
                &self.views,
                &self.grid,
                &self.obstacles,
                target_drift,
                &cx,
            );
        }
        let dt = self.dt;
        let own = &mut self.ships[0];
        own.state = advance_ship(
            &own.preset,
            &own.state,
            &self.step_cache[0],
            &command,
            dt,
            own_drift,
            self.own_reach.as_ref(),
        );
        for (ship, cache) in self.ships[1..].iter_mut().zip(&self.step_cache[1..]) {
            if cache.anchored {
                continue;
            }
            ship.state = advance_ship(
                &ship.preset,
                &ship.state,
                cache,
                &cache.command,
                dt,
                target_drift,
                None,
            );
        }
        self.disturbance.advance(dt);
        self.step += 1;
        self.refresh();
        self.evaluate(dt);
        &self.events
    }

    /// [`World::step`] with own ship asked for a velocity over ground (m/s): the command that
    /// yields it under the present drift (a zero velocity through the water keeps the heading).
    pub fn step_velocity(&mut self, velocity: Vec2) -> &StepEvents {
        let command = Command::from_velocity_over_ground(
            velocity,
            self.disturbance.drift(),
            self.ships[0].state.heading,
        );
        self.step(command)
    }

    /// Events, encounter roles and contacts of the present state.
    fn evaluate(&mut self, dt: f64) {
        std::mem::swap(&mut self.previous_pairs, &mut self.events.pairs);
        let Self {
            config,
            colreg,
            ships,
            obstacles,
            trackers,
            events,
            gaps,
            grid,
            ..
        } = self;
        events.clear();
        events.step = self.step;
        events.time = self.step as f64 * self.dt;
        let own = &ships[0];
        let t_nm = config.near_miss_time;
        let own_pose = Pose {
            position: own.state.position,
            heading: own.state.heading,
            velocity: own.velocity,
        };
        for (i, target) in ships[1..].iter().enumerate() {
            let other = OtherBody::Target {
                index: i,
                id: target.id,
            };
            let target_pose = Pose {
                position: target.state.position,
                heading: target.state.heading,
                velocity: target.velocity,
            };
            let role_held = trackers[i].role() != Encounter::None;
            let a = assess_for_tracker(&own_pose, &target_pose, colreg, role_held);
            // The assessment's range is this pair's centre distance: one root per pair.
            let distance = a.range;
            let v = own.velocity - target.velocity;
            let r_or = own.radius + target.radius;
            if distance < r_or {
                events.collisions.push(Collision { other, distance });
            } else {
                let a = config.near_miss_accel.unwrap_or(target.preset.accel_max);
                // Radii, accelerations and the time were validated with the scenario and config.
                let threshold = d_safe_unchecked(r_or, v.norm(), t_nm, a);
                if distance < threshold {
                    events.near_misses.push(NearMiss {
                        other,
                        distance,
                        d_safe: threshold,
                    });
                }
            }
            let encounter = trackers[i].update(&a, colreg, dt);
            events.pairs.push(PairReport {
                index: i,
                id: target.id,
                range: a.range,
                tcpa: a.cpa.tcpa,
                dcpa: a.cpa.dcpa,
                risk: a.risk,
                encounter,
            });
        }
        if !obstacles.is_empty() {
            let reach = d_safe_unchecked(own.radius, own.velocity.norm(), t_nm, 0.0);
            obstacles.gaps_below(own.state.position, reach, gaps);
            for &(index, gap) in gaps.iter() {
                let other = OtherBody::Obstacle { index };
                if gap < own.radius {
                    events.collisions.push(Collision {
                        other,
                        distance: gap,
                    });
                } else {
                    events.near_misses.push(NearMiss {
                        other,
                        distance: gap,
                        d_safe: reach,
                    });
                }
            }
        }
        // Traffic among itself: through the index, each pair once.
        let reach_all = 2.0 * self.max_radius;
        for i in 1..ships.len() {
            let si = &ships[i];
            let pi = si.state.position;
            let push = |ev: &mut StepEvents, c: TrafficCollision| {
                if ev.traffic_collisions.len() < ev.traffic_collisions.capacity() {
                    ev.traffic_collisions.push(c);
                } else {
                    ev.traffic_collisions_dropped += 1;
                }
            };
            grid.for_each_candidate_from(i + 1, pi, reach_all, |j| {
                let sj = &ships[j];
                // Squares: no root per pair (a few dozen pairs per step with 8 ships).
                let r = si.radius + sj.radius;
                if (sj.state.position - pi).norm_squared() < r * r {
                    push(
                        events,
                        TrafficCollision {
                            target: i - 1,
                            other: OtherBody::Target {
                                index: j - 1,
                                id: sj.id,
                            },
                        },
                    );
                }
            });
            if !obstacles.is_empty() {
                obstacles.gaps_below(pi, si.radius, gaps);
                for &(index, _) in gaps.iter() {
                    push(
                        events,
                        TrafficCollision {
                            target: i - 1,
                            other: OtherBody::Obstacle { index },
                        },
                    );
                }
            }
        }
        let own = &ships[0];
        events.goal_distance = (own.state.position - self.goal).norm();
        events.goal_reached = events.goal_distance <= self.goal_radius;
        events.out_of_bounds = self.bounds.is_some_and(|b| !b.contains(own.state.position));
        events.time_limit = self.step >= self.limit_steps;

        self.sensor.observe_each(
            self.ships[0].state.position,
            self.ships[1..].iter().map(|s| Kinematics {
                position: s.state.position,
                velocity: s.velocity,
            }),
            &mut self.contacts,
        );
    }

    /// The events of the last step (of the initial state before the first step).
    pub fn events(&self) -> &StepEvents {
        &self.events
    }

    /// Target `target`'s relative bearing from own bow now (degrees, clockwise, `[0, 360)`),
    /// as [`crate::colreg::assess`] gives it. Worked out on demand: a step needs it only when
    /// a role is taken up, so [`PairReport`] does not carry it.
    pub fn bearing_deg(&self, target: usize) -> f64 {
        let (own, t) = (&self.ships[0], &self.ships[target + 1]);
        relative_bearing(own.state.position, own.state.heading, t.state.position).to_degrees()
    }

    /// Target `target`'s heading relative to own heading now (degrees, clockwise, `[0, 360)`).
    pub fn course_difference_deg(&self, target: usize) -> f64 {
        let (own, t) = (&self.ships[0], &self.ships[target + 1]);
        course_difference(own.state.heading, t.state.heading).to_degrees()
    }

    /// The sector classification of target `target` now, whatever the risk (see
    /// [`classify_sector`]).
    pub fn sector(&self, target: usize) -> Encounter {
        classify_sector(
            self.bearing_deg(target),
            self.course_difference_deg(target),
            &self.colreg,
        )
    }

    /// The pairs of [`StepEvents::pairs`] as they were before the last step (empty before the
    /// first).
    pub fn previous_pairs(&self) -> &[PairReport] {
        &self.previous_pairs
    }

    /// Own ship.
    pub fn own(&self) -> &Ship {
        &self.ships[0]
    }

    /// The targets, in scenario order.
    pub fn targets(&self) -> &[Ship] {
        &self.ships[1..]
    }

    /// Own ship first, then the targets.
    pub fn ships(&self) -> &[Ship] {
        &self.ships
    }

    /// The static obstacles (outlines and shield discs).
    pub fn obstacles(&self) -> &Obstacles {
        &self.obstacles
    }

    /// The targets' behaviour states.
    pub fn traffic(&self) -> &Traffic {
        &self.traffic
    }

    /// What own ship senses of the targets now (`Contact::index` is the target index).
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// Own ship's encounter role with each target (hysteresis held), in target order.
    pub fn trackers(&self) -> &[EncounterTracker] {
        &self.trackers
    }

    /// Own ship's drift over ground for the coming interval (current plus leeway, m/s).
    pub fn drift(&self) -> Vec2 {
        self.disturbance.drift()
    }

    /// The current for the coming interval (m/s).
    pub fn current(&self) -> Vec2 {
        self.disturbance.current()
    }

    /// The drift acting on the targets for the coming interval (m/s).
    pub fn target_drift_now(&self) -> Vec2 {
        self.target_drift()
    }

    /// Own ship's VCS for the coming interval, over ground: every velocity it admits is
    /// reached at the end of the interval by [`World::step_velocity`] (see [`crate::vessel::reach`]).
    pub fn own_vcs(&self) -> crate::Result<Vcs> {
        self.own_reach()?.vcs(self.disturbance.drift())
    }

    /// Own ship's reachable set for the coming interval (see [`crate::vessel::reach`]).
    pub fn own_reach(&self) -> crate::Result<ReachableSet> {
        match self.own_reach {
            Some(r) => Ok(r),
            None => {
                let own = &self.ships[0];
                ReachableSet::new(&own.preset, &own.state, self.dt)
            }
        }
    }

    /// [`World::own_vcs`], keeping the reachable set it comes from for the next step's
    /// dynamics (which then need not build it again).
    pub fn own_vcs_kept(&mut self) -> crate::Result<Vcs> {
        let drift = self.disturbance.drift();
        match &self.own_reach {
            Some(r) => r.vcs(drift),
            None => {
                let own = &self.ships[0];
                self.own_reach
                    .insert(ReachableSet::new(&own.preset, &own.state, self.dt)?)
                    .vcs(drift)
            }
        }
    }

    /// `unit(heading)` of ship `ship` (own ship 0, then the targets), kept from the last state
    /// change.
    pub fn heading_unit(&self, ship: usize) -> Vec2 {
        self.step_cache[ship].unit
    }

    /// Own ship's velocity over ground when it holds heading `heading` at `speed` through the
    /// water in the coming interval.
    pub fn own_velocity_for(&self, speed: f64, heading: f64) -> Vec2 {
        unit(heading) * speed + self.disturbance.drift()
    }

    /// Decision interval (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Intervals after which the time limit is reached (`time_limit / dt`, rounded up).
    pub fn limit_steps(&self) -> u64 {
        self.limit_steps
    }

    /// Intervals done.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dt
    }

    /// The goal and its radius (m).
    pub fn goal(&self) -> (Vec2, f64) {
        (self.goal, self.goal_radius)
    }

    /// The bounds, if any.
    pub fn bounds(&self) -> Option<Bounds> {
        self.bounds
    }

    /// Encounter thresholds.
    pub fn colreg(&self) -> &ColregConfig {
        &self.colreg
    }

    /// World parameters.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }
}
