//! Target behaviours: COLREG give-way, stand-on, head-on, routes, anchored, non-compliant.

use super::*;

#[test]
fn give_way_target_turns_early_to_starboard_and_passes_astern() {
    // Target from the west heading east: own ship (northbound) is on its starboard bow.
    let sc = scenario(vec![target([-300.0, 300.0], EAST, 3.0, colreg())], vec![]);
    let mut w = World::new(&sc, 1).unwrap();
    let (mut lo, mut hi, mut min_range) = (0.0f64, 0.0f64, f64::INFINITY);
    let mut crossing = None;
    let mut prev_x = -300.0;
    let mut step = 0;
    run(&mut w, 400, |w| {
        step += 1;
        let ev = w.events();
        assert!(!ev.collided());
        let t = &w.targets()[0];
        let off = wrap_pi(t.state.heading - EAST);
        (lo, hi) = (lo.min(off), hi.max(off));
        min_range = min_range.min(ev.pairs()[0].range);
        let x = t.state.position.x;
        if prev_x < 0.0 && x >= 0.0 {
            crossing = Some((t.state.position.y, w.own().state.position.y));
        }
        prev_x = x;
        if step == 1 {
            let e = w.traffic().agents()[0].encounters().collect::<Vec<_>>();
            assert_eq!(e.len(), 1);
            assert_eq!(e[0].1, Encounter::CrossingGiveWay);
            assert_eq!(ev.pairs()[0].encounter, Encounter::CrossingStandOn);
        }
        if step == 10 {
            assert!(off < -deg(15.0), "early: {} deg by 10 s", off.to_degrees());
        }
    });
    assert!(lo < -deg(30.0), "clear starboard turn: {}", lo.to_degrees());
    assert!(hi < deg(0.5), "never to port: {}", hi.to_degrees());
    let (ty, oy) = crossing.expect("the target crosses own ship's track");
    assert!(ty < oy - 50.0, "astern of own ship: {ty} vs {oy}");
    assert!(
        min_range > 2.0 * usv_radius() + 50.0,
        "min range {min_range}"
    );
    let end = wrap_pi(w.targets()[0].state.heading - EAST);
    assert!(
        end.abs() < deg(2.0),
        "resumed its course: {}",
        end.to_degrees()
    );
}

#[test]
fn stand_on_target_keeps_course_and_speed_until_rule_17() {
    // Target from the east heading west: own ship is on its port bow, so it stands on; own
    // ship (the give-way vessel) does not act.
    let sc = scenario(vec![target([300.0, 300.0], WEST, 3.0, colreg())], vec![]);
    let mut w = World::new(&sc, 1).unwrap();
    // The Rule 17 point: the give-way ship's tcpa at half its value at onset (the planner's
    // early fraction), or the configured trigger if that is sooner.
    let onset_tcpa = w.events().pairs()[0].tcpa;
    let trigger = w
        .config()
        .traffic
        .stand_on_act_tcpa
        .min(searoom_sim::ManoeuvreConfig::default().early_fraction * onset_tcpa);
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    let mut first_action = None;
    for k in 1..=300 {
        let tcpa_before = w.events().pairs()[0].tcpa;
        let ev = w.step(HOLD_NORTH);
        assert!(!ev.collided(), "step {k}");
        let t = &w.targets()[0];
        let off = wrap_pi(t.state.heading - WEST);
        // Standing on: course and speed kept within the Rule 17 hold's tolerances.
        let tol = searoom_sim::Rule17Config::default();
        if first_action.is_none() && tcpa_before > trigger + 1e-6 {
            assert!(
                off.abs() <= deg(tol.heading_tolerance_deg),
                "step {k}: course changed before Rule 17: {off} at tcpa {tcpa_before} vs {trigger}"
            );
            assert!((t.state.speed - 3.0).abs() <= tol.speed_tolerance + 1e-9);
            let e = w.traffic().agents()[0].encounters().collect::<Vec<_>>();
            assert_eq!(e[0].1, Encounter::CrossingStandOn);
        } else if first_action.is_none() && off.abs() > deg(tol.heading_tolerance_deg) {
            first_action = Some((k, tcpa_before));
        }
        (lo, hi) = (lo.min(off), hi.max(off));
    }
    let (_, tcpa) = first_action.expect("the stand-on ship acts");
    assert!(
        tcpa <= trigger && tcpa > trigger - 3.0,
        "acted at tcpa {tcpa}, the point at {trigger}"
    );
    // After the point it avoids by as much as the cones ask (the planner's Rule 17(b)), never
    // to port.
    assert!(lo < -deg(2.0), "acts to starboard: {}", lo.to_degrees());
    assert!(hi < deg(0.5), "never to port: {}", hi.to_degrees());
}

