//! The multi-agent environment: one agent is the single-agent environment bit for bit, seeds
//! fix episodes, agents leave, the families, bad input, and the shields' reciprocity.

mod batch;
mod reciprocity;
mod runner;

use searoom_sim::{
    Action, Env, EnvConfig, FamilyParams, MULTI_FAMILIES, MultiEnv, MultiError, Shield,
    ShieldConfig, StepOutcome, generate_by_name, generate_multi,
};

fn obs_and_outcomes(env: &MultiEnv) -> (Vec<f32>, Vec<Option<StepOutcome>>) {
    (
        vec![0.0; env.n_agents() * env.observation_len()],
        vec![None; env.n_agents()],
    )
}

/// A fixed pseudo-random action stream (a hash of the step and agent).
fn action(step: u64, agent: usize) -> Action {
    let h = |x: u64| {
        let z = x.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ (x >> 29);
        (z % 2001) as f64 / 1000.0 - 1.0
    };
    let key = step * 1000 + agent as u64;
    Action::Continuous([h(key), h(key ^ 0x5555)])
}

#[test]
fn one_agent_is_the_single_agent_environment_bit_for_bit() {
    for family in [
        "head_on",
        "multi_ship",
        "harbour",
        "crossing_give_way_rough",
    ] {
        let scenario = generate_by_name(family, 3, &FamilyParams::default()).unwrap();
        let shield = ShieldConfig::default();
        let mut single = Env::new(EnvConfig::default(), Shield::new(shield).unwrap()).unwrap();
        let mut multi = MultiEnv::new(EnvConfig::default(), shield, 1).unwrap();
        let (mut m_obs, mut outs) = obs_and_outcomes(&multi);
        let mut s_obs = vec![0.0; single.observation_len()];
        single.reset(&scenario, 3, &mut s_obs).unwrap();
        multi.reset(&scenario, 3, &mut m_obs).unwrap();
        assert_eq!(s_obs, m_obs, "{family}: first observation");
        let mut step = 0;
        while !single.is_over() {
            let a = action(step, 0);
            let s = single.step(a, &mut s_obs).unwrap();
            multi.step(&[a], &mut m_obs, &mut outs).unwrap();
            assert_eq!(Some(s), outs[0], "{family} step {step}");
            assert_eq!(s_obs, m_obs, "{family} step {step}");
            step += 1;
        }
        assert!(multi.is_over(), "{family}");
    }
}

fn episode(family: &str, k: usize, seed: u64) -> Vec<(Vec<f32>, Vec<Option<StepOutcome>>)> {
    let mut env = MultiEnv::new(EnvConfig::default(), ShieldConfig::default(), k).unwrap();
    let (mut obs, mut outs) = obs_and_outcomes(&env);
    let scenario = generate_multi(family, seed, k).unwrap();
    env.reset(&scenario, seed, &mut obs).unwrap();
    let mut trace = vec![(obs.clone(), outs.clone())];
    let mut step = 0;
    while !env.is_over() {
        let actions: Vec<Action> = (0..k).map(|i| action(step, i)).collect();
        env.step(&actions, &mut obs, &mut outs).unwrap();
        trace.push((obs.clone(), outs.clone()));
        step += 1;
    }
    trace
}

#[test]
fn a_seed_fixes_the_episode_bit_for_bit() {
    let a = episode("ma_circle", 6, 11);
    assert_eq!(a, episode("ma_circle", 6, 11));
    assert_ne!(a, episode("ma_circle", 6, 12));
}

#[test]
fn agents_that_leave_get_zero_rows_and_no_outcome_and_the_episode_ends_for_all() {
    let trace = episode("ma_crossing", 4, 5);
    let len = trace[0].0.len() / 4;
    let mut left = [false; 4];
    for (obs, outs) in &trace[1..] {
        for i in 0..4 {
            let row = &obs[i * len..(i + 1) * len];
            match &outs[i] {
                None => {
                    assert!(left[i], "agent {i} has no outcome before it left");
                    assert!(row.iter().all(|&x| x == 0.0));
                }
                Some(o) => {
                    assert!(!left[i], "agent {i} stepped after it left");
                    left[i] = o.terminated;
                }
            }
        }
    }
    let (_, last) = trace.last().unwrap();
    // The episode ended: every agent left or the time limit truncated those present.
    assert!(last.iter().flatten().all(|o| o.terminated || o.truncated));
}

