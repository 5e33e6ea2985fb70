//! The ceiling of a two-thread crew: two independent batches of N/2 environments (seeds
//! `0..N/2` and `N/2..N`, as one batch of N would have), each stepped serially on its own
//! thread for the same number of steps, with nothing shared: no claims, no barrier, no common
//! buffers. Compare with `batch_throughput` on the same arguments:
//! `cargo run --release -p searoom-sim --example batch_halves -- [envs=256] [ships=8]
//! [shield=hivo|off] [seconds=5]`. Both warm up the same way (about two episodes).
//! `SEAROOM_SAME_SEED=1`: every environment runs the same episodes.

mod common;

use std::sync::Barrier;
use std::time::Instant;

use common::{action_pool, arg, batch, same_seed, shield_arg, warm_up};
use searoom_sim::{Action, Batch, ShieldMode};

/// One half: its batch, observation buffer and a pool of random actions.
struct Half {
    batch: Batch,
    obs: Vec<f32>,
    pool: Vec<Vec<Action>>,
}

impl Half {
    fn new(n: usize, first_seed: u64, ships: usize, mode: ShieldMode, same: bool) -> Self {
        let (batch, obs) = batch(n, ships, mode, 1, first_seed, same);
        // Each half draws its own actions, as the halves of one batch would get different
        // ones; on the same episodes both get the same.
        let pool = action_pool(n, if same { 7 } else { 7 + first_seed }, same);
        Self { batch, obs, pool }
    }

    fn step(&mut self, k: usize) {
        self.batch
            .step(&self.pool[k % self.pool.len()], &mut self.obs)
            .expect("step");
    }
}

/// Builds a half on this thread (its memory is its own), warms it up, waits for the other
/// half at the barrier, then steps `steps` times; returns the stepping's seconds.
fn run(half: impl FnOnce() -> Half, steps: usize, start: &Barrier) -> f64 {
    let mut half = half();
    warm_up(&mut half.batch, &half.pool, &mut half.obs);
    start.wait();
    let t = Instant::now();
    for k in 0..steps {
        half.step(k);
    }
    t.elapsed().as_secs_f64()
}

fn main() {
    let n: usize = arg(1, 256).max(2);
    let ships: usize = arg(2, 8);
    let mode = shield_arg(3);
    let seconds: f64 = arg(4, 5.0);
    let same = same_seed();
    let (a, b) = (n / 2, n - n / 2);
    // A fixed number of steps, sized by a short serial probe of one half, so that both halves
    // do the same work and the slower one sets the time.
    let steps = {
        let mut probe = Half::new(a, 0, ships, mode, same);
        let t = Instant::now();
        let mut k = 0;
        while t.elapsed().as_secs_f64() < 0.2 {
            probe.step(k);
            k += 1;
        }
        ((k as f64 * seconds / t.elapsed().as_secs_f64()) as usize).max(1)
    };
    let start = Barrier::new(2);
    let (ta, tb) = std::thread::scope(|s| {
        let other = s.spawn(|| run(|| Half::new(b, a as u64, ships, mode, same), steps, &start));
        let mine = run(|| Half::new(a, 0, ships, mode, same), steps, &start);
        (mine, other.join().expect("the other half"))
    });
    println!(
        "envs {n} ships {ships} shield {mode:?} halves {a}+{b}, one thread each: {:.0} env-steps/s",
        (steps * n) as f64 / ta.max(tb)
    );
}
