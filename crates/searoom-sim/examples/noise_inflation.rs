//! Collision rates of a random policy under the VO shield with the rough sensor (noise, range
//! limit, dropout, the contacts tracked) and disturbances, for each inflation rule: what the
//! margin buys when the shield reasons on noisy tracks while collisions are checked on the
//! truth.
//!
//! `cargo run --release -p searoom-sim --example noise_inflation [EPISODES]` prints a Markdown
//! table (default 200 episodes per family and rule).

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use searoom_sim::{
    Action, Env, EnvConfig, FAMILIES, FamilyParams, Inflation, Shield, ShieldConfig, ShieldMode,
    generate_by_name,
};

fn collisions(family: &str, mode: ShieldMode, inflation: Inflation, episodes: u64) -> u64 {
    let config = ShieldConfig {
        mode,
        inflation,
        ..ShieldConfig::default()
    };
    let mut env = Env::new(
        EnvConfig::default(),
        Shield::new(config).expect("valid shield"),
    )
    .expect("valid env");
    let mut obs = vec![0.0_f32; env.observation_len()];
    let mut count = 0;
    for seed in 0..episodes {
        let scenario =
            generate_by_name(family, seed, &FamilyParams::default()).expect("known family");
        env.reset(&scenario, seed, &mut obs).expect("reset");
        let mut policy = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5EA5_0000);
        loop {
            let a = [
                policy.random_range(-1.0..=1.0),
                policy.random_range(-1.0..=1.0),
            ];
            let out = env.step(Action::Continuous(a), &mut obs).expect("step");
            if out.events.collision {
                count += 1;
            }
            if out.terminated || out.truncated {
                break;
            }
        }
    }
    count
}

fn main() {
    let episodes: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    println!("Random policy, rough sensor and disturbances, {episodes} episodes per cell.\n");
    println!(
        "| family | unshielded | vo, no inflation | vo, d_safe | vo, adaptive | vo, tracked |"
    );
    println!("|---|---|---|---|---|---|");
    for family in FAMILIES {
        let rough = format!("{family}_rough");
        let cell = |mode, inflation| {
            let n = collisions(&rough, mode, inflation, episodes);
            format!("{:.1} %", 100.0 * n as f64 / episodes as f64)
        };
        println!(
            "| {rough} | {} | {} | {} | {} | {} |",
            cell(ShieldMode::Off, Inflation::DSafe),
            cell(ShieldMode::Vo, Inflation::None),
            cell(ShieldMode::Vo, Inflation::DSafe),
            cell(ShieldMode::Vo, Inflation::Adaptive),
            cell(ShieldMode::Vo, Inflation::Tracked),
        );
    }
}
