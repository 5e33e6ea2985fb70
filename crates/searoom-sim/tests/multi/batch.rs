//! The multi-agent batch: slots are the worlds' agents, stepped as the worlds alone would
//! be, with the black-death convention and the closing step.

use searoom_sim::multi::MultiBatch;
use searoom_sim::{Action, EnvConfig, MultiEnv, MultiSource, ShieldConfig, StepOutcome};

use super::action;

#[test]
fn a_batch_steps_each_world_as_it_would_step_alone() {
    let (w, k) = (5, 3);
    let source = MultiSource::parse("ma_circle", k).unwrap();
    let shield = ShieldConfig::default();
    let mut batch = MultiBatch::new(EnvConfig::default(), shield, source.clone(), w, k, 2).unwrap();
    let len = batch.observation_len();
    let mut obs = vec![0.0; w * k * len];
    batch.reset(Some(40), &mut obs).unwrap();
    let mut alone: Vec<MultiEnv> = (0..w)
        .map(|_| MultiEnv::new(EnvConfig::default(), shield, k).unwrap())
        .collect();
    let mut a_obs = vec![vec![0.0; k * len]; w];
    let mut seeds: Vec<u64> = (0..w as u64).map(|i| 40 + i).collect();
    for (i, env) in alone.iter_mut().enumerate() {
        env.reset(&source.scenario(seeds[i]).unwrap(), seeds[i], &mut a_obs[i])
            .unwrap();
    }
    let mut outs: Vec<Option<StepOutcome>> = vec![None; k];
    let mut closings = 0;
    for step in 0..400u64 {
        let actions: Vec<Action> = (0..w * k).map(|s| action(step, s)).collect();
        batch.step(&actions, &mut obs).unwrap();
        for (i, env) in alone.iter_mut().enumerate() {
            let rows = &obs[i * k * len..(i + 1) * k * len];
            let (rewards, dones) = (
                &batch.rewards()[i * k..(i + 1) * k],
                &batch.dones()[i * k..(i + 1) * k],
            );
            if env.is_over() {
                // The closing step: done, reward 0, then the next seed's first observation.
                closings += 1;
                assert!(batch.closed()[i] && dones.iter().all(|&d| d));
                assert!(rewards.iter().all(|&r| r == 0.0));
                seeds[i] = searoom_sim::next_episode_seed(seeds[i]);
                env.reset(&source.scenario(seeds[i]).unwrap(), seeds[i], &mut a_obs[i])
                    .unwrap();
            } else {
                env.step(&actions[i * k..(i + 1) * k], &mut a_obs[i], &mut outs)
                    .unwrap();
                assert!(!batch.closed()[i] && dones.iter().all(|&d| !d));
                for (r, o) in rewards.iter().zip(&outs) {
                    assert_eq!(*r, o.map_or(0.0, |o| o.reward as f32));
                }
            }
            assert_eq!(rows, &a_obs[i][..], "world {i} step {step}");
        }
    }
    assert!(closings > 0, "no world ended in 400 steps");
}

#[test]
fn sizes_and_actions_are_checked() {
    let source = MultiSource::parse("ma_head_on", 2).unwrap();
    let c = EnvConfig::default();
    let s = ShieldConfig::default();
    assert!(MultiBatch::new(c.clone(), s, source.clone(), 0, 2, 1).is_err());
    assert!(MultiBatch::new(c.clone(), s, source.clone(), 1 << 13, 2, 1).is_ok());
    assert!(MultiBatch::new(c.clone(), s, source.clone(), (1 << 13) + 1, 2, 1).is_err());
    let circle = MultiSource::parse("ma_circle", 256).unwrap();
    assert!(MultiBatch::new(c.clone(), s, circle.clone(), 16, 256, 1).is_ok());
    assert!(MultiBatch::new(c.clone(), s, circle, 17, 256, 1).is_err());
    assert!(MultiBatch::new(c.clone(), s, source.clone(), 2, 2, 0).is_err());
    assert!(MultiSource::parse("ma_head_on", 3).is_err());
    let mut b = MultiBatch::new(c, s, source, 2, 2, 1).unwrap();
    let mut obs = vec![0.0; 4 * b.observation_len()];
    let ok = [Action::Continuous([0.0, 0.0]); 4];
    assert!(b.step(&ok, &mut obs).is_err());
    b.reset(Some(0), &mut obs).unwrap();
    let mut bad = ok;
    bad[3] = Action::Continuous([2.0, 0.0]);
    let e = b.step(&bad, &mut obs).unwrap_err();
    assert!(e.to_string().starts_with("agent_3:"), "{e}");
    b.step(&ok, &mut obs).unwrap();
}
