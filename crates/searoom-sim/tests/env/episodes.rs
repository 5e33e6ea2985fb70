//! Episodes: ends, rollouts, resets, the state export, the filter seam and errors.

use super::*;

#[test]
fn time_limit_truncates_and_bounds_terminate() {
    let mut sc = scenario(vec![], vec![]);
    sc.time_limit = 5.0;
    let (mut env, mut obs) = continuous(&sc);
    for k in 1..=5 {
        let o = env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
        assert_eq!((o.terminated, o.truncated), (false, k == 5), "step {k}");
        assert_eq!(o.events.time_limit, k == 5);
        assert_eq!(o.cost, 0.0);
    }
    assert!(env.is_over());
    assert_eq!(
        env.step(Action::Continuous([0.0, 0.0]), &mut obs),
        Err(EnvError::EpisodeOver)
    );
    // Reset starts again.
    env.reset(&sc, 1, &mut obs).unwrap();
    assert!(env.step(Action::Continuous([0.0, 0.0]), &mut obs).is_ok());

    let mut sc = scenario(vec![], vec![]);
    sc.bounds = Some(Bounds {
        min: [-50.0, -50.0],
        max: [50.0, 7.0],
    });
    let (mut env, mut obs) = continuous(&sc);
    let mut ended = None;
    for k in 0..5 {
        let o = env.step(Action::Continuous([1.0, 0.0]), &mut obs).unwrap();
        if o.terminated {
            ended = Some((k, o));
            break;
        }
        assert_eq!(o.raw_terms.out_of_bounds, 0.0);
    }
    let (_, o) = ended.expect("left the box");
    assert!(o.events.out_of_bounds && !o.truncated);
    assert_eq!(o.raw_terms.out_of_bounds, -1.0);
}

fn rollout(name: &str, seed: u64, kind: ActionKind, steps: usize) -> (Vec<u32>, String) {
    let params = FamilyParams {
        n_ships: 6,
        ..FamilyParams::default()
    };
    let sc = generate_by_name(name, seed, &params).unwrap();
    let cfg = EnvConfig {
        action: kind,
        ..EnvConfig::default()
    };
    let (mut env, mut obs) = make(&sc, cfg, Unshielded);
    let mut rng = Lcg(seed ^ 0x9e37);
    let mut bits: Vec<u32> = obs.iter().map(|x| x.to_bits()).collect();
    let mut log = String::new();
    for _ in 0..steps {
        let action = match kind {
            ActionKind::Continuous => {
                Action::Continuous([2.0 * rng.next() - 1.0, 2.0 * rng.next() - 1.0])
            }
            ActionKind::Discrete => {
                Action::Discrete((rng.next() * DISCRETE_ACTIONS.len() as f64) as usize)
            }
        };
        let o = env.step(action, &mut obs).unwrap();
        assert!(
            obs.iter()
                .all(|x| x.is_finite() && (-1.0..=1.0).contains(x)),
            "{name} seed {seed}: {obs:?}"
        );
        assert!(o.reward.is_finite() && o.cost.is_finite(), "{name}: {o:?}");
        assert!(
            o.raw_terms.as_array().iter().all(|t| t.is_finite()),
            "{o:?}"
        );
        assert!(!o.filter.min_ttc_before.is_nan());
        bits.extend(obs.iter().map(|x| x.to_bits()));
        log.push_str(&format!("{o:?}\n"));
        if o.terminated || o.truncated {
            break;
        }
    }
    (bits, log)
}

#[test]
fn random_rollouts_over_every_family_stay_finite() {
    for name in FAMILIES {
        for seed in 0..2 {
            for kind in [ActionKind::Continuous, ActionKind::Discrete] {
                rollout(name, seed, kind, 150);
            }
        }
        rollout(&format!("{name}_rough"), 5, ActionKind::Continuous, 150);
    }
}

#[test]
fn same_seed_and_actions_give_identical_episodes() {
    for name in ["multi_ship_rough", "harbour", "imazu_rough"] {
        let a = rollout(name, 11, ActionKind::Continuous, 120);
        let b = rollout(name, 11, ActionKind::Continuous, 120);
        assert_eq!(a, b, "{name}");
        let c = rollout(name, 12, ActionKind::Continuous, 120);
        assert_ne!(a.0, c.0, "{name}: another seed, another episode");
    }
}

#[test]
fn reset_reuses_the_environment_across_scenarios() {
    let big = generate_by_name("multi_ship", 1, &FamilyParams::default()).unwrap();
    let small = scenario(vec![], vec![]);
    let mut env = Env::new(EnvConfig::default(), Unshielded).unwrap();
    let mut obs = vec![0.0; env.observation_len()];
    for sc in [&big, &small, &big] {
        env.reset(sc, 3, &mut obs).unwrap();
        for _ in 0..5 {
            env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
        }
    }
    // The same episode after a detour through another scenario.
    let mut fresh = Env::new(EnvConfig::default(), Unshielded).unwrap();
    let mut obs2 = vec![0.0; obs.len()];
    fresh.reset(&big, 3, &mut obs2).unwrap();
    for _ in 0..5 {
        fresh
            .step(Action::Continuous([0.0, 0.0]), &mut obs2)
            .unwrap();
    }
    assert_eq!(obs, obs2);
}

