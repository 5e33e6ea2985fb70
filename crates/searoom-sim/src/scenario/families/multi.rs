//! Multi-agent families: seeded generators of scenarios with several learning ships
//! (`own_ship` is agent 0, `agents` the others), each with its own goal. USV scale (preset
//! `usv`, `dt` 1 s, goal radius 10 m, the default encounter thresholds), a perfect sensor and
//! calm water, no scripted traffic: every ship is a learner, so the shields' reciprocity is
//! what keeps them apart.
//!
//! | family | agents | layout |
//! |---|---|---|
//! | `ma_head_on` | 2 | reciprocal courses (180 + U[-3, 3] degrees), speeds U[2, 4] m/s, meeting after U[80, 160] s with a lateral offset U[-10, 10] m |
//! | `ma_crossing` | 2-4 | agent `k` comes in from the direction `base + k * U[60, 100]` degrees, speed U[2, 4] m/s, reaching the common point after U[80, 160] s (each agent's own time differs by U[-8, 8] s) |
//! | `ma_imazu` | 2-4 | an Imazu case with `n - 1` targets (cases 1-4, 5-12, 13-22), every ship a learner; each goal is where that ship would be at `2 T` |
//! | `ma_circle` | 1-256 | the classic multi-robot benchmark: agents evenly on a circle of radius `max(100, 4 n)` m (the whole circle rotated U[0, 360), each agent shifted by up to a tenth of the spacing), speed 3 m/s, goals antipodal |
//!
//! Every goal lies beyond the meeting region, so an agent that held its course would reach
//! it; the time limit is three times the longest straight run to a goal, the bounds box holds
//! every start and goal with a 200 m margin.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};

use super::imazu::IMAZU_CASES;
use crate::Vec2;
use crate::angle::{compass_to_enu, unit};
use crate::colreg::ColregConfig;
use crate::scenario::{Bounds, OwnShipSpec, Scenario, ScenarioError, ShipSpec};
use crate::sea::disturbance::DisturbanceConfig;
use crate::vessel::sensor::SensorConfig;

/// Names of the multi-agent families, with the numbers of agents each takes.
pub const MULTI_FAMILIES: &[(&str, usize, usize)] = &[
    ("ma_head_on", 2, 2),
    ("ma_crossing", 2, 4),
    ("ma_imazu", 2, 4),
    ("ma_circle", 1, MAX_CIRCLE_AGENTS),
];

/// Most agents on `ma_circle`'s circle.
pub const MAX_CIRCLE_AGENTS: usize = 256;

const GOAL_RADIUS: f64 = 10.0;
const MARGIN: f64 = 200.0;

/// Whether `name` is a multi-agent family.
pub fn is_multi_family(name: &str) -> bool {
    MULTI_FAMILIES.iter().any(|(n, ..)| *n == name)
}

/// Generates a multi-agent family's scenario with `n_agents` learning ships. Errors name
/// `family` for an unknown name and `params.n_agents` for a count the family does not take.
pub fn generate_multi(name: &str, seed: u64, n_agents: usize) -> Result<Scenario, ScenarioError> {
    let Some(&(_, lo, hi)) = MULTI_FAMILIES.iter().find(|(n, ..)| *n == name) else {
        let names: Vec<&str> = MULTI_FAMILIES.iter().map(|(n, ..)| *n).collect();
        return Err(ScenarioError::new(
            "family",
            format!("unknown multi-agent family {name:?}; expected one of {names:?}"),
        ));
    };
    if !(lo..=hi).contains(&n_agents) {
        return Err(ScenarioError::new(
            "params.n_agents",
            format!("{name} takes {lo}..={hi} agents, found {n_agents}"),
        ));
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x6d61_6167_656e_7473);
    // (start, heading, speed, goal) per agent.
    let ships: Vec<(Vec2, f64, f64, Vec2)> = match name {
        "ma_head_on" => head_on(&mut rng),
        "ma_crossing" => crossing(&mut rng, n_agents),
        "ma_imazu" => imazu(&mut rng, n_agents),
        _ => circle(&mut rng, n_agents),
    };
    let longest = ships
        .iter()
        .map(|(p, _, v, g)| (g - p).norm() / v.max(1.0))
        .fold(0.0, f64::max);
    let (mut min, mut max) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for (p, _, _, g) in &ships {
        for q in [p, g] {
            min = [min[0].min(q.x), min[1].min(q.y)];
            max = [max[0].max(q.x), max[1].max(q.y)];
        }
    }
    let mut learners = ships
        .iter()
        .enumerate()
        .map(|(i, &(p, h, v, g))| OwnShipSpec {
            ship: ShipSpec {
                id: Some(i as u32),
                name: None,
                preset: "usv".into(),
                custom: None,
                length: None,
                beam: None,
                position: [p.x, p.y],
                heading: h,
                speed: v,
            },
            goal: [g.x, g.y],
            goal_radius: GOAL_RADIUS,
        });
    let own_ship = learners.next().expect("every family places an agent");
    let scenario = Scenario {
        name: format!("{name} {n_agents} agents seed {seed}"),
        family: Some(name.into()),
        seed: Some(seed),
        own_ship,
        agents: learners.collect(),
        targets: Vec::new(),
        obstacles: Vec::new(),
        disturbances: DisturbanceConfig::default(),
        sensor: SensorConfig::default(),
        colreg: ColregConfig::default(),
        time_limit: (3.0 * longest).ceil(),
        dt: 1.0,
        bounds: Some(Bounds {
            min: [min[0] - MARGIN, min[1] - MARGIN],
            max: [max[0] + MARGIN, max[1] + MARGIN],
        }),
    };
    scenario.validate()?;
    Ok(scenario)
}

