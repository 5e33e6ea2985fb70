//! No allocation per step once a world is built, counted by an instrumented global allocator.
//! Its own binary without the test harness: the harness's threads allocate now and then, and
//! the count is process-wide.

mod common;

use std::alloc::System;

use common::*;
use searoom_sim::scenario::{AvoidanceCone, Behaviour, NonCompliance, StaticObstacle};
use searoom_sim::{
    Action, ActionKind, Command, CurrentConfig, CurrentVariation, DISCRETE_ACTIONS, Env, EnvConfig,
    FamilyParams, MultiEnv, SensorConfig, ShieldConfig, StepOutcome, Unshielded, WindConfig, World,
    generate_by_name, generate_multi,
};
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn main() {
    stepping_allocates_nothing();
    println!("test stepping_allocates_nothing ... ok");
    env_stepping_allocates_nothing();
    println!("test env_stepping_allocates_nothing ... ok");
    multi_env_stepping_allocates_nothing();
    println!("test multi_env_stepping_allocates_nothing ... ok");
    println!("3 passed, 0 failed");
}

fn stepping_allocates_nothing() {
    // Every behaviour, every obstacle kind, noisy sensing and every random disturbance, with
    // ships converging so that the avoidance (including infeasible selections) runs.
    let mut targets = Vec::new();
    for i in 0..24 {
        let a = i as f64 * std::f64::consts::TAU / 24.0;
        let pos = [400.0 * a.cos(), 300.0 + 400.0 * a.sin()];
        let b = match i % 7 {
            0 => Behaviour::ConstantVelocity,
            1 | 2 => colreg(),
            3 => Behaviour::Colreg {
                cone: AvoidanceCone::Vo,
                horizon: Some(100.0),
                waypoints: vec![[0.0, 300.0], [200.0, 600.0]],
            },
            4 => Behaviour::Waypoints {
                waypoints: vec![[0.0, 300.0], [-200.0, 0.0]],
                speed: Some(2.5),
                lookahead: None,
                cyclic: true,
            },
            5 => Behaviour::NonCompliant {
                mode: NonCompliance::WrongWay,
            },
            _ => Behaviour::Anchored,
        };
        targets.push(target(pos, a + std::f64::consts::PI, 3.0, b));
    }
    let obstacles = vec![
        StaticObstacle::Disc {
            center: [30.0, 150.0],
            radius: 5.0,
        },
        StaticObstacle::DiscChain {
            points: vec![[-100.0, 250.0], [-60.0, 330.0], [-20.0, 340.0]],
            radius: 3.0,
        },
        StaticObstacle::Polygon {
            vertices: vec![[60.0, 280.0], [120.0, 280.0], [120.0, 330.0]],
        },
    ];
    let mut sc = scenario(targets, obstacles);
    sc.disturbances.current = CurrentConfig {
        velocity: [0.2, 0.1],
        variation: CurrentVariation::OrnsteinUhlenbeck {
            sigma: 0.05,
            time_constant: 60.0,
        },
    };
    sc.disturbances.wind = WindConfig {
        velocity: [4.0, -2.0],
        gust_sigma: 1.0,
        ..Default::default()
    };
    sc.sensor = SensorConfig::rough();
    let mut world = World::new(&sc, 5).unwrap();

    let region = Region::new(GLOBAL);
    let mut events = 0usize;
    for k in 0..400 {
        let cmd = Command {
            speed: 3.0,
            heading: NORTH + 0.5 * (k as f64 * 0.05).sin(),
        };

        let ev = world.step(cmd);

        events += ev.near_misses().len() + ev.collisions().len() + ev.traffic_collisions().len();
        if k % 100 == 0 {
            world.step_velocity(world.own_vcs().unwrap().sample(0.5, 0.5));
        }
    }
    let stats = region.change();
    assert_eq!(
        (stats.allocations, stats.reallocations),
        (0, 0),
        "stepping allocated: {stats:?}"
    );
    // The run was not trivial.
    assert!(events > 0);
    assert!(
        world
            .traffic()
            .agents()
            .iter()
            .any(|a| a.encounters().next().is_some()),
        "some target holds an encounter"
    );
}

fn env_stepping_allocates_nothing() {
    // Traffic, obstacles (harbour), noise and both action kinds; episodes continue through
    // collisions so that every step runs the whole pipeline.
    let params = FamilyParams {
        n_ships: 16,
        ..FamilyParams::default()
    };
    let mut steps = 0usize;
    for (name, kind) in [
        ("multi_ship_rough", ActionKind::Continuous),
        ("harbour_rough", ActionKind::Discrete),
        ("imazu", ActionKind::Continuous),
    ] {
        let sc = generate_by_name(name, 3, &params).unwrap();
        let config = EnvConfig {
            action: kind,
            terminate_on_collision: false,
            ..EnvConfig::default()
        };
        let mut env = Env::new(config, Unshielded).unwrap();
        let mut obs = vec![0.0f32; env.observation_len()];
        env.reset(&sc, 9, &mut obs).unwrap();
        let region = Region::new(GLOBAL);
        let mut cost = 0.0;
        for k in 0..300 {
            let x = (k as f64 * 0.37).sin();
            let action = match kind {
                ActionKind::Continuous => Action::Continuous([x, (k as f64 * 0.11).cos()]),
                ActionKind::Discrete => Action::Discrete(k % DISCRETE_ACTIONS.len()),
            };
            let o = env.step(action, &mut obs).unwrap();
            cost += o.cost;
            steps += 1;
            if o.terminated || o.truncated {
                break;
            }
        }
        let stats = region.change();
        assert_eq!(
            (stats.allocations, stats.reallocations),
            (0, 0),
            "{name}: env stepping allocated: {stats:?}"
        );
        assert!(cost >= 0.0);
    }
    assert!(steps > 300, "the episodes ran: {steps} steps");
}

fn multi_env_stepping_allocates_nothing() {
    // Eight shielded agents on the circle, agents leaving on the way. The shields' buffers
    // grow to the largest step they meet: a first run of the same episode warms them up.
    let scenario = generate_multi("ma_circle", 4, 8).unwrap();
    let mut env = MultiEnv::new(EnvConfig::default(), ShieldConfig::default(), 8).unwrap();
    let mut obs = vec![0.0f32; 8 * env.observation_len()];
    let mut outcomes: Vec<Option<StepOutcome>> = vec![None; 8];
    let actions: Vec<Action> = (0..8)
        .map(|i| Action::Continuous([1.0, (i as f64 * 0.7).sin() * 0.3]))
        .collect();
    let mut steps = 0;
    for measured in [false, true] {
        env.reset(&scenario, 4, &mut obs).unwrap();
        let region = Region::new(GLOBAL);
        while !env.is_over() {
            env.step(&actions, &mut obs, &mut outcomes).unwrap();
            steps += usize::from(measured);
        }
        let stats = region.change();
        if measured {
            assert_eq!(
                (stats.allocations, stats.reallocations),
                (0, 0),
                "multi-agent stepping allocated: {stats:?}"
            );
        }
    }
    assert!(steps > 50, "the episode ran: {steps} steps");
}
