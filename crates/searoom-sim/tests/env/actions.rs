//! Action spaces, bad actions and configuration.

use super::*;

#[test]
fn continuous_corners_are_the_vcs_corners() {
    let mut turning = scenario(vec![], vec![]);
    turning.disturbances.current = CurrentConfig {
        velocity: [0.4, -0.3],
        ..Default::default()
    };
    let plain = scenario(vec![], vec![]);
    let mut large = scenario(vec![], vec![]);
    large.own_ship.ship.preset = "large_ship".into();
    large.own_ship.ship.speed = 6.0;
    large.dt = 10.0;
    for sc in [plain, turning, large] {
        let (mut env, mut obs) = continuous(&sc);
        // After a hard turn the sector is no longer centred on the heading.
        for round in 0..2 {
            let vcs = *env.vcs().unwrap();
            let (lo, hi) = vcs.speed_range();
            let hw = vcs.half_width();
            for (a, s, off) in [
                ([1.0, 1.0], hi, hw),
                ([1.0, -1.0], hi, -hw),
                ([-1.0, 1.0], lo, hw),
                ([-1.0, -1.0], lo, -hw),
            ] {
                let u = env.commanded_velocity(Action::Continuous(a)).unwrap();
                assert_eq!(u, vcs.velocity(s, off), "action {a:?}");
                assert!(vcs.contains(u));
            }
            let mid = env
                .commanded_velocity(Action::Continuous([0.0, 0.0]))
                .unwrap();
            assert!((mid - vcs.velocity(0.5 * (lo + hi), 0.0)).norm() < 1e-12);
            if round == 0 {
                env.step(Action::Continuous([0.3, -1.0]), &mut obs).unwrap();
                assert_ne!(env.world().unwrap().own().state.yaw_rate, 0.0);
            }
        }
    }
}

#[test]
fn discrete_actions_lie_in_the_vcs_and_turn_the_named_way() {
    let mut sc = scenario(vec![], vec![]);
    sc.disturbances.current = CurrentConfig {
        velocity: [0.3, 0.2],
        ..Default::default()
    };
    let (mut env, mut obs) = discrete(&sc);
    let mut rng = Lcg(3);
    for step in 0..60 {
        let vcs = *env.vcs().unwrap();
        let world = env.world().unwrap();
        let own = world.own().state;
        let heading_of = |u: Vec2| (u - vcs.center()).y.atan2((u - vcs.center()).x);
        let hold = env.commanded_velocity(Action::Discrete(0)).unwrap();
        for (i, m) in DISCRETE_ACTIONS.iter().enumerate() {
            let u = env.commanded_velocity(Action::Discrete(i)).unwrap();
            assert!(vcs.contains(u), "step {step}: {} outside the VCS", m.name);
            let turn = searoom_sim::angle::wrap_pi(heading_of(u) - heading_of(hold));
            // At a standstill through the water a velocity has no heading.
            let moving = (u - vcs.center()).norm() > 1e-9 && (hold - vcs.center()).norm() > 1e-9;
            if !moving {
                continue;
            }
            if m.name.starts_with("starboard") {
                assert!(turn <= 1e-12, "{} turned {turn}", m.name);
            }
            if m.name.starts_with("port") {
                assert!(turn >= -1e-12, "{} turned {turn}", m.name);
            }
        }
        // Holding keeps speed and heading when they are reachable (steady straight run).
        if own.yaw_rate == 0.0 {
            let w = hold - vcs.center();
            assert!((w.norm() - own.speed).abs() < 1e-9);
        }
        let a = (rng.next() * DISCRETE_ACTIONS.len() as f64) as usize;
        env.step(Action::Discrete(a), &mut obs).unwrap();
    }
}

#[test]
fn bad_actions_are_errors_and_change_nothing() {
    let sc = scenario(vec![], vec![]);
    let (mut env, mut obs) = continuous(&sc);
    let cases = [
        ([f64::NAN, 0.0], EnvError::NonFiniteAction { index: 0 }),
        ([0.0, f64::INFINITY], EnvError::NonFiniteAction { index: 1 }),
        (
            [1.0 + 1e-9, 0.0],
            EnvError::ActionOutOfRange {
                index: 0,
                value: 1.0 + 1e-9,
            },
        ),
        (
            [0.0, -2.0],
            EnvError::ActionOutOfRange {
                index: 1,
                value: -2.0,
            },
        ),
    ];
    for (a, want) in cases {
        assert_eq!(env.step(Action::Continuous(a), &mut obs), Err(want));
    }
    assert_eq!(
        env.step(Action::Discrete(0), &mut obs),
        Err(EnvError::WrongActionKind {
            expected: ActionKind::Continuous
        })
    );
    assert_eq!(env.world().unwrap().step_count(), 0);
    let mut short = vec![0.0; obs.len() - 1];
    assert!(matches!(
        env.step(Action::Continuous([0.0, 0.0]), &mut short),
        Err(EnvError::ObservationLength { .. })
    ));
    let (mut env, mut obs) = discrete(&sc);
    assert_eq!(
        env.step(Action::Discrete(DISCRETE_ACTIONS.len()), &mut obs),
        Err(EnvError::UnknownDiscreteAction {
            index: DISCRETE_ACTIONS.len()
        })
    );
    assert!(env.step(Action::Discrete(0), &mut obs).is_ok());
}

#[test]
fn step_and_state_before_reset_are_errors() {
    let mut env = Env::new(EnvConfig::default(), Unshielded).unwrap();
    let mut obs = vec![0.0; env.observation_len()];
    assert_eq!(
        env.step(Action::Continuous([0.0, 0.0]), &mut obs),
        Err(EnvError::NotReset)
    );
    assert_eq!(env.state(), Err(EnvError::NotReset));
    assert!(env.is_over());
}

#[test]
fn config_validation_and_serde() {
    let bad = EnvConfig {
        sensing_range: Some(-1.0),
        ..EnvConfig::default()
    };
    assert!(matches!(
        Env::new(bad, Unshielded).map(|_| ()),
        Err(EnvError::Config(SimError::Invalid {
            field: "sensing_range",
            ..
        }))
    ));
    let mut bad = EnvConfig::default();
    bad.rewards.near_miss = f64::NAN;
    assert!(matches!(
        bad.validate(),
        Err(EnvError::Config(SimError::Invalid {
            field: "rewards.near_miss",
            ..
        }))
    ));
    let mut bad = EnvConfig::default();
    bad.colreg_rewards.early_fraction = 1.5;
    assert!(bad.validate().is_err());
    let c = EnvConfig {
        k_obstacles: 3,
        action: ActionKind::Discrete,
        ..EnvConfig::default()
    };
    let s = serde_json::to_string(&c).unwrap();
    assert_eq!(serde_json::from_str::<EnvConfig>(&s).unwrap(), c);
    let d: EnvConfig = serde_json::from_str(r#"{"action": "discrete"}"#).unwrap();
    assert_eq!(d.action, ActionKind::Discrete);
    assert_eq!(d.k_obstacles, 8);
    assert!(serde_json::from_str::<EnvConfig>(r#"{"k": 3}"#).is_err());
    assert!(serde_json::from_str::<EnvConfig>(r#"{"rewards": {"goals": 1}}"#).is_err());
}
