//! Steps one batch for a fixed wall time and prints env-steps per second: the loop to run
//! under a profiler. `cargo run --release -p searoom-sim --example batch_throughput -- \
//! [envs=256] [ships=8] [shield=hivo|off] [seconds=5] [threads=0] [steps]`; with `steps`, exactly
//! that many batch steps whatever the time (for instruction counts under valgrind). A timed run
//! first steps the batch through about two episodes (1500 steps, at most 3 s, untimed): reset
//! at once, its environments meet their traffic together, and the first hundreds of steps cost
//! more than the mix of phases that a long run sees.
//!
//! `SEAROOM_SLICES=K` times K slices of `seconds` each, one after the other on the same batch,
//! and prints their best, median and worst. On a shared host the speed can move by a quarter
//! within seconds, and a slow slice is then the host's, not the code's: the best slice is the
//! nearest figure to what the code costs, as with the fastest of repeated `timeit` timings.

mod common;

use std::time::Instant;

use common::{action_pool, arg, batch, same_seed, shield_arg, warm_up};

fn main() {
    let n: usize = arg(1, 256);
    let ships: usize = arg(2, 8);
    let mode = shield_arg(3);
    let seconds: f64 = arg(4, 5.0);
    let threads: usize = arg(5, 0);
    let fixed_steps: Option<usize> = std::env::args().nth(6).and_then(|s| s.parse().ok());
    // SEAROOM_SAME_SEED=1: every environment runs the same episodes (cache cost alone).
    let same = same_seed();
    let (mut batch, mut obs) = batch(n, ships, mode, threads, 0, same);
    let pool = action_pool(n, 7, same);
    if fixed_steps.is_none() {
        warm_up(&mut batch, &pool, &mut obs);
    }
    let slices: usize = std::env::var("SEAROOM_SLICES")
        .ok()
        .and_then(|s| s.parse().ok())
        .filter(|&k| k > 0 && fixed_steps.is_none())
        .unwrap_or(1);
    let mut steps = 0usize;
    let mut rates = Vec::with_capacity(slices);
    for _ in 0..slices {
        let start = Instant::now();
        let first = steps;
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
        rates.push(((steps - first) * n) as f64 / start.elapsed().as_secs_f64());
    }
    let head = format!(
        "envs {n} ships {ships} shield {mode:?} threads {} parallel {}",
        batch.threads(),
        batch.parallel(),
    );
    if slices == 1 {
        println!("{head}: {:.0} env-steps/s", rates[0]);
    } else {
        rates.sort_by(f64::total_cmp);
        println!(
            "{head}: {slices} slices of {seconds} s: best {:.0}, median {:.0}, worst {:.0} \
             env-steps/s",
            rates[slices - 1],
            rates[slices / 2],
            rates[0]
        );
    }
}
