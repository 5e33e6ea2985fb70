//! The environment core: action mapping, observation layout and ranking, every reward term in
//! a scene that should trigger it (and not otherwise), cost, episode end, determinism, the
//! state export, and random rollouts over every scenario family.

mod common;

use common::*;
use searoom_sim::env::observation::{OWN_FEATURES, SLOT_FEATURE_NAMES, SLOT_FEATURES};
use searoom_sim::env::{ContactDisc, FilterInput, FilterReport, Manoeuvre, min_ttc_unshielded};
use searoom_sim::scenario::{Behaviour, Bounds, Scenario, StaticObstacle};
use searoom_sim::{
    Action, ActionKind, CurrentConfig, DISCRETE_ACTIONS, Encounter, Env, EnvConfig, EnvError,
    FAMILIES, FamilyParams, RewardTerms, SimError, StepOutcome, Unshielded, Vec2, VelocityFilter,
    feature_names, generate_by_name, observation_len,
};

fn cv() -> Behaviour {
    Behaviour::ConstantVelocity
}

fn config(action: ActionKind) -> EnvConfig {
    EnvConfig {
        action,
        ..EnvConfig::default()
    }
}

fn make<F: VelocityFilter>(sc: &Scenario, config: EnvConfig, filter: F) -> (Env<F>, Vec<f32>) {
    let mut env = Env::new(config, filter).unwrap();
    let mut obs = vec![0.0; env.observation_len()];
    env.reset(sc, 7, &mut obs).unwrap();
    (env, obs)
}

fn continuous(sc: &Scenario) -> (Env, Vec<f32>) {
    make(sc, config(ActionKind::Continuous), Unshielded)
}

fn discrete(sc: &Scenario) -> (Env, Vec<f32>) {
    make(sc, config(ActionKind::Discrete), Unshielded)
}

fn index_of(name: &str) -> usize {
    DISCRETE_ACTIONS
        .iter()
        .position(|m: &Manoeuvre| m.name == name)
        .unwrap()
}

fn slot(obs: &[f32], i: usize) -> &[f32] {
    &obs[OWN_FEATURES + i * SLOT_FEATURES..OWN_FEATURES + (i + 1) * SLOT_FEATURES]
}

fn feature(name: &str) -> usize {
    SLOT_FEATURE_NAMES.iter().position(|n| *n == name).unwrap()
}

/// A small deterministic generator for random policies.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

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

#[test]
fn observation_has_its_length_padding_and_mask() {
    let sc = scenario(
        vec![
            target([100.0, 400.0], WEST, 2.0, cv()),
            target([-200.0, 100.0], EAST, 2.0, cv()),
            // Beyond the sensing range: not observed.
            target([0.0, 3000.0], SOUTH, 2.0, cv()),
        ],
        vec![],
    );
    let cfg = EnvConfig {
        k_obstacles: 4,
        ..EnvConfig::default()
    };
    let (mut env, mut obs) = make(&sc, cfg, Unshielded);
    assert_eq!(obs.len(), observation_len(4));
    assert_eq!(obs.len(), OWN_FEATURES + 4 * SLOT_FEATURES);
    assert_eq!(feature_names(4).len(), obs.len());
    for _ in 0..3 {
        let mask = feature("mask");
        assert_eq!(slot(&obs, 0)[mask], 1.0);
        assert_eq!(slot(&obs, 1)[mask], 1.0);
        assert!(slot(&obs, 2).iter().all(|&x| x == 0.0));
        assert!(slot(&obs, 3).iter().all(|&x| x == 0.0));
        assert!(
            obs.iter()
                .all(|x| x.is_finite() && (-1.0..=1.0).contains(x))
        );
        env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
    }
    // Own features: at 3 m/s of 5, goal dead ahead.
    let (mut env, obs) = make(&sc, EnvConfig::default(), Unshielded);
    assert_eq!(env.sensing_range(), 1000.0, "the USV scale's release range");
    assert!((obs[0] - 0.6).abs() < 1e-6, "own_speed {}", obs[0]);
    assert!(obs[2].abs() < 1e-6 && (obs[3] - 1.0).abs() < 1e-6);
    assert!((obs[4] - 1.0).abs() < 1e-6, "goal distance starts at 1");
    let mut short = vec![0.0; 5];
    assert!(matches!(
        env.reset(&sc, 0, &mut short),
        Err(EnvError::ObservationLength { .. })
    ));
}