#[test]
fn head_on_compliant_pair_turns_to_starboard_and_passes_port_to_port() {
    for cone in [AvoidanceCone::Vo, AvoidanceCone::Ivo, AvoidanceCone::Hivo] {
        let b = Behaviour::Colreg {
            cone,
            horizon: None,
            waypoints: vec![],
        };
        // Far from own ship (beyond the awareness range): only the pair matters.
        let sc = scenario(
            vec![
                target([-3000.0, 0.0], NORTH, 3.0, b.clone()),
                target([-3000.0, 1000.0], SOUTH, 3.0, b),
            ],
            vec![],
        );
        let mut w = World::new(&sc, 1).unwrap();
        let (mut a_lo, mut b_lo, mut a_hi, mut b_hi) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let mut abeam = None;
        let mut min_range = f64::INFINITY;
        run(&mut w, 500, |w| {
            let ev = w.events();
            assert!(ev.traffic_collisions().is_empty(), "{cone:?}");
            let (a, b) = (&w.targets()[0].state, &w.targets()[1].state);
            let (oa, ob) = (wrap_pi(a.heading - NORTH), wrap_pi(b.heading - SOUTH));
            (a_lo, a_hi, b_lo, b_hi) = (a_lo.min(oa), a_hi.max(oa), b_lo.min(ob), b_hi.max(ob));
            min_range = min_range.min((a.position - b.position).norm());
            if abeam.is_none() && b.position.y <= a.position.y {
                abeam = Some(a.position.x - b.position.x);
            }
        });
        assert!(
            a_lo < -deg(10.0) && b_lo < -deg(10.0),
            "{cone:?}: both to starboard"
        );
        // Coming back to its course, an agile craft's autopilot overshoots by a degree or two.
        assert!(
            a_hi < deg(3.0) && b_hi < deg(3.0),
            "{cone:?}: neither to port: {} {}",
            a_hi.to_degrees(),
            b_hi.to_degrees()
        );
        let sep = abeam.expect("they pass");
        assert!(
            sep > 0.0,
            "{cone:?}: port to port (northbound to the east): {sep}"
        );
        assert!(
            min_range > 2.0 * usv_radius() + 20.0,
            "{cone:?}: {min_range}"
        );
    }
}

#[test]
fn los_follower_reaches_its_waypoints_in_order() {
    for current in [[0.0, 0.0], [0.3, -0.4]] {
        let sc = route_scenario(false, current);
        let mut w = World::new(&sc, 1).unwrap();
        let wps: Vec<Vec2> = w.traffic().route(0).to_vec();
        let mut best = [f64::INFINITY; 3];
        run(&mut w, 400, |w| {
            let p = w.targets()[0].state.position;
            let next = w.traffic().agents()[0].next_waypoint().unwrap_or(3);
            for (i, wp) in wps.iter().enumerate() {
                // Only count a waypoint while it is the one being steered for (or just passed).
                if i + 1 >= next {
                    best[i] = best[i].min((p - wp).norm());
                }
            }
        });
        for (i, d) in best.iter().enumerate() {
            assert!(
                *d < 8.5,
                "current {current:?}: waypoint {i} missed by {d} m"
            );
        }
        assert!(w.traffic().agents()[0].route_done());
    }
    // A cyclic route starts again.
    let mut w = World::new(&route_scenario(true, [0.0, 0.0]), 1).unwrap();
    let mut seq = vec![0];
    run(&mut w, 800, |w| {
        let n = w.traffic().agents()[0].next_waypoint().unwrap();
        if *seq.last().unwrap() != n {
            seq.push(n);
        }
    });
    assert!(seq.len() >= 5 && seq[..5] == [0, 1, 2, 0, 1], "{seq:?}");
}

