//! `World::step` with 1, 8, 64, 512 and 1000 target ships, constant-velocity and COLREG-compliant.
//!
//! Ships start on a jittered 300 m grid with random headings at 3 m/s, so the density (and
//! with it the number of encounters per ship) is the same at every size. The world is put back
//! to its start every 300 steps (outside the timing) so the traffic stays as dense as it began.

#![allow(missing_docs)]

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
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

fn scenario(n: usize, behaviour: &Behaviour) -> Scenario {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let side = (n as f64).sqrt().ceil() as usize;
    let spacing = 300.0;
    let targets = (0..n)
        .map(|i| {
            let (gx, gy) = ((i % side) as f64, (i / side) as f64);
            let position = [
                (gx - side as f64 / 2.0) * spacing + 40.0 * (uniform() - 0.5),
                100.0 + gy * spacing + 40.0 * (uniform() - 0.5),
            ];
            TargetSpec {
                ship: ship(position, std::f64::consts::TAU * uniform()),
                behaviour: behaviour.clone(),
            }
        })
        .collect();
    Scenario {
        name: format!("bench-{n}"),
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
    }
}

fn bench_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("world_step");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    let kinds = [
        ("constant_velocity", Behaviour::ConstantVelocity),
        (
            "colreg",
            Behaviour::Colreg {
                cone: Default::default(),
                horizon: None,
                waypoints: vec![],
            },
        ),
    ];
    for (name, behaviour) in &kinds {
        for n in [1usize, 8, 64, 512, 1000] {
            let start = World::new(&scenario(n, behaviour), 1).expect("valid bench scenario");
            let command = Command {
                speed: 3.0,
                heading: std::f64::consts::FRAC_PI_2,
            };
            group.bench_with_input(BenchmarkId::new(*name, n), &n, |b, _| {
                let mut world = start.clone();
                b.iter_custom(|iters| {
                    let mut total = Duration::ZERO;
                    for _ in 0..iters {
                        if world.step_count() == 300 {
                            world = start.clone();
                        }
                        let t = Instant::now();
                        black_box(world.step(command));
                        total += t.elapsed();
                    }
                    total
                });
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