/// A ship that reaches `meet` at time `t` at `speed` on `heading`, its goal as far beyond.
fn towards(meet: Vec2, heading: f64, speed: f64, t: f64) -> (Vec2, f64, f64, Vec2) {
    let run = unit(heading) * (speed * t);
    (
        meet - run,
        heading,
        speed,
        meet + run + unit(heading) * 50.0,
    )
}

fn head_on(rng: &mut Xoshiro256PlusPlus) -> Vec<(Vec2, f64, f64, Vec2)> {
    let t = rng.random_range(80.0..160.0);
    let heading = rng.random_range(0.0..TAU);
    let other = heading + PI + rng.random_range(-3.0..3.0f64).to_radians();
    let offset = unit(heading + FRAC_PI_2) * rng.random_range(-10.0..10.0);
    vec![
        towards(Vec2::zeros(), heading, rng.random_range(2.0..4.0), t),
        towards(offset, other, rng.random_range(2.0..4.0), t),
    ]
}

fn crossing(rng: &mut Xoshiro256PlusPlus, n: usize) -> Vec<(Vec2, f64, f64, Vec2)> {
    let t = rng.random_range(80.0..160.0);
    let base = rng.random_range(0.0..TAU);
    let step = rng.random_range(60.0..100.0f64).to_radians();
    (0..n)
        .map(|k| {
            let from = base + k as f64 * step;
            let own_t = t + rng.random_range(-8.0..8.0);
            towards(Vec2::zeros(), from + PI, rng.random_range(2.0..4.0), own_t)
        })
        .collect()
}

fn imazu(rng: &mut Xoshiro256PlusPlus, n: usize) -> Vec<(Vec2, f64, f64, Vec2)> {
    let cases: Vec<usize> = (0..IMAZU_CASES.len())
        .filter(|&c| IMAZU_CASES[c].len() + 1 == n)
        .collect();
    let case = cases[rng.random_range(0..cases.len())];
    let (v, t) = (3.0, 100.0);
    let mut ships = vec![towards(Vec2::zeros(), FRAC_PI_2, v, t)];
    ships.extend(IMAZU_CASES[case].iter().map(|target| {
        let heading = compass_to_enu(target.course_deg.to_radians());
        towards(Vec2::zeros(), heading, v * target.speed_ratio, t)
    }));
    ships
}

fn circle(rng: &mut Xoshiro256PlusPlus, n: usize) -> Vec<(Vec2, f64, f64, Vec2)> {
    let radius = (4.0 * n as f64).max(100.0);
    let spacing = TAU / n as f64;
    let rotation = rng.random_range(0.0..TAU);
    (0..n)
        .map(|k| {
            let angle = rotation + k as f64 * spacing + rng.random_range(-0.1..0.1) * spacing;
            let start = unit(angle) * radius;
            (start, angle + PI, 3.0, -start)
        })
        .collect()
}
