//! The world an episode steps: own ship, target ships with their behaviours, static obstacles,
//! disturbances, the sensor and the per-pair encounter roles, advanced one decision interval
//! at a time with the events of each step. In a multi-agent scenario the other learning ships
//! follow own ship (ships `1..n_agents`): commanded from outside like own ship, drifting as
//! it does, targets of own ship like any other (see `multi`).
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
//!    pair are updated, and the sensor observes the targets (and, with
//!    [`crate::SensorConfig::tracking`], the contact tracks take the detections in).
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
//!
//! Here: the world's types and queries; `build` (from a scenario), `step` (one interval),
//! `events` (what a step reports) and `multi` (the other agents' commands, ships that leave, a
//! world that follows another's states). Uses `traffic`, `scenario`, `sea`, `colreg`, `vessel` and
//! the shared files; never `shield`, `env` or `batch`.

mod build;
mod events;
mod multi;
mod step;

pub use events::{Collision, NearMiss, OtherBody, PairReport, StepEvents, TrafficCollision};
use step::ShipStepCache;

use searoom_geometry::Vcs;

use crate::Vec2;
use crate::angle::{course_difference, relative_bearing, unit};
use crate::colreg::{ColregConfig, Encounter, EncounterTracker, classify_sector};
use crate::scenario::Bounds;
use crate::sea::disturbance::Disturbance;
use crate::sea::obstacles::{ObstacleConfig, Obstacles};
use crate::sea::spatial::HashGrid;
use crate::traffic::{BehaviourKind, ShipView, Traffic, TrafficConfig};
use crate::vessel::reach::ReachableSet;
use crate::vessel::sensor::{Contact, Sensor};
use crate::vessel::track::{TrackCovariance, Tracker};
use crate::vessel::{VesselPreset, VesselState};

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
    /// The ship the policy commands: the point of view of this world.
    Own,
    /// Another learning ship of a multi-agent world, commanded by its own policy and shield
    /// (see [`crate::multi`]): a contact like a target from this world's point of view.
    Agent,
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
    /// Own ship first, then the other learning ships, then the targets in scenario order.
    ships: Vec<Ship>,
    /// Learning ships (own ship and the other agents), the first ships.
    n_agents: usize,
    /// Per ship: it has left the world (an agent at its goal or after a collision). It no
    /// longer moves, collides, or is sensed, and the traffic no longer sees it.
    absent: Vec<bool>,
    traffic: Traffic,
    obstacles: Obstacles,
    disturbance: Disturbance,
    sensor: Sensor,
    /// The contact tracks, when the sensor is tracked.
    tracker: Option<Tracker>,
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
    /// This step's raw detections, when tracked (else they are `contacts`).
    detections: Vec<Contact>,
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

impl World {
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

    /// Learning ships: own ship and the other agents, which are the first targets (1 for a
    /// single-agent world).
    pub fn n_agents(&self) -> usize {
        self.n_agents
    }

    /// Whether ship `ship` (own ship 0, then the targets) has left the world.
    pub fn is_absent(&self, ship: usize) -> bool {
        self.absent.get(ship).copied().unwrap_or(false)
    }

    /// The static obstacles (outlines and shield discs).
    pub fn obstacles(&self) -> &Obstacles {
        &self.obstacles
    }

    /// The targets' behaviour states.
    pub fn traffic(&self) -> &Traffic {
        &self.traffic
    }

    /// What own ship senses of the targets now (`Contact::index` is the target index): the
    /// tracks when the sensor is tracked, else this step's detections.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// The covariance of each of [`World::contacts`] when tracked; empty for raw detections
    /// (which carry no estimate of their error: the shield takes them as exact).
    pub fn contact_covariances(&self) -> &[TrackCovariance] {
        self.tracker.as_ref().map_or(&[], Tracker::covariances)
    }

    /// The contact tracks, when the sensor is tracked.
    pub fn tracker(&self) -> Option<&Tracker> {
        self.tracker.as_ref()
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
