//! The batch against N independent environments: the same seeds give the same observations,
//! outcomes and episode seeds, bit for bit, across autoresets and time-limit truncations,
//! serially and on the pool.

use searoom_sim::{
    Action, ActionKind, Autoreset, Batch, BatchError, CountColumn, Env, EnvConfig, EnvError,
    FamilyParams, FlagColumn, FloatColumn, ScenarioSource, Shield, ShieldConfig, StepOutcome,
    next_episode_seed,
};

/// A deterministic action sequence that turns, brakes and accelerates.
fn action(env: usize, step: usize, kind: ActionKind) -> Action {
    match kind {
        ActionKind::Continuous => {
            let t = (env * 7 + step) as f64;
            Action::Continuous([(0.37 * t).sin(), (0.23 * t).cos()])
        }
        ActionKind::Discrete => Action::Discrete((env * 3 + step * 5) % 9),
    }
}

fn config(kind: ActionKind) -> EnvConfig {
    EnvConfig {
        action: kind,
        ..EnvConfig::default()
    }
}

/// One independent environment that resets itself the way the batch's autoreset does.
struct Single {
    env: Env<Shield>,
    seed: u64,
    obs: Vec<f32>,
}

fn compare(
    family: &str,
    n: usize,
    steps: usize,
    mode: Autoreset,
    threads: usize,
    kind: ActionKind,
) {
    let params = FamilyParams {
        n_ships: 4,
        ..FamilyParams::default()
    };
    let source = ScenarioSource::parse(family, &params).unwrap();
    let shield = ShieldConfig::default();
    let mut batch = Batch::new(n, config(kind), shield, source.clone(), mode, threads).unwrap();
    let d = batch.observation_len();
    let mut obs = vec![0.0f32; n * d];
    let first_seed = 1000;
    let seeds: Vec<Option<u64>> = (0..n).map(|i| Some(first_seed + i as u64)).collect();
    batch.reset(&seeds, &mut obs).unwrap();
    assert_eq!(
        batch.parallel(),
        threads > 1,
        "the test must run where it says it runs"
    );

    let mut singles: Vec<Single> = (0..n)
        .map(|i| {
            let mut env = Env::new(config(kind), Shield::new(shield).unwrap()).unwrap();
            let seed = first_seed + i as u64;
            let mut o = vec![0.0f32; d];
            env.reset(&source.scenario(seed).unwrap(), seed, &mut o)
                .unwrap();
            Single { env, seed, obs: o }
        })
        .collect();
    for (i, s) in singles.iter().enumerate() {
        assert_eq!(
            bits(&obs[i * d..(i + 1) * d]),
            bits(&s.obs),
            "reset obs of env {i}"
        );
    }

    let mut pending = vec![false; n];
    let mut endings = 0;
    for step in 0..steps {
        let actions: Vec<Action> = (0..n).map(|i| action(i, step, kind)).collect();
        batch.step(&actions, &mut obs).unwrap();
        for (i, s) in singles.iter_mut().enumerate() {
            let expect: Option<StepOutcome> = if pending[i] {
                s.seed = next_episode_seed(s.seed);
                s.env
                    .reset(&source.scenario(s.seed).unwrap(), s.seed, &mut s.obs)
                    .unwrap();
                pending[i] = false;
                None
            } else {
                let out = s.env.step(actions[i], &mut s.obs).unwrap();
                if out.terminated || out.truncated {
                    endings += 1;
                    match mode {
                        Autoreset::NextStep => pending[i] = true,
                        Autoreset::SameStep => {
                            let fin = &batch.final_obs()[i * d..(i + 1) * d];
                            assert_eq!(bits(fin), bits(&s.obs), "final obs of env {i}");
                            s.seed = next_episode_seed(s.seed);
                            let sc = source.scenario(s.seed).unwrap();
                            s.env.reset(&sc, s.seed, &mut s.obs).unwrap();
                        }
                        Autoreset::Disabled => unreachable!(),
                    }
                }
                Some(out)
            };
            assert_eq!(
                batch.outcomes()[i],
                expect,
                "outcome of env {i} at step {step}"
            );
            let ended = expect.is_some_and(|o| o.terminated || o.truncated);
            assert_eq!(
                batch.ended()[i],
                ended,
                "ended flag of env {i} at step {step}"
            );
            let row = &obs[i * d..(i + 1) * d];
            assert_eq!(bits(row), bits(&s.obs), "obs of env {i} at step {step}");
        }
        check_columns(&batch);
        let seeds: Vec<u64> = batch.seeds().collect();
        let expect: Vec<u64> = singles.iter().map(|s| s.seed).collect();
        assert_eq!(seeds, expect);
    }
    assert!(
        endings > 0,
        "{family}: no episode ended in {steps} steps; the test saw no autoreset"
    );
}

