//! `Env::step` on generated scenarios, unshielded (group `env_step`: the cost of the action
//! mapping, the observation and the reward terms on top of `World::step`) and behind the
//! default HIVO shield (group `env_step_hivo`: the cones and the selection on top); group
//! `env_step_hivo_rough`, the `_rough` families side by side: raw detections with `d_safe`
//! (before contact tracking), tracks with `d_safe` (the rough sensor's default) and tracks
//! with the `tracked` inflation.
//!
//! Episodes that end, and every run of 300 steps, start again from a clone of the reset
//! environment outside the timing.

#![allow(missing_docs)]

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use searoom_sim::scenario::families::TargetBehaviour;
use searoom_sim::{
    Action, Env, EnvConfig, FamilyParams, Inflation, Scenario, Shield, ShieldConfig, Unshielded,
    VelocityFilter, generate_by_name,
};

const CASES: [(&str, usize, TargetBehaviour); 4] = [
    ("multi_ship", 8, TargetBehaviour::ConstantVelocity),
    ("multi_ship", 8, TargetBehaviour::Colreg),
    ("multi_ship", 64, TargetBehaviour::ConstantVelocity),
    ("harbour", 8, TargetBehaviour::ConstantVelocity),
];

fn bench_group<F: VelocityFilter + Clone>(c: &mut Criterion, group_name: &str, filter: F) {
    let mut group = c.benchmark_group(group_name);
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for (family, n_ships, behaviour) in CASES {
        let params = FamilyParams {
            n_ships,
            behaviour,
            ..FamilyParams::default()
        };
        let sc = generate_by_name(family, 1, &params).expect("valid bench scenario");
        let name = format!("{family}_{behaviour:?}").to_lowercase();
        bench_case(&mut group, &name, n_ships, &sc, filter.clone());
    }
    group.finish();
}

fn bench_rough(c: &mut Criterion) {
    let mut group = c.benchmark_group("env_step_hivo_rough");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    let shield = |inflation| {
        Shield::new(ShieldConfig {
            inflation,
            ..ShieldConfig::default()
        })
        .expect("valid shield config")
    };
    for (family, n_ships) in [("multi_ship_rough", 8), ("harbour_rough", 8)] {
        let params = FamilyParams {
            n_ships,
            ..FamilyParams::default()
        };
        let tracked = generate_by_name(family, 1, &params).expect("valid bench scenario");
        let mut raw = tracked.clone();
        raw.sensor.tracking = None;
        for (variant, sc, inflation) in [
            ("raw_d_safe", &raw, Inflation::DSafe),
            ("tracks_d_safe", &tracked, Inflation::DSafe),
            ("tracks_tracked", &tracked, Inflation::Tracked),
        ] {
            let name = format!("{family}_{variant}");
            bench_case(&mut group, &name, n_ships, sc, shield(inflation));
        }
    }
    group.finish();
}

fn bench_case<F: VelocityFilter + Clone>(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    n_ships: usize,
    sc: &Scenario,
    filter: F,
) {
    let config = EnvConfig {
        terminate_on_collision: false,
        ..EnvConfig::default()
    };
    let mut start = Env::new(config, filter).expect("valid config");
    let mut obs = vec![0.0f32; start.observation_len()];
    start.reset(sc, 1, &mut obs).expect("valid scenario");
    group.bench_with_input(BenchmarkId::new(name, n_ships), &n_ships, |b, _| {
        let mut env = start.clone();
        let mut steps = 0;
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for k in 0..iters {
                if steps == 300 || env.is_over() {
                    env = start.clone();
                    steps = 0;
                }
                let a = (k as f64 * 0.1).sin();
                let t = Instant::now();
                let o = env.step(Action::Continuous([a, 0.3 * a]), &mut obs);
                total += t.elapsed();
                black_box(o.ok());
                steps += 1;
            }
            total
        });
    });
}

fn bench_env_step(c: &mut Criterion) {
    bench_group(c, "env_step", Unshielded);
    let shield = Shield::new(ShieldConfig::default()).expect("default shield config");
    bench_group(c, "env_step_hivo", shield);
    bench_rough(c);
}

criterion_group!(benches, bench_env_step);
criterion_main!(benches);
