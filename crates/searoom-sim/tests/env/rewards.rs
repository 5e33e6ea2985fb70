//! Every reward term, the cost and the weighted sum.

use super::*;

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
            max_inflation: 0.0,
            rest_heading: None,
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