/// The batch's columns hold exactly its outcomes, zeros where an environment did not step.
fn check_columns(batch: &Batch) {
    let cols = batch.columns();
    // The blocks are the columns one after another, in the order of their indices.
    let n = batch.num_envs();
    let (floats, flags, counts) = (cols.float_block(), cols.flag_block(), cols.count_block());
    assert_eq!(floats.len(), FloatColumn::COUNT * n);
    for c in [
        FloatColumn::Reward,
        FloatColumn::MinDcpa,
        FloatColumn::MaxInflation,
        FloatColumn::Term(3),
        FloatColumn::RawTerm(10),
    ] {
        assert_eq!(&floats[c.index() * n..(c.index() + 1) * n], cols.float(c));
    }
    for (k, c) in [(1, FlagColumn::Truncated), (14, FlagColumn::TimeLimit)] {
        assert_eq!((c as usize, &flags[k * n..(k + 1) * n]), (k, cols.flag(c)));
    }
    for (k, c) in [(0, CountColumn::Cones), (4, CountColumn::Step)] {
        assert_eq!(
            (c as usize, &counts[k * n..(k + 1) * n]),
            (k, cols.count(c))
        );
    }
    for (i, o) in batch.outcomes().iter().enumerate() {
        let f = |c: FloatColumn| cols.float(c)[i];
        let b = |c: FlagColumn| cols.flag(c)[i];
        let k = |c: CountColumn| cols.count(c)[i];
        match o {
            None => {
                assert_eq!(f(FloatColumn::Reward), 0.0);
                assert!(!b(FlagColumn::Terminated) && !b(FlagColumn::Intervened));
                assert_eq!((k(CountColumn::Step), cols.executed()[i]), (0, [0.0; 2]));
            }
            Some(o) => {
                assert_eq!(f(FloatColumn::Reward).to_bits(), o.reward.to_bits());
                assert_eq!(f(FloatColumn::Cost), o.cost);
                assert_eq!(f(FloatColumn::MinTtcAfter), o.filter.min_ttc_after);
                assert_eq!(f(FloatColumn::MinDcpa), o.events.min_dcpa);
                assert_eq!(f(FloatColumn::MaxInflation), o.filter.max_inflation);
                let terms = o.terms.as_array();
                let raw = o.raw_terms.as_array();
                for t in 0..terms.len() {
                    assert_eq!(f(FloatColumn::Term(t)), terms[t]);
                    assert_eq!(f(FloatColumn::RawTerm(t)), raw[t]);
                }
                assert_eq!(b(FlagColumn::Terminated), o.terminated);
                assert_eq!(b(FlagColumn::Truncated), o.truncated);
                assert_eq!(b(FlagColumn::Rule16), o.violations.rule16);
                assert_eq!(b(FlagColumn::Intervened), o.filter.intervened);
                assert_eq!(b(FlagColumn::TimeLimit), o.events.time_limit);
                assert_eq!(k(CountColumn::Cones), o.filter.cones as i64);
                assert_eq!(k(CountColumn::Step), o.events.step as i64);
                assert_eq!(
                    cols.commanded()[i],
                    [o.filter.commanded.x, o.filter.commanded.y]
                );
                assert_eq!(
                    cols.executed()[i],
                    [o.filter.executed.x, o.filter.executed.y]
                );
            }
        }
    }
}

