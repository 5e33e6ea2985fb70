//! What the batch examples share: their arguments, a `multi_ship` batch with random actions,
//! and the warm-up before timing.

// Each example uses part of it.
#![allow(dead_code)]

use std::time::Instant;

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use searoom_sim::{
    Action, Autoreset, Batch, EnvConfig, FamilyParams, ScenarioSource, ShieldConfig, ShieldMode,
};

/// Positional argument `i`, or `default` when absent or unreadable.
pub fn arg<T: std::str::FromStr>(i: usize, default: T) -> T {
    std::env::args()
        .nth(i)
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// The shield named by argument `i` (`off`, else HIVO).
pub fn shield_arg(i: usize) -> ShieldMode {
    match std::env::args().nth(i).as_deref() {
        Some("off") => ShieldMode::Off,
        _ => ShieldMode::Hivo,
    }
}

/// `SEAROOM_SAME_SEED=1`: every environment runs the same episodes (seed 0, the same actions).
pub fn same_seed() -> bool {
    std::env::var_os("SEAROOM_SAME_SEED").is_some()
}

/// A batch of `n` `multi_ship` worlds with `ships` targets, reset with seeds `first_seed + i`
/// (all 0 when `same`), and its observation buffer.
pub fn batch(
    n: usize,
    ships: usize,
    mode: ShieldMode,
    threads: usize,
    first_seed: u64,
    same: bool,
) -> (Batch, Vec<f32>) {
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
    let seeds: Vec<Option<u64>> = (0..n as u64)
        .map(|i| Some(if same { 0 } else { first_seed + i }))
        .collect();
    batch.reset(&seeds, &mut obs).expect("valid reset");
    (batch, obs)
}

/// Sixteen steps' worth of random actions for `n` environments (one action for all of them
/// per step when `same`).
pub fn action_pool(n: usize, seed: u64, same: bool) -> Vec<Vec<Action>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..16)
        .map(|_| {
            let shared = [rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0)];
            (0..n)
                .map(|_| {
                    Action::Continuous(if same {
                        shared
                    } else {
                        [rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0)]
                    })
                })
                .collect()
        })
        .collect()
}

/// Steps the batch through about two episodes (1500 steps, at most 3 s): reset at once, its
/// environments meet their traffic together, and the first hundreds of steps cost more than
/// the mix of phases that a long run sees.
pub fn warm_up(batch: &mut Batch, pool: &[Vec<Action>], obs: &mut [f32]) {
    let warm = Instant::now();
    for k in 0..1500 {
        if warm.elapsed().as_secs_f64() > 3.0 {
            break;
        }
        batch.step(&pool[k % pool.len()], obs).expect("step");
    }
}
