//! Agent-steps per second of the multi-agent batch stepped by a loop in Rust (nothing
//! crossing into Python): the reference for `benchmarks/bench_multiagent.py`.
//!
//! `cargo run --release -p searoom-sim --example multi_rate -- [WORLDS] [AGENTS] [SHIELD] [SECONDS] [THREADS]`

use std::time::Instant;

use searoom_sim::multi::MultiBatch;
use searoom_sim::{Action, EnvConfig, MultiSource, SHIELD_MODES, ShieldConfig};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, d: &str| args.get(i).cloned().unwrap_or_else(|| d.to_string());
    let worlds: usize = arg(0, "64").parse().expect("WORLDS");
    let agents: usize = arg(1, "8").parse().expect("AGENTS");
    let shield = arg(2, "hivo");
    let seconds: f64 = arg(3, "5").parse().expect("SECONDS");
    let threads: usize = arg(4, "2").parse().expect("THREADS");
    let mode = SHIELD_MODES
        .iter()
        .find(|(n, _)| *n == shield)
        .expect("SHIELD: off, vo, ivo or hivo")
        .1;
    let config = ShieldConfig {
        mode,
        ..ShieldConfig::default()
    };
    let source = MultiSource::parse("ma_circle", agents).unwrap();
    let mut batch = MultiBatch::new(
        EnvConfig::default(),
        config,
        source,
        worlds,
        agents,
        threads,
    )
    .unwrap();
    let slots = batch.n_slots();
    let mut obs = vec![0.0; slots * batch.observation_len()];
    batch.reset(Some(0), &mut obs).unwrap();
    let actions: Vec<Vec<Action>> = (0..64u64)
        .map(|s| {
            (0..slots as u64)
                .map(|i| {
                    let h = (s * 7919 + i * 104_729) % 2001;
                    Action::Continuous([1.0, h as f64 / 1000.0 - 1.0])
                })
                .collect()
        })
        .collect();
    let (start, mut steps) = (Instant::now(), 0usize);
    while start.elapsed().as_secs_f64() < seconds {
        batch
            .step(&actions[steps % actions.len()], &mut obs)
            .unwrap();
        steps += 1;
    }
    let rate = (steps * slots) as f64 / start.elapsed().as_secs_f64();
    println!("ma_circle {worlds} x {agents} {shield} threads {threads}: {rate:.0} agent-steps/s");
}
