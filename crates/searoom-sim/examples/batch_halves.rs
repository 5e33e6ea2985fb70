//! The ceiling of a two-thread crew: two independent batches of N/2 environments (seeds
//! `0..N/2` and `N/2..N`, as one batch of N would have), each stepped serially on its own
//! thread for the same number of steps, with nothing shared between them: no claims, no
//! barrier, no common buffers. Compare with `batch_throughput` on the same arguments:
//! `cargo run --release -p searoom-sim --example batch_halves -- [envs=256] [ships=8]
//! [shield=hivo|off] [seconds=5]`. Both warm up the same way (about two episodes).
//! `SEAROOM_SAME_SEED=1`: every environment runs the same episodes.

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

/// One half: its batch, observation buffer and a pool of random actions.
struct Half {
    batch: Batch,
    obs: Vec<f32>,
    pool: Vec<Vec<Action>>,
}

impl Half {
    fn new(n: usize, first_seed: u64, ships: usize, mode: ShieldMode, same: bool) -> Self {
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
            1,
        )
        .expect("valid batch");
        let mut obs = vec![0.0f32; n * batch.observation_len()];
        let seeds: Vec<Option<u64>> = (0..n as u64)
            .map(|i| Some(if same { 0 } else { first_seed + i }))
            .collect();
        batch.reset(&seeds, &mut obs).expect("valid reset");
        // Each half draws its own actions: the two halves of one batch would not share them.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7 + first_seed);
        let mut shared = Xoshiro256PlusPlus::seed_from_u64(7);
        let pool = (0..16)
            .map(|_| {
                let common = [
                    shared.random_range(-1.0..=1.0),
                    shared.random_range(-1.0..=1.0),
                ];
                (0..n)
                    .map(|_| {
                        Action::Continuous(if same {
                            common
                        } else {
                            [rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0)]
                        })
                    })
                    .collect()
            })
            .collect();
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
fn run(half: impl FnOnce() -> Half, steps: usize, start: &std::sync::Barrier) -> f64 {
    let mut half = half();
    let warm = Instant::now();
    for k in 0..1500 {
        if warm.elapsed().as_secs_f64() > 3.0 {
            break;
        }
        half.step(k);
    }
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
    let mode = match std::env::args().nth(3).as_deref() {
        Some("off") => ShieldMode::Off,
        _ => ShieldMode::Hivo,
    };
    let seconds: f64 = arg(4, 5.0);
    let same = std::env::var_os("SEAROOM_SAME_SEED").is_some();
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
    let start = std::sync::Barrier::new(2);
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