#[test]
fn state_export_lists_every_ship_and_obstacle() {
    let sc = generate_by_name("harbour", 2, &FamilyParams::default()).unwrap();
    let (mut env, mut obs) = continuous(&sc);
    env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
    let s = env.state().unwrap();
    let world = env.world().unwrap();
    let n = world.ships().len();
    assert_eq!(n, sc.targets.len() + 1);
    for v in [
        &s.x, &s.y, &s.heading, &s.speed, &s.vx, &s.length, &s.radius,
    ] {
        assert_eq!(v.len(), n);
    }
    assert_eq!(
        (s.ship_id.len(), s.ship_role.len(), s.ship_encounter.len()),
        (n, n, n)
    );
    assert_eq!(s.ship_role[0], 0);
    assert!(s.ship_role[1..].iter().all(|&r| r > 0));
    for (i, ship) in world.ships().iter().enumerate() {
        assert_eq!(s.ship_id[i], ship.id);
        assert_eq!(s.x[i], ship.state.position.x);
        assert_eq!(s.radius[i], ship.radius);
        assert_eq!(s.beam[i], ship.preset.beam);
    }
    assert_eq!(s.time, world.time());
    assert_eq!(s.disc_x.len(), world.obstacles().outline_discs().len());
    assert_eq!(s.polygon_start.len(), s.polygon_obstacle.len() + 1);
    assert_eq!(*s.polygon_start.last().unwrap() as usize, s.polygon_x.len());
    assert!(
        !s.disc_x.is_empty() || !s.polygon_x.is_empty(),
        "a harbour has obstacles"
    );
}

#[test]
fn filter_sees_every_contact_with_its_role() {
    struct Spy(Vec<(usize, Vec<Option<Encounter>>, Vec<ContactDisc>)>);
    impl VelocityFilter for Spy {
        fn filter(&mut self, input: &FilterInput<'_>) -> Result<FilterReport, SimError> {
            self.0.push((
                input.statics.len(),
                input.roles.to_vec(),
                input.contacts.to_vec(),
            ));
            assert!(input.vcs.contains(input.commanded));
            Unshielded.filter(input)
        }
    }
    let sc = scenario(
        vec![target([0.0, 600.0], SOUTH, 3.0, cv())],
        vec![StaticObstacle::Disc {
            center: [50.0, 100.0],
            radius: 3.0,
        }],
    );
    let (mut env, mut obs) = make(&sc, EnvConfig::default(), Spy(Vec::new()));
    env.step(Action::Continuous([0.2, 0.4]), &mut obs).unwrap();
    let (statics, roles, contacts) = &env.filter().0[0];
    assert_eq!(*statics, 1);
    assert_eq!(roles, &vec![Some(Encounter::HeadOn)]);
    assert_eq!(contacts[0].position, Vec2::new(0.0, 600.0));
}

#[test]
fn environments_move_between_threads_and_fail_resets_cleanly() {
    fn send<T: Send + Clone>() {}
    send::<Env<Unshielded>>();
    let (mut env, mut obs) = continuous(&scenario(vec![], vec![]));
    let mut bad = scenario(vec![], vec![]);
    bad.dt = -1.0;
    assert!(matches!(
        env.reset(&bad, 0, &mut obs),
        Err(EnvError::Scenario(_))
    ));
    assert_eq!(
        env.step(Action::Continuous([0.0, 0.0]), &mut obs),
        Err(EnvError::NotReset)
    );
    use searoom_sim::env::observation::{
        OWN_FEATURE_MEANINGS, OWN_FEATURE_NAMES, OWN_FEATURE_SCALES, SLOT_FEATURE_MEANINGS,
        SLOT_FEATURE_SCALES,
    };
    assert_eq!(OWN_FEATURE_NAMES.len(), OWN_FEATURE_MEANINGS.len());
    assert_eq!(OWN_FEATURE_NAMES.len(), OWN_FEATURE_SCALES.len());
    assert_eq!(SLOT_FEATURE_NAMES.len(), SLOT_FEATURE_MEANINGS.len());
    assert_eq!(SLOT_FEATURE_NAMES.len(), SLOT_FEATURE_SCALES.len());
}

