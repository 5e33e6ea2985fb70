//! Turns an imported traffic situation ([`crate::scenario::trafficgen`]) into a [`Scenario`], so that
//! every reader of scenario files also reads DNV trafficgen / maritime-schema situations.
//!
//! Mapping (documented choices, each in one place here):
//! - Vessel type by size: hulls of at least [`LARGE_SHIP_LENGTH`] use the `large_ship` preset's
//!   manoeuvring parameters, smaller ones the `usv` preset; length and beam come from the file.
//!   A ship planned faster than its preset allows gets a `custom` preset whose `speed_max` is
//!   raised to 110 % of its fastest leg, so imported plans are never clipped.
//! - Headings are the files' courses over ground (searoom's scenarios start without drift).
//! - Own ship's goal is its last waypoint (or, with a single waypoint, where its course takes
//!   it in [`SINGLE_WAYPOINT_HORIZON`] seconds); the goal radius is two ship lengths.
//! - Targets with a route follow it by LOS at the first leg's speed (later legs' speeds are not
//!   carried over); targets with one waypoint hold course and speed.
//! - Ids are assigned 1, 2, ... in file order (files use strings or UUIDs); names are kept.
//! - A ship with an `initDelay` starts at its first waypoint at once (searoom has no delayed
//!   appearance); validation still rejects starts in collision.
//! - Time limit: 1.5 times own ship's route time, at least 10 decision intervals. Decision
//!   interval and encounter thresholds follow the own ship's scale (5 s and the large-ship
//!   thresholds for large ships, as the scenario families use).

use crate::Vec2;
use crate::colreg::ColregConfig;
use crate::scenario::trafficgen::{ImportedShip, TrafficSituation};
use crate::scenario::{Behaviour, OwnShipSpec, Scenario, ScenarioError, ShipSpec, TargetSpec};
use crate::vessel::VesselPreset;

/// Hulls at least this long (m) take the large-ship manoeuvring parameters.
pub const LARGE_SHIP_LENGTH: f64 = 30.0;

/// Look-ahead for a goal when own ship has a single waypoint (s).
pub const SINGLE_WAYPOINT_HORIZON: f64 = 1800.0;

fn is_large(ship: &ImportedShip) -> bool {
    ship.length_m >= LARGE_SHIP_LENGTH
}

fn ship_spec(ship: &ImportedShip, id: u32) -> ShipSpec {
    let name = if is_large(ship) { "large_ship" } else { "usv" };
    let base = VesselPreset::named(name).expect("built-in preset");
    let fastest = ship
        .leg_speeds_mps
        .iter()
        .copied()
        .fold(ship.speed_mps, f64::max);
    let (preset, custom) = if fastest > base.speed_max {
        let custom = VesselPreset {
            length: ship.length_m,
            beam: ship.beam_m,
            speed_max: 1.1 * fastest,
            ..base
        };
        ("custom".to_string(), Some(custom))
    } else {
        (name.to_string(), None)
    };
    let (length, beam) = if custom.is_some() {
        (None, None)
    } else {
        (Some(ship.length_m), Some(ship.beam_m))
    };
    ShipSpec {
        id: Some(id),
        name: Some(ship.name.clone()),
        preset,
        custom,
        length,
        beam,
        position: [ship.position.x, ship.position.y],
        heading: ship.course_rad,
        speed: ship.speed_mps,
    }
}

fn route_length(points: &[Vec2]) -> f64 {
    points.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

/// The scenario an imported situation describes (validated).
pub fn scenario_from_situation(
    situation: &TrafficSituation,
    name: &str,
) -> Result<Scenario, ScenarioError> {
    let own = &situation.own_ship;
    let large = is_large(own);
    let (dt, colreg) = if large {
        (5.0, ColregConfig::large_ship())
    } else {
        (1.0, ColregConfig::default())
    };
    let goal = if own.waypoints.len() >= 2 {
        *own.waypoints.last().expect("non-empty route")
    } else {
        own.position + own.velocity() * SINGLE_WAYPOINT_HORIZON
    };
    let route = if own.waypoints.len() >= 2 {
        route_length(&own.waypoints)
    } else {
        (goal - own.position).norm()
    };
    let time_limit = if own.speed_mps > 0.0 {
        (1.5 * route / own.speed_mps).max(10.0 * dt)
    } else {
        SINGLE_WAYPOINT_HORIZON
    };
    let targets = situation
        .target_ships
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let behaviour = if t.waypoints.len() >= 2 {
                Behaviour::Waypoints {
                    waypoints: t.waypoints[1..].iter().map(|p| [p.x, p.y]).collect(),
                    speed: t.leg_speeds_mps.first().copied().filter(|s| *s > 0.0),
                    lookahead: None,
                    cyclic: false,
                }
            } else {
                Behaviour::ConstantVelocity
            };
            TargetSpec {
                ship: ship_spec(t, i as u32 + 1),
                behaviour,
            }
        })
        .collect();
    let scenario = Scenario {
        name: situation.title.clone().unwrap_or_else(|| name.to_string()),
        family: None,
        seed: None,
        own_ship: OwnShipSpec {
            ship: ship_spec(own, 0),
            goal: [goal.x, goal.y],
            goal_radius: (2.0 * own.length_m).max(10.0),
        },
        agents: Vec::new(),
        targets,
        obstacles: Vec::new(),
        disturbances: Default::default(),
        sensor: Default::default(),
        colreg,
        time_limit,
        dt,
        bounds: None,
    };
    scenario.validate()?;
    Ok(scenario)
}