#[test]
fn most_dangerous_obstacle_comes_first() {
    // A: near but passing wide and opening; B: far but dead on a collision course; a buoy off
    // the track, nearer than B.
    let sc = scenario(
        vec![
            target([120.0, 60.0], EAST, 3.0, cv()),
            target([0.0, 800.0], SOUTH, 3.0, cv()),
        ],
        vec![StaticObstacle::Disc {
            center: [-150.0, 300.0],
            radius: 5.0,
        }],
    );
    let (_env, obs) = continuous(&sc);
    let (rx, ry, st) = (feature("rel_x"), feature("rel_y"), feature("is_static"));
    let first = slot(&obs, 0);
    assert!(
        (first[rx] - 0.8).abs() < 1e-6 && first[ry].abs() < 1e-6,
        "collision course first: {first:?}"
    );
    assert_eq!(first[feature("in_vo")], 1.0);
    assert_eq!(first[feature("head_on")], 1.0);
    // Then the rest by gap: the opening ship at 134 m, then the buoy at 335 m.
    let second = slot(&obs, 1);
    assert!((second[ry] - -0.12).abs() < 1e-6, "{second:?}");
    assert_eq!(second[st], 0.0);
    assert_eq!(second[feature("in_vo")], 0.0);
    let third = slot(&obs, 2);
    assert_eq!(third[st], 1.0);
    assert!((third[ry] - 0.15).abs() < 1e-6 && (third[rx] - 0.3).abs() < 1e-6);
}

#[test]
fn progress_is_positive_towards_the_goal_and_negative_away() {
    let sc = scenario(vec![], vec![]);
    let (mut env, mut obs) = continuous(&sc);
    let o = env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
    assert!(o.raw_terms.progress > 0.5, "{:?}", o.raw_terms);
    let mut away = sc.clone();
    away.own_ship.ship.heading = SOUTH;
    let (mut env, mut obs) = continuous(&away);
    let o = env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
    assert!(o.raw_terms.progress < -0.5);
    assert_eq!(o.raw_terms.goal, 0.0);
}

#[test]
fn goal_bonus_at_the_goal_ends_the_episode() {
    let mut sc = scenario(vec![], vec![]);
    sc.own_ship.goal = [0.0, 8.0];
    sc.own_ship.goal_radius = 5.5;
    let (mut env, mut obs) = continuous(&sc);
    let o = env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
    assert!(o.events.goal_reached && o.terminated && !o.truncated);
    assert_eq!(o.raw_terms.goal, 1.0);
    assert_eq!(o.terms.goal, EnvConfig::default().rewards.goal);
    assert_eq!(o.cost, 0.0);
    assert_eq!(
        env.step(Action::Continuous([0.0, 0.0]), &mut obs),
        Err(EnvError::EpisodeOver)
    );
}

fn collision_scene() -> Scenario {
    scenario(vec![target([0.0, 9.0], SOUTH, 3.0, cv())], vec![])
}

#[test]
fn collision_penalty_terminates_unless_configured_to_continue() {
    let (mut env, mut obs) = continuous(&collision_scene());
    let o = env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
    assert!(o.events.collision && o.terminated);
    assert_eq!(o.raw_terms.collision, -1.0);
    assert_eq!(o.cost, 1.0);
    assert!(o.reward < -50.0);
    let cfg = EnvConfig {
        terminate_on_collision: false,
        ..EnvConfig::default()
    };
    let (mut env, mut obs) = make(&collision_scene(), cfg, Unshielded);
    let o = env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
    assert!(o.events.collision && !o.terminated);
    assert!(env.step(Action::Continuous([0.0, 0.0]), &mut obs).is_ok());
    // No collision in open water.
    let (mut env, mut obs) = continuous(&scenario(vec![], vec![]));
    let o = env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
    assert_eq!((o.raw_terms.collision, o.cost), (0.0, 0.0));
}

#[test]
fn near_miss_penalty_and_cost() {
    let sc = scenario(vec![target([12.0, 30.0], SOUTH, 3.0, cv())], vec![]);
    let (mut env, mut obs) = continuous(&sc);
    let mut seen = false;
    for _ in 0..8 {
        let o = env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
        assert!(!o.events.collision);
        if o.events.near_miss {
            seen = true;
            assert!(o.raw_terms.near_miss < 0.0 && o.raw_terms.near_miss >= -1.0);
            assert_eq!(o.cost, 1.0);
        } else {
            assert_eq!(o.raw_terms.near_miss, 0.0);
        }
    }
    assert!(seen);
}

/// Crossing give-way: the target on the starboard bow, heading west, on a collision course.
fn give_way_scene() -> Scenario {
    scenario(vec![target([300.0, 300.0], WEST, 3.0, cv())], vec![])
}

/// Head-on: the target dead ahead on the reciprocal course.
fn head_on_scene() -> Scenario {
    scenario(vec![target([0.0, 600.0], SOUTH, 3.0, cv())], vec![])
}