#[test]
fn anchored_target_stays_put() {
    let mut sc = scenario(
        vec![target([-500.0, 500.0], EAST, 2.0, Behaviour::Anchored)],
        vec![],
    );
    sc.disturbances.current.velocity = [0.5, 0.2];
    let mut w = World::new(&sc, 1).unwrap();
    run(&mut w, 100, |w| {
        let t = &w.targets()[0];
        assert_eq!(t.state.position, Vec2::new(-500.0, 500.0));
        assert_eq!((t.state.speed, t.velocity), (0.0, Vec2::zeros()));
    });
    // Own ship drifts with the current.
    let want = Vec2::new(50.0, 320.0);
    assert!((w.own().state.position - want).norm() < 1e-8);
}

#[test]
fn wrong_way_target_turns_to_port() {
    let b = Behaviour::NonCompliant {
        mode: NonCompliance::WrongWay,
    };
    let sc = scenario(vec![target([-300.0, 300.0], EAST, 3.0, b)], vec![]);
    let mut w = World::new(&sc, 1).unwrap();
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for _ in 0..60 {
        if w.step(HOLD_NORTH).collided() {
            break;
        }
        let off = wrap_pi(w.targets()[0].state.heading - EAST);
        (lo, hi) = (lo.min(off), hi.max(off));
    }
    assert!(hi > deg(20.0), "turns to port: {}", hi.to_degrees());
    assert!(lo > -deg(0.5), "never to starboard: {}", lo.to_degrees());
}

#[test]
fn ignoring_target_holds_course_into_a_collision_named_by_id() {
    let b = Behaviour::NonCompliant {
        mode: NonCompliance::Ignore,
    };
    let mut t = target([-300.0, 300.0], EAST, 3.0, b);
    t.ship.id = Some(42);
    let sc = scenario(vec![t], vec![]);
    let mut w = World::new(&sc, 1).unwrap();
    let mut hit = None;
    for k in 1..=150 {
        let ev = w.step(HOLD_NORTH);
        if let Some(c) = ev.collisions().first() {
            hit = Some((k, c.other));
            break;
        }
        assert!(w.targets()[0].state.heading.abs() < 1e-12);
    }
    let (k, other) = hit.expect("they collide");
    assert_eq!(other, OtherBody::Target { index: 0, id: 42 });
    assert!((95..=100).contains(&k), "at step {k}");
}

#[test]
fn rogue_target_turns_towards_own_ship_at_its_moment_within_its_turn_limit() {
    // Westbound 400 m north-east of own ship, on a course that passes well clear: at 20 s it
    // turns onto a collision course with own ship, which holds north, and they collide.
    let sc = scenario(
        vec![target(
            [400.0, 500.0],
            WEST + deg(30.0),
            3.0,
            Behaviour::Rogue { turn_at: 20.0 },
        )],
        vec![],
    );
    let preset = VesselPreset::usv();
    let run_once = || {
        let mut w = World::new(&sc, 3).unwrap();
        let mut headings = Vec::new();
        let mut hit = None;
        for k in 1..=400 {
            let collided = w.step(HOLD_NORTH).collided();
            let t = &w.targets()[0];
            assert!(
                t.state.yaw_rate.abs() <= preset.yaw_rate_max * (1.0 + 1e-9),
                "within the rate-of-turn limit"
            );
            headings.push(t.state.heading);
            if collided {
                hit = Some(k);
                break;
            }
        }
        (headings, hit)
    };
    let (headings, hit) = run_once();
    // Course held to the moment (20 decisions: steps 1-20), then the turn.
    for h in &headings[..20] {
        assert!((h - (WEST + deg(30.0))).abs() < 1e-12);
    }
    assert!(
        (headings[20] - headings[19]).abs() > deg(1.0),
        "turns at once"
    );
    assert!(hit.is_some(), "a collision course with a ship holding hers");
    // Seeded moment and turn: the same run again, bit for bit.
    let (again, hit_again) = run_once();
    assert_eq!(hit, hit_again);
    assert!(
        headings
            .iter()
            .zip(&again)
            .all(|(a, b)| a.to_bits() == b.to_bits())
    );
    assert_eq!(
        w_kind(&sc),
        searoom_sim::ShipRole::Target(searoom_sim::BehaviourKind::Rogue)
    );
}

fn w_kind(sc: &searoom_sim::Scenario) -> searoom_sim::ShipRole {
    World::new(sc, 0).unwrap().targets()[0].role
}
