//! The shield's soak: many seeded episodes per family through the native batch, with 95 %
//! Wilson intervals on collisions (and those with no infeasible step), episodes with an
//! infeasible step, the infeasible-step rate, near misses and goals reached.
//!
//! `cargo run --release -p searoom-sim --example soak -- [EPISODES=2000] [SUITE...]
//! [--envs 256] [--threads 2] [--only FAMILY,...] [--skip WORD,...] [--confidence 0.99]
//! [--lookahead 10] [--path-margin] [--with WORD] [--list-collisions]` (`--skip` leaves out
//! the rows whose label holds a word, `--with` keeps only those that hold it,
//! `--list-collisions` prints each collision episode's seed on stderr)
//! prints a Markdown table, one row per family and shield; the
//! suites (default all):
//! - `exact`: the canonical families (exact sensing, constant-velocity traffic), `vo`
//!   shield (the mode of the guarantee), random policy;
//! - `rough`: every `_rough` family, the `hivo` shield with `d_safe` on the raw detections
//!   (as before contact tracking), with `d_safe` on the tracks and with `tracked` (the
//!   default), random policy;
//! - `traffic`: `mixed` with rogue and with COLREG-reactive targets, exact and rough, the
//!   `hivo` shield (`d_safe`, and `tracked` on the rough variant) against none, random policy;
//! - `goal`: the `vo` planner (the goal command through the `hivo` shield with the COLREG
//!   manoeuvre setting) on every `_rough` family with `d_safe` on the raw detections, with
//!   `d_safe` and with `tracked`.
//!
//! Each environment of the batch counts its first `EPISODES / envs` episodes (the first
//! environments one more for the remainder), so short episodes (collisions) are not
//! over-counted by stopping at a total. Episode seeds are the batch's: environment `i` starts
//! at seed `i` and continues its chain. The random policy of an episode is seeded by the
//! episode's seed ([`policy_rng`]), so one episode is reproduced on its own from its seed:
//! `soak replay FAMILY SEED [vo|hivo]` replays it through a single environment and prints
//! the shield's report step by step.

use std::time::Instant;

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use searoom_sim::{
    Action, Autoreset, Batch, Env, EnvConfig, FAMILIES, FamilyParams, Inflation, ManoeuvreConfig,
    ScenarioSource, Shield, ShieldConfig, ShieldMode, TargetBehaviour, generate_by_name,
};

/// Own-ship observation entries the goal command reads (see the observation's feature table).
const GOAL_SIN: usize = 2;
const GOAL_COS: usize = 3;
const VCS_MID: usize = 9;
const VCS_HALF: usize = 10;

#[derive(Clone, Copy, PartialEq)]
enum Policy {
    Random,
    /// Head for the goal at the fastest reachable speed (`searoom.policies.goal_actions`).
    Goal,
}

struct Row {
    label: String,
    family: String,
    params: FamilyParams,
    shield: ShieldConfig,
    policy: Policy,
    /// The sensor's raw detections rather than tracks (as before contact tracking): one
    /// environment outside the batch, episodes of seeds `0..` (the batch's source generates
    /// its scenarios itself).
    raw: bool,
}

#[derive(Default)]
struct Tally {
    episodes: u64,
    collisions: u64,
    collisions_feasible: u64,
    infeasible_episodes: u64,
    steps: u64,
    infeasible_steps: u64,
    near_miss_episodes: u64,
    goals: u64,
}

/// The random policy's generator for the episode of `seed`.
fn policy_rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5EA5_0A4B)
}

fn random_action(rng: &mut Xoshiro256PlusPlus) -> [f64; 2] {
    [rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0)]
}

#[derive(Default, Clone, Copy)]
struct Episode {
    collided: bool,
    infeasible: bool,
    near_miss: bool,
    steps: u64,
    infeasible_steps: u64,
}

