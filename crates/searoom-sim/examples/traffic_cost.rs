//! Mean `World::step` time with COLREG-reactive or constant-velocity traffic, with the number
//! of traffic collision events: `traffic_cost N colreg|cv STEPS` (the world bench's N targets
//! on a jittered 300 m grid) or `traffic_cost FAMILY:N colreg|cv EPISODES` (a family's
//! scenarios with N targets, seeds 0.., each episode to its time limit).

use std::time::Instant;

use searoom_sim::scenario::{Behaviour, OwnShipSpec, Scenario, ShipSpec, TargetSpec};
use searoom_sim::{ColregConfig, Command, DisturbanceConfig, SensorConfig, World};

fn ship(position: [f64; 2], heading: f64) -> ShipSpec {
    ShipSpec {
        id: None,
        name: None,
        preset: "usv".into(),
        custom: None,
        length: None,
        beam: None,
        position,
        heading,
        speed: 3.0,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some((family, n)) = args.get(1).and_then(|a| a.split_once(':')) {
        return run_family(
            family,
            n.parse().expect("N"),
            args.get(2).is_none_or(|a| a == "colreg"),
            args.get(3).and_then(|a| a.parse().ok()).unwrap_or(20),
        );
    }
    let n: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(64);
    let colreg = args.get(2).is_none_or(|a| a == "colreg");
    let steps: usize = args.get(3).and_then(|a| a.parse().ok()).unwrap_or(300);
    let behaviour = if colreg {
        Behaviour::Colreg {
            cone: Default::default(),
            horizon: None,
            waypoints: vec![],
        }
    } else {
        Behaviour::ConstantVelocity
    };
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let side = (n as f64).sqrt().ceil() as usize;
    let targets = (0..n)
        .map(|i| {
            let (gx, gy) = ((i % side) as f64, (i / side) as f64);
            let position = [
                (gx - side as f64 / 2.0) * 300.0 + 40.0 * (uniform() - 0.5),
                100.0 + gy * 300.0 + 40.0 * (uniform() - 0.5),
            ];
            TargetSpec {
                ship: ship(position, std::f64::consts::TAU * uniform()),
                behaviour: behaviour.clone(),
            }
        })
        .collect();
    let sc = Scenario {
        name: "cost".into(),
        family: None,
        seed: None,
        own_ship: OwnShipSpec {
            ship: ship([0.0, 0.0], std::f64::consts::FRAC_PI_2),
            goal: [0.0, 10_000.0],
            goal_radius: 10.0,
        },
        agents: Vec::new(),
        targets,
        obstacles: vec![],
        disturbances: DisturbanceConfig::default(),
        sensor: SensorConfig::default(),
        colreg: ColregConfig::default(),
        time_limit: 1e6,
        dt: 1.0,
        bounds: None,
    };
    let mut world = World::new(&sc, 1).expect("valid scenario");
    let command = Command {
        speed: 3.0,
        heading: std::f64::consts::FRAC_PI_2,
    };
    let t = Instant::now();
    let mut collisions = 0;
    for _ in 0..steps {
        collisions += world.step(command).traffic_collisions().len();
    }
    let us = t.elapsed().as_secs_f64() * 1e6 / steps as f64;
    println!(
        "{n} {} targets: {us:.1} us per step, {collisions} traffic collision events",
        if colreg { "colreg" } else { "cv" }
    );
}

fn run_family(family: &str, n_ships: usize, colreg: bool, episodes: u64) {
    use searoom_sim::scenario::families::TargetBehaviour;
    let params = searoom_sim::FamilyParams {
        n_ships,
        behaviour: if colreg {
            TargetBehaviour::Colreg
        } else {
            TargetBehaviour::ConstantVelocity
        },
        ..Default::default()
    };
    let (mut steps, mut collisions, mut elapsed) = (0u64, 0usize, 0.0f64);
    for seed in 0..episodes {
        let sc = searoom_sim::generate_by_name(family, seed, &params).expect("family");
        let mut world = World::new(&sc, seed).expect("valid scenario");
        let limit = (sc.time_limit / sc.dt) as u64;
        let t = Instant::now();
        for _ in 0..limit {
            let hold = Command::hold(&world.own().state);
            collisions += world.step(hold).traffic_collisions().len();
        }
        elapsed += t.elapsed().as_secs_f64();
        steps += limit;
    }
    println!(
        "{family} {n_ships} {} targets: {:.2} us per step over {steps} steps, {collisions} traffic collision events",
        if colreg { "colreg" } else { "cv" },
        elapsed * 1e6 / steps as f64
    );
}