fn bits(x: &[f32]) -> Vec<u32> {
    x.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn next_step_batch_matches_independent_environments_serially() {
    compare(
        "head_on",
        6,
        900,
        Autoreset::NextStep,
        1,
        ActionKind::Continuous,
    );
}

#[test]
fn next_step_batch_matches_independent_environments_on_the_pool() {
    compare(
        "mixed",
        64,
        700,
        Autoreset::NextStep,
        2,
        ActionKind::Continuous,
    );
}

#[test]
fn same_step_batch_matches_independent_environments_on_the_pool() {
    compare(
        "mixed",
        64,
        700,
        Autoreset::SameStep,
        2,
        ActionKind::Discrete,
    );
}

/// `n` discrete-action environments on one thread, all running `family`'s scenario of `seed`
/// with the time limit `time_limit`.
fn fixed_batch(family: &str, seed: u64, time_limit: f64, n: usize, autoreset: Autoreset) -> Batch {
    let mut sc = ScenarioSource::parse(family, &FamilyParams::default())
        .unwrap()
        .scenario(seed)
        .unwrap()
        .into_owned();
    sc.time_limit = time_limit;
    let source = ScenarioSource::Fixed(Box::new(sc));
    let cfg = config(ActionKind::Discrete);
    Batch::new(n, cfg, ShieldConfig::default(), source, autoreset, 1).unwrap()
}

#[test]
fn time_limit_truncations_autoreset_like_terminations() {
    // Holding course and speed in an overtaking scenario is slow to reach the goal: with a
    // scenario time limit of 30 s every episode is cut by the limit.
    let mut batch = fixed_batch("overtaking", 3, 30.0, 4, Autoreset::SameStep);
    let mut obs = vec![0.0f32; 4 * batch.observation_len()];
    batch
        .reset(&[Some(1), Some(2), Some(3), Some(4)], &mut obs)
        .unwrap();
    let hold = vec![Action::Discrete(0); 4];
    let mut truncations = 0;
    for _ in 0..95 {
        batch.step(&hold, &mut obs).unwrap();
        for (o, &e) in batch.outcomes().iter().zip(batch.ended()) {
            let o = o.expect("SAME_STEP steps every environment");
            assert_eq!(e, o.truncated || o.terminated);
            truncations += usize::from(o.truncated);
        }
    }
    assert_eq!(
        truncations,
        4 * 3,
        "each environment truncated at 30, 60 and 90 s"
    );
    let chained: Vec<u64> = (1..=4)
        .map(|s| (0..3).fold(s, |s, _| next_episode_seed(s)))
        .collect();
    assert_eq!(batch.seeds().collect::<Vec<_>>(), chained);
}

#[test]
fn a_bad_action_leaves_every_environment_unstepped() {
    let source = ScenarioSource::parse("crossing_give_way", &FamilyParams::default()).unwrap();
    let cfg = config(ActionKind::Continuous);
    let mut batch = Batch::new(
        3,
        cfg,
        ShieldConfig::default(),
        source,
        Autoreset::NextStep,
        1,
    )
    .unwrap();
    let d = batch.observation_len();
    let mut obs = vec![0.0f32; 3 * d];
    batch.reset(&[Some(5), Some(6), Some(7)], &mut obs).unwrap();
    let before: Vec<f64> = (0..3)
        .map(|i| batch.env(i).unwrap().world().unwrap().time())
        .collect();
    let good = Action::Continuous([0.0, 0.0]);
    for (bad, index) in [
        (Action::Continuous([f64::NAN, 0.0]), 2),
        (Action::Continuous([0.0, 1.5]), 1),
        (Action::Discrete(0), 2),
    ] {
        let mut actions = vec![good; 3];
        actions[index] = bad;
        let err = batch.step(&actions, &mut obs).unwrap_err();
        assert!(
            matches!(err, BatchError::Env { index: i, .. } if i == index),
            "{err}"
        );
    }
    let err = batch.step(&[good; 2], &mut obs).unwrap_err();
    assert!(
        matches!(
            err,
            BatchError::Argument {
                field: "actions",
                ..
            }
        ),
        "{err}"
    );
    let err = batch.step(&[good; 3], &mut obs[..d]).unwrap_err();
    assert!(
        matches!(
            err,
            BatchError::Argument {
                field: "obs_out",
                ..
            }
        ),
        "{err}"
    );
    let after: Vec<f64> = (0..3)
        .map(|i| batch.env(i).unwrap().world().unwrap().time())
        .collect();
    assert_eq!(before, after);
    batch.step(&[good; 3], &mut obs).unwrap();
}

#[test]
fn bad_batch_arguments_are_errors() {
    let source = ScenarioSource::parse("head_on", &FamilyParams::default()).unwrap();
    let cfg = config(ActionKind::Continuous);
    let sh = ShieldConfig::default();
    for n in [0, searoom_sim::batch::MAX_ENVS + 1] {
        let err = Batch::new(n, cfg.clone(), sh, source.clone(), Autoreset::NextStep, 0);
        assert!(matches!(
            err,
            Err(BatchError::Argument {
                field: "num_envs",
                ..
            })
        ));
    }
    let max = searoom_sim::batch::MAX_THREADS;
    let err = Batch::new(
        2,
        cfg.clone(),
        sh,
        source.clone(),
        Autoreset::NextStep,
        max + 1,
    );
    assert!(matches!(
        err,
        Err(BatchError::Argument {
            field: "threads",
            ..
        })
    ));
    let mut batch = Batch::new(2, cfg, sh, source, Autoreset::NextStep, 0).unwrap();
    let mut obs = vec![0.0f32; 2 * batch.observation_len()];
    let step = batch.step(&[Action::Continuous([0.0, 0.0]); 2], &mut obs);
    assert!(matches!(
        step,
        Err(BatchError::Env {
            error: EnvError::NotReset,
            ..
        })
    ));
    let err = batch.reset(&[Some(1), None], &mut obs).unwrap_err();
    assert!(
        matches!(err, BatchError::Argument { field: "seeds", .. }),
        "{err}"
    );
    batch.reset(&[Some(1), Some(2)], &mut obs).unwrap();
    // Seeds continue the chains once every environment has run.
    batch.reset(&[None, Some(9)], &mut obs).unwrap();
    assert_eq!(
        batch.seeds().collect::<Vec<_>>(),
        vec![next_episode_seed(1), 9]
    );
}

#[test]
fn disabled_autoreset_needs_a_masked_reset() {
    let mut batch = fixed_batch("head_on", 1, 5.0, 2, Autoreset::Disabled);
    let d = batch.observation_len();
    let mut obs = vec![0.0f32; 2 * d];
    batch.reset(&[Some(1), Some(2)], &mut obs).unwrap();
    let hold = [Action::Discrete(0); 2];
    for _ in 0..5 {
        batch.step(&hold, &mut obs).unwrap();
    }
    assert_eq!(batch.ended(), &[true, true]);
    let err = batch.step(&hold, &mut obs).unwrap_err();
    assert!(
        matches!(
            err,
            BatchError::Env {
                error: EnvError::EpisodeOver,
                ..
            }
        ),
        "{err}"
    );
    let keep = obs[d..].to_vec();
    batch
        .reset_masked(&[true, false], &[None, None], &mut obs)
        .unwrap();
    assert_eq!(obs[d..], keep[..], "the unmasked row is untouched");
    let err = batch.step(&hold, &mut obs).unwrap_err();
    assert!(matches!(err, BatchError::Env { index: 1, .. }), "{err}");
}

/// Helpers that went back to the pool between steps (a pause longer than they wait) are
/// called again, and the pool still steps exactly as one thread does; a batch whose size is
/// not a multiple of its parts covers every environment.
#[test]
fn a_pool_whose_helpers_went_idle_steps_as_one_thread_does() {
    let params = FamilyParams {
        n_ships: 4,
        ..FamilyParams::default()
    };
    let source = ScenarioSource::parse("mixed", &params).unwrap();
    let n = 61;
    let make = |threads| {
        let cfg = config(ActionKind::Continuous);
        let mut b = Batch::new(
            n,
            cfg,
            ShieldConfig::default(),
            source.clone(),
            Autoreset::SameStep,
            threads,
        )
        .unwrap();
        let mut obs = vec![0.0f32; n * b.observation_len()];
        let seeds: Vec<Option<u64>> = (0..n as u64).map(|i| Some(40 + i)).collect();
        b.reset(&seeds, &mut obs).unwrap();
        (b, obs)
    };
    let (mut pool, mut obs_pool) = make(3);
    let (mut serial, mut obs_serial) = make(1);
    assert!(pool.parallel() && !serial.parallel());
    let mut endings = 0;
    for step in 0..400 {
        let actions: Vec<Action> = (0..n)
            .map(|i| action(i, step, ActionKind::Continuous))
            .collect();
        if step % 50 == 7 {
            std::thread::sleep(searoom_sim::batch::HELPER_WAIT * 4);
        }
        pool.step(&actions, &mut obs_pool).unwrap();
        serial.step(&actions, &mut obs_serial).unwrap();
        check_columns(&pool);
        check_columns(&serial);
        assert_eq!(bits(&obs_pool), bits(&obs_serial), "step {step}");
        assert_eq!(pool.ended(), serial.ended(), "step {step}");
        endings += pool.ended().iter().filter(|&&e| e).count();
        assert_eq!(
            bits(pool.final_obs()),
            bits(serial.final_obs()),
            "step {step}"
        );
        for i in 0..n {
            assert_eq!(
                pool.outcomes()[i],
                serial.outcomes()[i],
                "env {i} step {step}"
            );
        }
    }
    assert!(endings > 0, "the run must cross autoresets");
    assert_eq!(
        pool.seeds().collect::<Vec<_>>(),
        serial.seeds().collect::<Vec<_>>()
    );
}