#[test]
fn sensing_range_follows_the_scenario_scale_unless_given() {
    let params = FamilyParams {
        own_preset: "large_ship".into(),
        ..FamilyParams::default()
    };
    let sc = generate_by_name("head_on", 4, &params).unwrap();
    let (mut env, mut obs) = continuous(&sc);
    assert_eq!(env.sensing_range(), sc.colreg.release_range);
    assert!(env.sensing_range() > 5000.0);
    // The target is observed exactly while within the range.
    let mut seen = false;
    for _ in 0..400 {
        let world = env.world().unwrap();
        let range = (world.targets()[0].state.position - world.own().state.position).norm();
        let within = range <= env.sensing_range();
        assert_eq!(
            slot(&obs, 0)[feature("mask")] == 1.0,
            within,
            "range {range}"
        );
        seen |= within;
        let o = env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
        if o.terminated || o.truncated {
            break;
        }
    }
    assert!(seen);
    let cfg = EnvConfig {
        sensing_range: Some(100.0),
        ..EnvConfig::default()
    };
    let (env, obs) = make(&sc, cfg, Unshielded);
    assert_eq!(env.sensing_range(), 100.0);
    assert_eq!(slot(&obs, 0)[feature("mask")], 0.0, "nothing within 100 m");
}

#[test]
fn a_breakwater_fills_one_slot_with_the_disc_dead_ahead() {
    // The chain's nearest disc is its south-west end; the one on the track lies farther.
    let sc = scenario(
        vec![],
        vec![StaticObstacle::DiscChain {
            points: vec![[-60.0, 100.0], [200.0, 400.0]],
            radius: 3.0,
        }],
    );
    let (_env, obs) = continuous(&sc);
    let st = feature("is_static");
    let statics = (0..8).filter(|&i| slot(&obs, i)[st] == 1.0).count();
    assert_eq!(statics, 1, "one slot per scenario obstacle");
    let first = slot(&obs, 0);
    assert_eq!(first[feature("in_vo")], 1.0);
    assert!(first[feature("rel_y")].abs() < 0.004, "{first:?}");
    assert!((first[feature("rel_x")] - 0.169).abs() < 0.004, "{first:?}");
}

#[test]
fn min_clearance_and_min_dcpa_summarise_the_targets() {
    let (mut env, mut obs) = continuous(&scenario(vec![], vec![]));
    let o = env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
    assert_eq!(o.events.min_clearance, f64::INFINITY);
    assert_eq!(o.events.min_dcpa, f64::INFINITY);
    // One target closing head-on (10 m off the track), one farther astern and receding.
    let sc = scenario(
        vec![
            target([10.0, 600.0], SOUTH, 3.0, cv()),
            target([0.0, -800.0], SOUTH, 3.0, cv()),
        ],
        vec![],
    );
    let (mut env, mut obs) = continuous(&sc);
    let o = env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
    let world = env.world().unwrap();
    let (own, ahead) = (world.own(), &world.targets()[0]);
    let gap = (ahead.state.position - own.state.position).norm() - ahead.radius - own.radius;
    assert_eq!(o.events.min_clearance, gap);
    let pairs = world.events().pairs();
    assert!(pairs[0].tcpa > 0.0 && pairs[1].tcpa < 0.0);
    assert_eq!(o.events.min_dcpa, pairs[0].dcpa);
    assert!(o.events.min_dcpa < 15.0, "{}", o.events.min_dcpa);
}

/// A filter that fails on its `fail_at`-th call: an error inside a step.
struct FailingFilter {
    calls: usize,
    fail_at: usize,
}

impl VelocityFilter for FailingFilter {
    fn filter(&mut self, input: &FilterInput<'_>) -> Result<FilterReport, SimError> {
        self.calls += 1;
        if self.calls == self.fail_at {
            return Err(SimError::Invalid {
                field: "filter",
                reason: "failed on purpose",
            });
        }
        Unshielded.filter(input)
    }
}

#[test]
fn an_error_inside_a_step_ends_the_episode_until_a_reset() {
    let sc = generate_by_name("head_on", 2, &FamilyParams::default()).unwrap();
    let filter = FailingFilter {
        calls: 0,
        fail_at: 3,
    };
    let (mut env, mut obs) = make(&sc, config(ActionKind::Continuous), filter);
    let hold = Action::Continuous([0.0, 0.0]);
    env.step(hold, &mut obs).unwrap();
    env.step(hold, &mut obs).unwrap();
    assert!(matches!(env.step(hold, &mut obs), Err(EnvError::Sim(_))));
    // Not the same error again: the episode is over and needs a reset.
    assert!(matches!(
        env.step(hold, &mut obs),
        Err(EnvError::EpisodeOver)
    ));
    assert!(env.is_over());
    env.reset(&sc, 7, &mut obs).unwrap();
    env.step(hold, &mut obs).unwrap();
}

#[test]
fn a_rejected_action_leaves_the_episode_running() {
    let sc = generate_by_name("head_on", 2, &FamilyParams::default()).unwrap();
    let (mut env, mut obs) = continuous(&sc);
    assert!(env.step(Action::Continuous([2.0, 0.0]), &mut obs).is_err());
    assert!(env.step(Action::Discrete(0), &mut obs).is_err());
    assert!(!env.is_over());
    env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
}
