//! Reciprocity of the shields among learning ships: goal-directed agents of every multi-agent
//! family behind VO, IVO and HIVO, with agent-agent collisions, infeasible steps and the path
//! length over the straight line (docs/multiagent.md).
//!
//! `cargo run --release -p searoom-sim --example reciprocity -- [EPISODES] [FAMILY:AGENTS]`

#[path = "../tests/multi/runner.rs"]
mod runner;

use searoom_sim::ShieldMode;

fn main() {
    let episodes: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse().expect("EPISODES must be a number"))
        .unwrap_or(1000);
    println!(
        "| family | agents | shield | episodes | collisions | of them unflagged | infeasible steps | episodes with one | goals | path / straight | first unflagged (seed, step, agents) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let only: Option<String> = std::env::args().nth(2);
    for (family, k) in [
        ("ma_head_on", 2),
        ("ma_crossing", 4),
        ("ma_imazu", 4),
        ("ma_circle", 8),
        ("ma_circle", 16),
        ("ma_circle", 32),
    ] {
        if only.as_ref().is_some_and(|o| *o != format!("{family}:{k}")) {
            continue;
        }
        for (name, mode) in [
            ("vo", ShieldMode::Vo),
            ("ivo", ShieldMode::Ivo),
            ("hivo", ShieldMode::Hivo),
        ] {
            let t = runner::run(family, k, mode, episodes, 0);
            println!(
                "| {family} | {k} | {name} | {} | {} | {} | {} | {} | {}/{} | {:.4} | {} |",
                t.episodes,
                t.collisions,
                t.collisions_unflagged,
                t.infeasible_steps,
                t.infeasible_episodes,
                t.goals,
                t.agents,
                t.path_ratio_sum / t.goals.max(1) as f64,
                t.first_unflagged
                    .map_or("-".to_string(), |(s, st, i, j)| format!(
                        "{s}, {st}, {i}-{j}"
                    ))
            );
        }
    }
}
