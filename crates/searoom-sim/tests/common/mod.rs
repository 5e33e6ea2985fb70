//! Hand-built scenarios for the world tests.
#![allow(dead_code)]

use searoom_sim::scenario::{
    Behaviour, OwnShipSpec, Scenario, ShipSpec, StaticObstacle, TargetSpec,
};
use searoom_sim::{ColregConfig, DisturbanceConfig, SensorConfig};

pub const NORTH: f64 = std::f64::consts::FRAC_PI_2;
pub const SOUTH: f64 = -std::f64::consts::FRAC_PI_2;
pub const EAST: f64 = 0.0;
pub const WEST: f64 = std::f64::consts::PI;

pub fn ship(position: [f64; 2], heading: f64, speed: f64) -> ShipSpec {
    ShipSpec {
        id: None,
        name: None,
        preset: "usv".into(),
        custom: None,
        length: None,
        beam: None,
        position,
        heading,
        speed,
    }
}

pub fn target(position: [f64; 2], heading: f64, speed: f64, behaviour: Behaviour) -> TargetSpec {
    TargetSpec {
        ship: ship(position, heading, speed),
        behaviour,
    }
}

pub fn colreg() -> Behaviour {
    Behaviour::Colreg {
        cone: Default::default(),
        horizon: None,
        waypoints: vec![],
    }
}

/// Own ship at the origin heading north at 3 m/s, goal far ahead, no bounds.
pub fn scenario(targets: Vec<TargetSpec>, obstacles: Vec<StaticObstacle>) -> Scenario {
    Scenario {
        name: "test".into(),
        family: None,
        seed: None,
        own_ship: OwnShipSpec {
            ship: ship([0.0, 0.0], NORTH, 3.0),
            goal: [0.0, 5000.0],
            goal_radius: 10.0,
        },
        agents: Vec::new(),
        targets,
        obstacles,
        disturbances: DisturbanceConfig::default(),
        sensor: SensorConfig::default(),
        colreg: ColregConfig::default(),
        time_limit: 2000.0,
        dt: 1.0,
        bounds: None,
    }
}
