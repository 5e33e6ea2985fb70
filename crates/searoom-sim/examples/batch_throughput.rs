//! Steps one batch for a fixed wall time and prints env-steps per second: the loop to run
//! under a profiler. `cargo run --release -p searoom-sim --example batch_throughput -- \
//! [envs=256] [ships=8] [shield=hivo|off] [seconds=5] [threads=0] [steps]`; with `steps`, exactly
//! that many batch steps whatever the time (for instruction counts under valgrind). A timed run
//! first steps the batch through about two episodes (1500 steps, at most 3 s, untimed): reset
//! at once, its environments meet their traffic together, and the first hundreds of steps cost
//! more than the mix of phases that a long run sees.

use std::time::Instant;

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use searoom_sim::{
    Action, Autoreset, Batch, EnvConfig, FamilyParams, ScenarioSource, ShieldConfig, ShieldMode,
};

fn arg<T: std::str::FromStr>(i: usize, default: T) -> T {
    std::env::args()
        .nth(i)
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let n: usize = arg(1, 256);
    let ships: usize = arg(2, 8);
    let mode = match std::env::args().nth(3).as_deref() {
        Some("off") => ShieldMode::Off,
        _ => ShieldMode::Hivo,
    };
    let seconds: f64 = arg(4, 5.0);
    let threads: usize = arg(5, 0);
    let fixed_steps: Option<usize> = std::env::args().nth(6).and_then(|s| s.parse().ok());
    let params = FamilyParams {
        n_ships: ships.max(1),
        ..FamilyParams::default()
    };
    let source = ScenarioSource::parse("multi_ship", &params).expect("valid family");
    let shield = ShieldConfig {
        mode,
        ..ShieldConfig::default()
    };
    let mut batch = Batch::new(
        n,
        EnvConfig::default(),
        shield,
        source,
        Autoreset::NextStep,
        threads,
    )
    .expect("valid batch");
    let mut obs = vec![0.0f32; n * batch.observation_len()];
    // SEAROOM_SAME_SEED=1: every environment runs the same episodes (cache cost alone).
    let same = std::env::var_os("SEAROOM_SAME_SEED").is_some();
    let seeds: Vec<Option<u64>> = (0..n as u64)
        .map(|i| Some(if same { 0 } else { i }))
        .collect();
    batch.reset(&seeds, &mut obs).expect("valid reset");
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let pool: Vec<Vec<Action>> = (0..16)
        .map(|_| {
            let shared = [rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0)];
            (0..n)
                .map(|_| {
                    if same {
                        Action::Continuous(shared)
                    } else {
                        Action::Continuous([
                            rng.random_range(-1.0..=1.0),
                            rng.random_range(-1.0..=1.0),
                        ])
                    }
                })
                .collect()
        })
        .collect();
    if fixed_steps.is_none() {
        let warm = Instant::now();
        for k in 0..1500 {
            if warm.elapsed().as_secs_f64() > 3.0 {
                break;
            }
            batch.step(&pool[k % pool.len()], &mut obs).expect("step");
        }
    }
    let start = Instant::now();
    let mut steps = 0usize;
    let more = |steps: usize| match fixed_steps {
        Some(total) => steps < total,
        None => start.elapsed().as_secs_f64() < seconds,
    };
    while more(steps) {
        for _ in 0..fixed_steps.map_or(16, |_| 1) {
            batch
                .step(&pool[steps % pool.len()], &mut obs)
                .expect("step");
            steps += 1;
        }
    }
    let elapsed = start.elapsed().as_secs_f64();
    println!(
        "envs {n} ships {ships} shield {mode:?} threads {} parallel {}: {:.0} env-steps/s",
        batch.threads(),
        batch.parallel(),
        (steps * n) as f64 / elapsed
    );
}
