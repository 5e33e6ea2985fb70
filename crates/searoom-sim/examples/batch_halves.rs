//! The two-thread pool against its ceiling, in one process: a batch of N environments on the
//! pool, and two independent batches of N/2 (seeds `0..N/2` and `N/2..N`, as the batch of N
//! has), each stepped serially on its own thread with nothing shared. They run in alternating
//! slices of `steps` steps (the order turned every slice), so that the machine's speed, which
//! moves by tens of percent within minutes here, moves both alike; each slice's time ratio
//! halves / pool is one sample.
//! `cargo run --release -p searoom-sim --example batch_halves -- [envs=256] [ships=8]
//! [shield=hivo|off] [slices=40] [steps=100]`. Every batch first steps through about two
//! episodes. `SEAROOM_SAME_SEED=1`: every environment runs the same episodes, so that the two
//! halves do equal work (otherwise the slower half sets their time).

mod common;

use std::sync::Barrier;
use std::time::Instant;

use common::{action_pool, arg, batch, same_seed, shield_arg, warm_up};
use searoom_sim::{Action, Batch, ShieldMode};

/// A batch stepped by the example (the pool's or a half), its observation buffer and a pool of
/// random actions.
struct Stepped {
    batch: Batch,
    obs: Vec<f32>,
    pool: Vec<Vec<Action>>,
    k: usize,
}

impl Stepped {
    /// Built on the calling thread (its memory is that thread's) and warmed up; `threads` as
    /// for [`Batch::new`].
    fn new(n: usize, first_seed: u64, ships: usize, mode: ShieldMode, threads: usize) -> Self {
        let same = same_seed();
        let (mut batch, mut obs) = batch(n, ships, mode, threads, first_seed, same);
        // Each half draws its own actions, as the halves of one batch would get different
        // ones; on the same episodes both get the same.
        let pool = action_pool(n, if same { 7 } else { 7 + first_seed }, same);
        warm_up(&mut batch, &pool, &mut obs);
        Self {
            batch,
            obs,
            pool,
            k: 0,
        }
    }

    fn steps(&mut self, steps: usize) {
        for _ in 0..steps {
            self.batch
                .step(&self.pool[self.k % self.pool.len()], &mut self.obs)
                .expect("step");
            self.k += 1;
        }
    }
}

fn main() {
    let n: usize = arg(1, 256).max(2);
    let ships: usize = arg(2, 8);
    let mode = shield_arg(3);
    let slices: usize = arg(4, 40).max(1);
    let steps: usize = arg(5, 100).max(1);
    let (a, b) = (n / 2, n - n / 2);
    let mut pool = Stepped::new(n, 0, ships, mode, 0);
    assert!(
        pool.batch.parallel(),
        "the pool must run on more than one thread"
    );
    let (go, done) = (Barrier::new(2), Barrier::new(2));
    let (mut t_pool, mut t_halves, mut ratios) = (0.0, 0.0, Vec::with_capacity(slices));
    std::thread::scope(|s| {
        let (go, done) = (&go, &done);
        s.spawn(move || {
            let mut other = Stepped::new(b, a as u64, ships, mode, 1);
            go.wait(); // built
            for _ in 0..slices {
                go.wait();
                other.steps(steps);
                done.wait();
            }
        });
        let mut mine = Stepped::new(a, 0, ships, mode, 1);
        go.wait();
        for slice in 0..slices {
            let (mut pool_s, mut halves_s) = (0.0, 0.0);
            for pool_turn in [slice % 2 == 0, slice % 2 != 0] {
                if pool_turn {
                    let t = Instant::now();
                    pool.steps(steps);
                    pool_s = t.elapsed().as_secs_f64();
                } else {
                    go.wait();
                    let t = Instant::now();
                    mine.steps(steps);
                    done.wait();
                    halves_s = t.elapsed().as_secs_f64();
                }
            }
            t_pool += pool_s;
            t_halves += halves_s;
            ratios.push(pool_s / halves_s);
        }
    });
    ratios.sort_by(f64::total_cmp);
    let q = |p: usize| ratios[(p * (ratios.len() - 1)) / 100];
    let rate = |t: f64| (slices * steps * n) as f64 / t;
    println!(
        "envs {n} ships {ships} shield {mode:?}: pool {:.0}, halves {a}+{b} {:.0} env-steps/s; \
         halves / pool per slice: median {:.3} (quartiles {:.3} {:.3}, {slices} slices of \
         {steps} steps)",
        rate(t_pool),
        rate(t_halves),
        q(50),
        q(25),
        q(75),
    );
}
