//! The world: target behaviours do what they say, events fire exactly when they should, per-pair
//! CPA agrees with the geometry crate, stepping is deterministic, and the spatial index finds
//! what brute force finds.

#[path = "../common/mod.rs"]
mod common;

use common::*;
use proptest::prelude::*;
use searoom_sim::angle::{unit, wrap_pi};
use searoom_sim::geometry::{cpa, d_safe};
use searoom_sim::scenario::{AvoidanceCone, Behaviour, Bounds, NonCompliance, StaticObstacle};
use searoom_sim::{
    Command, CurrentConfig, CurrentVariation, Encounter, HashGrid, OtherBody, Pose, SensorConfig,
    Vec2, VesselPreset, WindConfig, World, colreg::assess,
};

mod behaviours;
mod dynamics;
mod events;
mod traffic;

const HOLD_NORTH: Command = Command {
    speed: 3.0,
    heading: NORTH,
};

fn deg(x: f64) -> f64 {
    x.to_radians()
}

fn usv_radius() -> f64 {
    VesselPreset::usv().collision_radius()
}

/// Runs `steps` intervals with own ship holding north, calling `f` after each.
fn run(world: &mut World, steps: usize, mut f: impl FnMut(&World)) {
    for _ in 0..steps {
        world.step(HOLD_NORTH);
        f(world);
    }
}

fn route_scenario(cyclic: bool, current: [f64; 2]) -> searoom_sim::Scenario {
    let b = Behaviour::Waypoints {
        waypoints: vec![[-1800.0, 0.0], [-1800.0, 200.0], [-2000.0, 200.0]],
        speed: Some(3.0),
        lookahead: None,
        cyclic,
    };
    let mut sc = scenario(vec![target([-2000.0, 0.0], EAST, 3.0, b)], vec![]);
    sc.disturbances.current = CurrentConfig {
        velocity: current,
        variation: CurrentVariation::Constant,
    };
    sc
}

/// The first step `k` at which `start - speed * k` falls below `threshold`.
fn first_below(start: f64, speed: f64, threshold: f64) -> u64 {
    ((start - threshold) / speed).floor() as u64 + 1
}

fn busy_scenario() -> searoom_sim::Scenario {
    let mut targets = Vec::new();
    for i in 0..12 {
        let a = i as f64 * 0.52;
        let pos = [600.0 * a.cos(), 400.0 + 600.0 * a.sin()];
        let heading = a + std::f64::consts::PI + 0.1 * (i % 3) as f64;
        let b = match i % 6 {
            0 => Behaviour::ConstantVelocity,
            1 => colreg(),
            2 => Behaviour::Colreg {
                cone: AvoidanceCone::Ivo,
                horizon: Some(120.0),
                waypoints: vec![[0.0, 400.0], [300.0, 900.0]],
            },
            3 => Behaviour::Waypoints {
                waypoints: vec![[0.0, 400.0], [-300.0, 0.0]],
                speed: None,
                lookahead: None,
                cyclic: true,
            },
            4 => Behaviour::NonCompliant {
                mode: NonCompliance::WrongWay,
            },
            _ => Behaviour::Anchored,
        };
        targets.push(target(pos, heading, 2.0 + 0.1 * i as f64, b));
    }
    let obstacles = vec![
        StaticObstacle::Disc {
            center: [100.0, 200.0],
            radius: 6.0,
        },
        StaticObstacle::Polygon {
            vertices: vec![[-200.0, 600.0], [-150.0, 600.0], [-150.0, 650.0]],
        },
    ];
    let mut sc = scenario(targets, obstacles);
    sc.disturbances.current = CurrentConfig {
        velocity: [0.2, -0.1],
        variation: CurrentVariation::OrnsteinUhlenbeck {
            sigma: 0.05,
            time_constant: 100.0,
        },
    };
    sc.disturbances.wind = WindConfig {
        velocity: [3.0, 1.0],
        gust_sigma: 1.0,
        ..Default::default()
    };
    sc.sensor = SensorConfig::rough();
    sc
}

fn history(seed: u64) -> Vec<u64> {
    let sc = busy_scenario();
    let mut w = World::new(&sc, seed).unwrap();
    let mut out = Vec::new();
    for k in 0..200 {
        let cmd = Command {
            speed: 2.5 + (k % 7) as f64 * 0.1,
            heading: NORTH + 0.3 * ((k / 20) as f64).sin(),
        };
        let ev = w.step(cmd);
        out.push(ev.collisions().len() as u64);
        out.push(ev.near_misses().len() as u64);
        out.push(ev.traffic_collisions().len() as u64);
        for p in ev.pairs() {
            out.extend([p.tcpa.to_bits(), p.dcpa.to_bits(), p.encounter as u64]);
        }
        for s in w.ships() {
            let st = s.state;
            out.extend([
                st.position.x.to_bits(),
                st.position.y.to_bits(),
                st.heading.to_bits(),
                st.speed.to_bits(),
                st.yaw_rate.to_bits(),
            ]);
        }
        for c in w.contacts() {
            out.extend([
                c.index as u64,
                c.position.x.to_bits(),
                c.velocity.y.to_bits(),
            ]);
        }
    }
    out
}

fn sc_current(sc: &searoom_sim::Scenario) -> Vec2 {
    let c = sc.disturbances.current.velocity;
    Vec2::new(c[0], c[1])
}