#[test]
fn give_way_starboard_turn_is_rewarded_and_port_turn_penalised() {
    for (sc, role) in [
        (give_way_scene(), Encounter::CrossingGiveWay),
        (head_on_scene(), Encounter::HeadOn),
    ] {
        let (env, _) = continuous(&sc);
        assert_eq!(env.world().unwrap().events().pairs()[0].encounter, role);
        let run = |a_heading: f64, steps: usize| {
            let (mut env, mut obs) = continuous(&sc);
            (0..steps)
                .map(|_| {
                    env.step(Action::Continuous([0.0, a_heading]), &mut obs)
                        .unwrap()
                })
                .collect::<Vec<StepOutcome>>()
        };
        let starboard = run(-1.0, 6);
        let total: f64 = starboard
            .iter()
            .map(|o| o.raw_terms.give_way_starboard)
            .sum();
        assert!(total > 0.3, "{role:?}: starboard credit {total}");
        assert!(total <= 1.0 + 1e-9, "credit is capped at one clear turn");
        for o in &starboard {
            assert_eq!(o.raw_terms.give_way_port, 0.0);
            assert!(!o.violations.any(), "{:?}", o.violations);
        }
        let port = run(1.0, 3);
        assert!(port.iter().all(|o| o.raw_terms.give_way_starboard == 0.0));
        assert!(port.iter().any(|o| o.raw_terms.give_way_port < 0.0));
        let flagged = port
            .iter()
            .any(|o| o.violations.rule14 || o.violations.rule16);
        assert!(flagged && port.iter().any(|o| o.cost == 1.0));
        if role == Encounter::HeadOn {
            assert!(port.iter().all(|o| !o.violations.rule16));
        } else {
            assert!(port.iter().all(|o| !o.violations.rule14));
        }
        // Holding course: neither.
        let hold = run(0.0, 3);
        assert!(hold.iter().all(
            |o| o.raw_terms.give_way_starboard.abs() < 1e-9 && o.raw_terms.give_way_port == 0.0
        ));
    }
    // Without an encounter a turn earns nothing.
    let (mut env, mut obs) = continuous(&scenario(vec![], vec![]));
    let o = env.step(Action::Continuous([0.0, -1.0]), &mut obs).unwrap();
    assert_eq!(o.raw_terms.give_way_starboard, 0.0);
}

#[test]
fn an_early_turn_earns_more_than_a_late_one() {
    let credit = |distance: f64| {
        let sc = scenario(vec![target([distance, distance], WEST, 3.0, cv())], vec![]);
        let (mut env, mut obs) = continuous(&sc);
        (0..6)
            .map(|_| {
                env.step(Action::Continuous([0.0, -1.0]), &mut obs)
                    .unwrap()
                    .raw_terms
                    .give_way_starboard
            })
            .sum::<f64>()
    };
    let (early, late) = (credit(450.0), credit(90.0));
    assert!(early > late + 0.1, "early {early}, late {late}");
}

#[test]
fn crossing_ahead_of_the_give_way_target_is_penalised() {
    let sc = scenario(vec![target([40.0, 40.0], WEST, 1.0, cv())], vec![]);
    let (env, _) = discrete(&sc);
    assert_eq!(
        env.world().unwrap().events().pairs()[0].encounter,
        Encounter::CrossingGiveWay
    );
    let run = |sc: &Scenario, action: usize| {
        let (mut env, mut obs) = discrete(sc);
        let mut events = 0;
        for _ in 0..25 {
            let o = env.step(Action::Discrete(action), &mut obs).unwrap();
            assert!(!o.events.collision);
            if o.violations.rule15 {
                events += 1;
                assert_eq!(o.raw_terms.crossing_ahead, -1.0);
                assert_eq!(o.cost, 1.0);
            } else {
                assert_eq!(o.raw_terms.crossing_ahead, 0.0);
            }
            if o.terminated || o.truncated {
                break;
            }
        }
        events
    };
    assert_eq!(
        run(&sc, index_of("hold")),
        1,
        "holding on crosses the bow once"
    );
    assert_eq!(
        run(&sc, index_of("starboard_large")),
        0,
        "turning away stays clear"
    );
    // A faster target that passes first: holding on crosses its track astern.
    let astern = scenario(vec![target([30.0, 60.0], WEST, 3.0, cv())], vec![]);
    let (env, _) = discrete(&astern);
    assert_eq!(
        env.world().unwrap().events().pairs()[0].encounter,
        Encounter::CrossingGiveWay
    );
    assert_eq!(
        run(&astern, index_of("hold")),
        0,
        "passing astern is no violation"
    );
}

/// Crossing stand-on: the target on the port bow, heading east, on a collision course.
fn stand_on_scene() -> Scenario {
    scenario(vec![target([-300.0, 300.0], EAST, 3.0, cv())], vec![])
}