#[test]
fn an_agent_that_leaves_disappears_from_the_others_contacts() {
    // Agent 1 of a head-on pair stops at once in the truth when it reaches... use a circle
    // with one agent made to leave early: its goal within one step of its start.
    let mut scenario = generate_multi("ma_circle", 2, 3).unwrap();
    let p = scenario.agents[0].ship.position;
    let h = scenario.agents[0].ship.heading;
    scenario.agents[0].goal = [p[0] + 12.0 * h.cos(), p[1] + 12.0 * h.sin()];
    let mut env = MultiEnv::new(EnvConfig::default(), ShieldConfig::default(), 3).unwrap();
    let (mut obs, mut outs) = obs_and_outcomes(&env);
    env.reset(&scenario, 0, &mut obs).unwrap();
    let contacts = |env: &MultiEnv, i: usize| env.agent(i).world().unwrap().contacts().len();
    assert_eq!((contacts(&env, 0), contacts(&env, 2)), (2, 2));
    let hold = [Action::Continuous([1.0, 0.0]); 3];
    while env.is_present(1) {
        env.step(&hold, &mut obs, &mut outs).unwrap();
    }
    assert!(outs[1].unwrap().events.goal_reached);
    assert_eq!((contacts(&env, 0), contacts(&env, 2)), (1, 1));
    let truth = env.truth().unwrap();
    assert!(truth.is_absent(1) && !truth.is_absent(2));
    let parked = truth.ships()[1].state.position;
    env.step(&hold, &mut obs, &mut outs).unwrap();
    assert_eq!(env.truth().unwrap().ships()[1].state.position, parked);
    assert!(outs[1].is_none());
}

#[test]
fn every_family_generates_valid_scenarios_for_every_count_it_takes() {
    for &(name, lo, hi) in MULTI_FAMILIES {
        for k in [lo, hi, (lo + hi) / 2].into_iter().filter(|&k| k <= 64) {
            for seed in 0..20 {
                let s = generate_multi(name, seed, k).unwrap();
                assert_eq!(s.agents.len() + 1, k, "{name}");
                assert_eq!(s, generate_multi(name, seed, k).unwrap());
            }
        }
        let e = generate_multi(name, 0, hi + 1).unwrap_err();
        assert_eq!(e.path, "params.n_agents", "{name}");
    }
    assert_eq!(generate_multi("nowhere", 0, 2).unwrap_err().path, "family");
    // 64 agents on the circle start clear of each other.
    generate_multi("ma_circle", 0, 64)
        .unwrap()
        .validate()
        .unwrap();
}

#[test]
fn bad_input_names_the_agent_and_changes_nothing() {
    let mut env = MultiEnv::new(EnvConfig::default(), ShieldConfig::default(), 3).unwrap();
    let (mut obs, mut outs) = obs_and_outcomes(&env);
    let ok = [Action::Continuous([0.0, 0.0]); 3];
    assert!(matches!(
        env.step(&ok, &mut obs, &mut outs),
        Err(MultiError::Agent { agent: 0, .. })
    ));
    let scenario = generate_multi("ma_circle", 1, 3).unwrap();
    env.reset(&scenario, 1, &mut obs).unwrap();
    let first = obs.clone();
    let mut bad = ok;
    bad[2] = Action::Continuous([0.0, f64::NAN]);
    let e = env.step(&bad, &mut obs, &mut outs).unwrap_err();
    assert!(e.to_string().starts_with("agent_2: action[1]"), "{e}");
    bad[2] = Action::Discrete(1);
    assert!(matches!(
        env.step(&bad, &mut obs, &mut outs),
        Err(MultiError::Agent { agent: 2, .. })
    ));
    assert_eq!(obs, first);
    assert_eq!(env.truth().unwrap().step_count(), 0);
    env.step(&ok, &mut obs, &mut outs).unwrap();
    let two = generate_multi("ma_head_on", 1, 2).unwrap();
    let e = env.reset(&two, 1, &mut obs).unwrap_err();
    assert!(
        matches!(e, MultiError::Scenario(ref s) if s.path == "agents"),
        "{e}"
    );
    assert!(MultiEnv::new(EnvConfig::default(), ShieldConfig::default(), 0).is_err());
    assert!(MultiEnv::new(EnvConfig::default(), ShieldConfig::default(), 257).is_err());
}

#[test]
fn a_single_agent_environment_rejects_further_learning_ships() {
    let scenario = generate_multi("ma_head_on", 0, 2).unwrap();
    let mut env = Env::new(
        EnvConfig::default(),
        Shield::new(ShieldConfig::default()).unwrap(),
    )
    .unwrap();
    let mut obs = vec![0.0; env.observation_len()];
    match env.reset(&scenario, 0, &mut obs) {
        Err(searoom_sim::EnvError::Scenario(e)) => assert_eq!(e.path, "agents"),
        other => panic!("{other:?}"),
    }
}
