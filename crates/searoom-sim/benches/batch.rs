//! `Batch::step` for N environments of `multi_ship` with 0, 8 and 64 constant-velocity target
//! ships, shield off and HIVO, random continuous actions (a pool of 16 action sets), on the
//! pool sized to the machine; and the cost of one shielded environment step as the number of
//! ships grows to 1000. Resets happen inside the step (NEXT_STEP autoreset), as in training;
//! each batch is first stepped through about two episodes, so that its environments no longer
//! start together.

#![allow(missing_docs)]

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use searoom_sim::{
    Action, Autoreset, Batch, EnvConfig, FamilyParams, ScenarioSource, ShieldConfig, ShieldMode,
};

fn source(n_ships: usize) -> ScenarioSource {
    let params = FamilyParams {
        n_ships: n_ships.max(1),
        ..FamilyParams::default()
    };
    let family = ScenarioSource::parse("multi_ship", &params).expect("valid family");
    if n_ships > 0 {
        return family;
    }
    // Open water: the generated scenario without its targets.
    let mut sc = family.scenario(1).expect("valid scenario").into_owned();
    sc.targets.clear();
    ScenarioSource::Fixed(Box::new(sc))
}

fn shield(mode: ShieldMode) -> ShieldConfig {
    ShieldConfig {
        mode,
        ..ShieldConfig::default()
    }
}

fn actions(n: usize, seed: u64) -> Vec<Vec<Action>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..16)
        .map(|_| {
            (0..n)
                .map(|_| {
                    Action::Continuous([rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0)])
                })
                .collect()
        })
        .collect()
}

/// A batch of `n` environments of `ships` targets, reset with seeds `first_seed..`.
fn ready_batch(
    n: usize,
    ships: usize,
    mode: ShieldMode,
    threads: usize,
    first_seed: u64,
) -> (Batch, Vec<f32>) {
    let mut batch = Batch::new(
        n,
        EnvConfig::default(),
        shield(mode),
        source(ships),
        Autoreset::NextStep,
        threads,
    )
    .expect("valid batch");
    let mut obs = vec![0.0f32; n * batch.observation_len()];
    let seeds: Vec<Option<u64>> = (first_seed..first_seed + n as u64).map(Some).collect();
    batch.reset(&seeds, &mut obs).expect("valid reset");
    (batch, obs)
}

/// Steps a freshly reset batch through about two episodes (at most two seconds): reset at once,
/// its environments meet their traffic together, and the first hundreds of steps cost more
/// than the mix of phases that a long run sees.
fn desynchronize(batch: &mut Batch, pool: &[Vec<Action>], obs: &mut [f32]) {
    let start = std::time::Instant::now();
    for k in 0..1500 {
        if start.elapsed() > Duration::from_secs(2) {
            break;
        }
        batch.step(&pool[k % pool.len()], obs).expect("step");
    }
}

/// Steps through the action sets in turn, one per iteration.
fn step_through(
    b: &mut criterion::Bencher<'_>,
    batch: &mut Batch,
    pool: &[Vec<Action>],
    obs: &mut [f32],
) {
    let mut k = 0;
    b.iter(|| {
        k += 1;
        black_box(batch.step(&pool[k % pool.len()], obs)).expect("step");
    });
}

fn bench_batch_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("batch_step");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    for mode in [ShieldMode::Off, ShieldMode::Hivo] {
        for ships in [0, 8, 64] {
            for n in [1, 16, 64, 256, 1024] {
                let (mut batch, mut obs) = ready_batch(n, ships, mode, 0, 0);
                let pool = actions(n, 7);
                desynchronize(&mut batch, &pool, &mut obs);
                let name = format!("{mode:?}_{ships}ships").to_lowercase();
                group.throughput(Throughput::Elements(n as u64));
                group.bench_function(BenchmarkId::new(name, n), |b| {
                    step_through(b, &mut batch, &pool, &mut obs);
                });
            }
        }
    }
    group.finish();
}

fn bench_ship_scaling(c: &mut Criterion) {
    let mut group = c.benchmark_group("ship_scaling");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    for mode in [ShieldMode::Off, ShieldMode::Hivo] {
        for ships in [1, 8, 32, 128, 512, 1000] {
            // One environment, serial: the per-step cost in the number of ships.
            let (mut batch, mut obs) = ready_batch(1, ships, mode, 1, 3);
            let pool = actions(1, 9);
            let name = format!("{mode:?}").to_lowercase();
            group.bench_function(BenchmarkId::new(name, ships), |b| {
                step_through(b, &mut batch, &pool, &mut obs);
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench_batch_step, bench_ship_scaling);
criterion_main!(benches);