#[test]
fn stand_on_holding_is_rewarded_until_rule_17_applies() {
    let sc = stand_on_scene();
    let (mut env, mut obs) = discrete(&sc);
    assert_eq!(
        env.world().unwrap().events().pairs()[0].encounter,
        Encounter::CrossingStandOn
    );
    let mut after_rule17 = false;
    for _ in 0..60 {
        let tcpa = env.world().unwrap().events().pairs()[0].tcpa;
        let o = env.step(Action::Discrete(0), &mut obs).unwrap();
        assert!(!o.violations.rule17);
        if tcpa > 61.0 {
            assert!(
                (o.raw_terms.stand_on - 1.0).abs() < 1e-9,
                "tcpa {tcpa}: {:?}",
                o.raw_terms
            );
        } else if tcpa <= 60.0 {
            after_rule17 = true;
            assert_eq!(o.raw_terms.stand_on, 0.0, "Rule 17 applies at tcpa {tcpa}");
        }
    }
    assert!(after_rule17);
    // Turning away early breaks Rule 17 and earns less than holding.
    let (mut env, mut obs) = discrete(&sc);
    let outcomes: Vec<StepOutcome> = (0..8)
        .map(|_| {
            env.step(Action::Discrete(index_of("starboard_large")), &mut obs)
                .unwrap()
        })
        .collect();
    assert!(
        outcomes
            .iter()
            .any(|o| o.violations.rule17 && o.cost == 1.0)
    );
    assert!(outcomes.iter().any(|o| o.raw_terms.stand_on < 0.0));
    // No stand-on term without a stand-on role.
    let (mut env, mut obs) = discrete(&give_way_scene());
    let o = env.step(Action::Discrete(0), &mut obs).unwrap();
    assert_eq!(o.raw_terms.stand_on, 0.0);
}

/// A filter that executes half the command, to see the seam and the shield term work.
struct Halve;
impl VelocityFilter for Halve {
    fn filter(&mut self, input: &FilterInput<'_>) -> Result<FilterReport, SimError> {
        let executed = input.commanded * 0.5;
        Ok(FilterReport {
            intervened: true,
            commanded: input.commanded,
            executed,
            correction: (executed - input.commanded).norm(),
            infeasible: false,
            rules_relaxed: false,
            stand_on_held: false,
            min_ttc_before: min_ttc_unshielded(input.commanded, input)?,
            min_ttc_after: min_ttc_unshielded(executed, input)?,
            cones: input.contacts.len() + input.statics.len(),
            rules: 0,
        })
    }
}

#[test]
fn shield_term_follows_the_filter_correction() {
    let sc = head_on_scene();
    let (mut env, mut obs) = continuous(&sc);
    let o = env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
    assert!(!o.filter.intervened && o.filter.correction == 0.0);
    assert_eq!(o.raw_terms.shield, 0.0);
    assert_eq!(o.filter.executed, o.filter.commanded);
    // Head-on at about 5.85 m/s closing from 600 m with 4.3 m of radius: TTC about 102 s.
    assert!(
        o.filter.min_ttc_before > 95.0 && o.filter.min_ttc_before < 105.0,
        "{:?}",
        o.filter
    );
    let (mut env, mut obs) = make(&sc, EnvConfig::default(), Halve);
    let commanded = env
        .commanded_velocity(Action::Continuous([0.0, 0.0]))
        .unwrap();
    let o = env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
    assert!(o.filter.intervened && o.filter.cones == 1);
    assert!((o.raw_terms.shield + 0.5 * commanded.norm() / 5.0).abs() < 1e-12);
    // The world ran the executed velocity: own ship slowed.
    assert!(env.world().unwrap().own().state.speed < 2.5);
}

#[test]
fn smoothness_penalises_changing_the_command() {
    let sc = scenario(vec![], vec![]);
    let (mut env, mut obs) = discrete(&sc);
    for _ in 0..3 {
        let o = env.step(Action::Discrete(0), &mut obs).unwrap();
        assert!(o.raw_terms.smoothness > -1e-9, "{:?}", o.raw_terms);
    }
    let mut worst: f64 = 0.0;
    for k in 0..6 {
        let a = if k % 2 == 0 {
            "port_large"
        } else {
            "starboard_large"
        };
        let o = env.step(Action::Discrete(index_of(a)), &mut obs).unwrap();
        worst = worst.min(o.raw_terms.smoothness);
    }
    assert!(worst < -0.05, "{worst}");
}

#[test]
fn reward_is_the_weighted_sum_of_the_terms() {
    let (mut env, mut obs) = continuous(&give_way_scene());
    let w = env.config().rewards;
    let o = env.step(Action::Continuous([0.5, -1.0]), &mut obs).unwrap();
    let expect = o.raw_terms.weighted(&w);
    assert_eq!(o.terms, expect);
    assert!((o.reward - expect.total()).abs() < 1e-12);
    assert_eq!(RewardTerms::NAMES.len(), RewardTerms::COUNT);
}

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
