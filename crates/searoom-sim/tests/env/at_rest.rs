//! A ship stopped by the shield's infeasible fallback turns in place towards an escape.
//!
//! The case the soak found (`multi_ship` behind `vo`): own ship at rest, its heading pointing
//! at a ship on a collision course, every velocity of its one-step VCS (a narrow sector about
//! the heading) inside that ship's cone. Each step's fallback ranks zero best; before the turn
//! at rest a velocity of zero kept the heading, so the VCS never changed and own ship was
//! struck.

use super::*;
use searoom_sim::{Shield, ShieldConfig, ShieldMode};

/// Own ship at rest heading south at the origin; a USV 210 m south heading north at 3.5 m/s.
fn stopped_facing_a_threat() -> Scenario {
    let mut sc = scenario(vec![target([0.0, -210.0], NORTH, 3.5, cv())], Vec::new());
    sc.own_ship.ship = ship([0.0, 0.0], SOUTH, 0.0);
    sc.own_ship.goal = [0.0, -5000.0];
    sc.time_limit = 200.0;
    sc
}

#[test]
fn a_stopped_ship_facing_a_threat_turns_and_escapes() {
    let shield = Shield::new(ShieldConfig {
        mode: ShieldMode::Vo,
        ..ShieldConfig::default()
    })
    .unwrap();
    let (mut env, mut obs) = make(&stopped_facing_a_threat(), EnvConfig::default(), shield);
    // The policy asks to stay stopped throughout: the lowest speed, straight ahead.
    let stop = Action::Continuous([-1.0, 0.0]);
    let first = env.step(stop, &mut obs).unwrap();
    assert!(first.filter.infeasible, "{:?}", first.filter);
    assert_eq!(first.filter.executed, Vec2::zeros());
    let heading = first
        .filter
        .rest_heading
        .expect("a heading to turn to at rest");
    // Off the threat's track: at the VCS's top speed that heading clears the cone.
    assert!(
        (heading - SOUTH).abs() > 10f64.to_radians(),
        "rest heading {heading}"
    );
    let mut infeasible = 1;
    loop {
        let out = env.step(stop, &mut obs).unwrap();
        assert!(!out.events.collision, "struck at step {}", out.events.step);
        infeasible += u64::from(out.filter.infeasible);
        if out.filter.rest_heading.is_some() {
            assert!(out.filter.infeasible, "{:?}", out.filter);
            assert_eq!(out.filter.executed, Vec2::zeros());
        }
        if out.terminated || out.truncated {
            break;
        }
    }
    // Once turned, a velocity across the track is safe: the fallback is left within steps.
    assert!(infeasible < 15, "{infeasible} infeasible steps");
}

#[test]
fn a_feasible_step_at_rest_keeps_its_heading() {
    // The threat far enough off the track that staying stopped is safe: no turn.
    let mut sc = stopped_facing_a_threat();
    sc.targets[0].ship.position = [100.0, -210.0];
    let shield = Shield::new(ShieldConfig {
        mode: ShieldMode::Vo,
        ..ShieldConfig::default()
    })
    .unwrap();
    let (mut env, mut obs) = make(&sc, EnvConfig::default(), shield);
    let out = env.step(Action::Continuous([-1.0, 0.0]), &mut obs).unwrap();
    assert!(!out.filter.infeasible, "{:?}", out.filter);
    assert_eq!(out.filter.rest_heading, None);
    let heading = env.world().unwrap().own().state.heading;
    assert!((heading - SOUTH).abs() < 1e-12, "{heading}");
}