/// The 95 % Wilson score interval of `k` successes in `n` trials.
fn wilson(k: u64, n: u64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (k, n, z) = (k as f64, n as f64, 1.959_963_984_540_054);
    let p = k / n;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

fn cell(k: u64, n: u64) -> String {
    let (lo, hi) = wilson(k, n);
    let pct = |x: f64| {
        if x < 0.001 {
            format!("{:.3}", 100.0 * x)
        } else {
            format!("{:.2}", 100.0 * x)
        }
    };
    format!(
        "{k} ({} % [{}, {}])",
        pct(k as f64 / n.max(1) as f64),
        pct(lo),
        pct(hi)
    )
}

fn goal_action(obs: &[f32]) -> [f64; 2] {
    let bearing = f64::from(obs[GOAL_SIN]).atan2(f64::from(obs[GOAL_COS]));
    let mid = f64::from(obs[VCS_MID]) * std::f64::consts::PI;
    let half = (f64::from(obs[VCS_HALF]) * std::f64::consts::PI).max(1e-6);
    [1.0, ((bearing - mid) / half).clamp(-1.0, 1.0)]
}

fn run_raw(row: &Row, episodes: u64, list: bool) -> Tally {
    let shield = Shield::new(row.shield).expect("valid shield");
    let mut env = Env::new(EnvConfig::default(), shield).expect("valid env");
    let mut obs = vec![0.0f32; env.observation_len()];
    let mut tally = Tally::default();
    for seed in 0..episodes {
        let mut scenario = generate_by_name(&row.family, seed, &row.params).expect("known family");
        scenario.sensor.tracking = None;
        env.reset(&scenario, seed, &mut obs).expect("reset");
        let mut policy = policy_rng(seed);
        let mut e = Episode::default();
        loop {
            let a = match row.policy {
                Policy::Random => random_action(&mut policy),
                Policy::Goal => goal_action(&obs),
            };
            let o = env.step(Action::Continuous(a), &mut obs).expect("step");
            e.steps += 1;
            e.collided |= o.events.collision;
            e.near_miss |= o.events.near_miss;
            if o.filter.infeasible {
                e.infeasible = true;
                e.infeasible_steps += 1;
            }
            if o.terminated || o.truncated {
                if e.collided && list {
                    eprintln!("collision: {} seed {seed}", row.label);
                }
                tally.add(&e, o.events.goal_reached);
                break;
            }
        }
    }
    tally
}

impl Tally {
    fn add(&mut self, e: &Episode, goal: bool) {
        self.episodes += 1;
        self.collisions += u64::from(e.collided);
        self.collisions_feasible += u64::from(e.collided && !e.infeasible);
        self.infeasible_episodes += u64::from(e.infeasible);
        self.steps += e.steps;
        self.infeasible_steps += e.infeasible_steps;
        self.near_miss_episodes += u64::from(e.near_miss);
        self.goals += u64::from(goal);
    }
}

fn run(row: &Row, episodes: u64, envs: usize, threads: usize, list: bool) -> Tally {
    if row.raw {
        return run_raw(row, episodes, list);
    }
    let envs = envs.min(episodes.max(1) as usize);
    let source = ScenarioSource::parse(&row.family, &row.params).expect("known family");
    let mut batch = Batch::new(
        envs,
        EnvConfig::default(),
        row.shield,
        source,
        Autoreset::NextStep,
        threads,
    )
    .expect("valid batch");
    let obs_len = batch.observation_len();
    let mut obs = vec![0.0f32; envs * obs_len];
    let seeds: Vec<Option<u64>> = (0..envs as u64).map(Some).collect();
    batch.reset(&seeds, &mut obs).expect("reset");
    let quota: Vec<u64> = (0..envs as u64)
        .map(|i| episodes / envs as u64 + u64::from(i < episodes % envs as u64))
        .collect();
    let mut done = vec![0u64; envs];
    let mut current = vec![Episode::default(); envs];
    let mut tally = Tally::default();
    let mut seeds: Vec<u64> = batch.seeds().collect();
    let mut policies: Vec<_> = seeds.iter().map(|&s| policy_rng(s)).collect();
    let mut actions = vec![Action::Continuous([0.0, 0.0]); envs];
    while done.iter().zip(&quota).any(|(d, q)| d < q) {
        for (i, seed) in batch.seeds().enumerate() {
            if seed != seeds[i] {
                (seeds[i], policies[i]) = (seed, policy_rng(seed));
            }
        }
        for (i, a) in actions.iter_mut().enumerate() {
            *a = Action::Continuous(match row.policy {
                Policy::Random => random_action(&mut policies[i]),
                Policy::Goal => goal_action(&obs[i * obs_len..(i + 1) * obs_len]),
            });
        }
        batch.step(&actions, &mut obs).expect("step");
        for (i, outcome) in batch.outcomes().iter().enumerate() {
            let Some(o) = outcome else { continue };
            let e = &mut current[i];
            e.steps += 1;
            e.collided |= o.events.collision;
            e.near_miss |= o.events.near_miss;
            if o.filter.infeasible {
                e.infeasible = true;
                e.infeasible_steps += 1;
            }
            if !(o.terminated || o.truncated) {
                continue;
            }
            let e = std::mem::take(e);
            if done[i] >= quota[i] {
                continue;
            }
            if e.collided && list {
                eprintln!("collision: {} seed {}", row.label, seeds[i]);
            }
            done[i] += 1;
            tally.add(&e, o.events.goal_reached);
        }
    }
    tally
}

fn rows(suite: &str, tune: &ShieldConfig) -> Vec<Row> {
    let shield = |mode, inflation| ShieldConfig {
        mode,
        inflation,
        ..*tune
    };
    let params = |behaviour| FamilyParams {
        behaviour,
        ..FamilyParams::default()
    };
    let plain = FamilyParams::default();
    let inflations = [
        ("d_safe", Inflation::DSafe),
        ("tracked", Inflation::Tracked),
    ];
    let mut out = Vec::new();
    match suite {
        "exact" => {
            for f in FAMILIES {
                out.push(Row {
                    label: format!("{f} · vo"),
                    family: f.to_string(),
                    params: plain.clone(),
                    shield: shield(ShieldMode::Vo, Inflation::DSafe),
                    policy: Policy::Random,
                    raw: false,
                });
            }
        }
        "rough" => {
            for f in FAMILIES {
                out.push(Row {
                    label: format!("{f}_rough · hivo, d_safe, raw detections"),
                    family: format!("{f}_rough"),
                    params: plain.clone(),
                    shield: shield(ShieldMode::Hivo, Inflation::DSafe),
                    policy: Policy::Random,
                    raw: true,
                });
                for (name, inflation) in inflations {
                    out.push(Row {
                        label: format!("{f}_rough · hivo, {name}"),
                        family: format!("{f}_rough"),
                        params: plain.clone(),
                        shield: shield(ShieldMode::Hivo, inflation),
                        policy: Policy::Random,
                        raw: false,
                    });
                }
            }
        }
        "traffic" => {
            for (b, behaviour) in [
                ("rogue", TargetBehaviour::Rogue),
                ("colreg", TargetBehaviour::Colreg),
            ] {
                for family in ["mixed", "mixed_rough"] {
                    let default = shield(ShieldMode::Hivo, Inflation::DSafe);
                    let tracked = shield(ShieldMode::Hivo, Inflation::Tracked);
                    let mut cells = vec![
                        ("off", shield(ShieldMode::Off, Inflation::DSafe)),
                        ("hivo, d_safe", default),
                    ];
                    if family.ends_with("_rough") {
                        cells.push(("hivo, tracked", tracked));
                    }
                    for (name, s) in cells {
                        out.push(Row {
                            label: format!("{family}, {b} traffic · {name}"),
                            family: family.into(),
                            params: params(behaviour),
                            shield: s,
                            policy: Policy::Random,
                            raw: false,
                        });
                    }
                }
            }
        }
        "goal" => {
            for f in FAMILIES {
                out.push(Row {
                    label: format!("{f}_rough · vo planner, d_safe, raw detections"),
                    family: format!("{f}_rough"),
                    params: plain.clone(),
                    shield: ShieldConfig {
                        colreg_manoeuvre: Some(ManoeuvreConfig::default()),
                        ..shield(ShieldMode::Hivo, Inflation::DSafe)
                    },
                    policy: Policy::Goal,
                    raw: true,
                });
                for (name, inflation) in inflations {
                    out.push(Row {
                        label: format!("{f}_rough · vo planner, {name}"),
                        family: format!("{f}_rough"),
                        params: plain.clone(),
                        shield: ShieldConfig {
                            colreg_manoeuvre: Some(ManoeuvreConfig::default()),
                            ..shield(ShieldMode::Hivo, inflation)
                        },
                        policy: Policy::Goal,
                        raw: false,
                    });
                }
            }
        }
        other => panic!("unknown suite {other:?}: expected exact, rough, traffic or goal"),
    }
    out
}

/// One episode of the random policy through a single environment, step by step: the shield's
/// report, own ship's state and the nearest target's distance and closing speed.
fn replay(family: &str, seed: u64, mode: ShieldMode, tune: &ShieldConfig) {
    let config = ShieldConfig { mode, ..*tune };
    let mut env = Env::new(
        EnvConfig::default(),
        Shield::new(config).expect("valid shield"),
    )
    .expect("valid env");
    let scenario = generate_by_name(family, seed, &FamilyParams::default()).expect("known family");
    let mut obs = vec![0.0f32; env.observation_len()];
    env.reset(&scenario, seed, &mut obs).expect("reset");
    let mut policy = policy_rng(seed);
    loop {
        let a = random_action(&mut policy);
        let o = env.step(Action::Continuous(a), &mut obs).expect("step");
        let w = env.world().expect("running");
        let own = w.own();
        let nearest = w
            .targets()
            .iter()
            .map(|t| {
                let p = t.state.position - own.state.position;
                let gap = p.norm() - t.radius - own.radius;
                let closing = -p.dot(&(t.velocity - own.velocity)) / p.norm().max(1e-9);
                (gap, closing, t.id)
            })
            .fold(
                (f64::INFINITY, 0.0, 0),
                |a, b| if b.0 < a.0 { b } else { a },
            );
        let f = &o.filter;
        println!(
            "step {:4} a [{:+.3}, {:+.3}] cmd [{:+.3}, {:+.3}] exe [{:+.3}, {:+.3}] \
             infeasible {} ttc {:.1}->{:.1} cones {} | own speed {:.2} yaw {:+.4} | \
             nearest #{} gap {:.2} m closing {:+.2} m/s{}",
            o.events.step,
            a[0],
            a[1],
            f.commanded.x,
            f.commanded.y,
            f.executed.x,
            f.executed.y,
            u8::from(f.infeasible),
            f.min_ttc_before,
            f.min_ttc_after,
            f.cones,
            own.state.speed,
            own.state.yaw_rate,
            nearest.2,
            nearest.0,
            nearest.1,
            if o.events.collision { " COLLISION" } else { "" }
        );
        if o.terminated || o.truncated {
            break;
        }
    }
}

fn main() {
    let mut episodes = 2000u64;
    let (mut envs, mut threads) = (256usize, 2usize);
    let mut only: Option<String> = None;
    let mut skip: Option<String> = None;
    let mut with: Option<String> = None;
    let mut suites = Vec::new();
    let mut list = false;
    let mut tune = ShieldConfig::default();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = |name: &str| -> f64 {
            args.next()
                .and_then(|v| v.parse().ok())
                .unwrap_or_else(|| panic!("{name} needs a number"))
        };
        match a.as_str() {
            "--envs" => envs = (value("--envs") as usize).max(1),
            "--threads" => threads = (value("--threads") as usize).max(1),
            "--confidence" => tune.tracked_confidence = value("--confidence"),
            "--lookahead" => tune.tracked_lookahead = value("--lookahead"),
            "--path-margin" => tune.path_margin = true,
            "--list-collisions" => list = true,
            "--only" => {
                only = args.next();
            }
            "--skip" => {
                skip = args.next();
            }
            "--with" => {
                with = args.next();
            }
            _ => match a.parse() {
                Ok(n) => episodes = n,
                Err(_) => suites.push(a),
            },
        }
    }
    if suites.first().is_some_and(|s| s == "replay") {
        let family = suites.get(1).expect("replay FAMILY SEED [vo|hivo|off]");
        let seed = episodes;
        let mode = match suites.get(2).map(String::as_str) {
            None | Some("vo") => ShieldMode::Vo,
            Some("hivo") => ShieldMode::Hivo,
            Some("off") => ShieldMode::Off,
            Some(other) => panic!("unknown mode {other:?}"),
        };
        tune.validate().expect("valid tracked settings");
        replay(family, seed, mode, &tune);
        return;
    }
    if suites.is_empty() {
        suites = ["exact", "rough", "traffic", "goal"]
            .map(String::from)
            .to_vec();
    }
    tune.validate().expect("valid tracked settings");
    println!(
        "Soak: {episodes} episodes per row, {envs} environments, seeds 0.. per environment; \
         counts with 95 % Wilson intervals; tracked bound at {} % within {} s; path margin {}.\n",
        100.0 * tune.tracked_confidence,
        tune.tracked_lookahead,
        if tune.path_margin { "on" } else { "off" }
    );
    println!(
        "| family · shield | episodes | collisions | of them with no infeasible step | \
         episodes with an infeasible step | infeasible steps | near-miss episodes | goal reached |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for suite in &suites {
        for row in rows(suite, &tune) {
            if only
                .as_ref()
                .is_some_and(|o| !o.split(',').any(|f| f == row.family))
            {
                continue;
            }
            if skip
                .as_ref()
                .is_some_and(|k| k.split(',').any(|w| row.label.contains(w)))
            {
                continue;
            }
            if with
                .as_ref()
                .is_some_and(|w| !row.label.contains(w.as_str()))
            {
                continue;
            }
            let start = Instant::now();
            let t = run(&row, episodes, envs, threads, list);
            let secs = start.elapsed().as_secs_f64();
            eprintln!(
                "{}: {} episodes, {} steps in {secs:.1} s ({:.0} steps/s)",
                row.label,
                t.episodes,
                t.steps,
                t.steps as f64 / secs
            );
            println!(
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                row.label,
                t.episodes,
                cell(t.collisions, t.episodes),
                cell(t.collisions_feasible, t.episodes),
                cell(t.infeasible_episodes, t.episodes),
                cell(t.infeasible_steps, t.steps),
                cell(t.near_miss_episodes, t.episodes),
                cell(t.goals, t.episodes),
            );
        }
    }
}
