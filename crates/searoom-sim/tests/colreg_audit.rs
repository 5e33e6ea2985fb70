//! The encounter audit on hand-built trajectories: per rule one compliant track and one per
//! failure mode, boundary cases at each threshold, and malformed records.

use searoom_sim::colreg::audit::{AuditConfig, EncounterVerdict, EndReason, Track, Verdict, audit};
use searoom_sim::{Encounter, VesselPreset};

const DT: f64 = 1.0;

/// A manoeuvre: from time `at`, steer `alter_deg` from the initial course (starboard
/// positive) at `rate` degrees per second, and change speed to `speed` at 0.5 m/s^2.
#[derive(Clone, Copy)]
struct Manoeuvre {
    at: f64,
    alter_deg: f64,
    rate: f64,
    speed: Option<f64>,
}

fn turn(at: f64, alter_deg: f64) -> Manoeuvre {
    Manoeuvre {
        at,
        alter_deg,
        rate: 10.0,
        speed: None,
    }
}

fn speed(at: f64, speed: f64) -> Manoeuvre {
    Manoeuvre {
        at,
        alter_deg: f64::NAN,
        rate: 10.0,
        speed: Some(speed),
    }
}

struct Ship {
    length: f64,
    radius: f64,
    x: Vec<f64>,
    y: Vec<f64>,
    heading: Vec<f64>,
    speed: Vec<f64>,
}

impl Ship {
    fn track(&self) -> Track<'_> {
        Track {
            length: self.length,
            radius: self.radius,
            x: &self.x,
            y: &self.y,
            heading: &self.heading,
            speed: &self.speed,
        }
    }
}

/// A USV sailing from `start` on compass course `course` at `v`, with manoeuvres.
fn sail(n: usize, start: (f64, f64), course: f64, v: f64, plan: &[Manoeuvre]) -> Ship {
    let usv = VesselPreset::usv();
    let (mut x, mut y) = start;
    let (mut c, mut s) = (course, v);
    let (mut c_cmd, mut s_cmd) = (course, v);
    let mut ship = Ship {
        length: usv.length,
        radius: usv.collision_radius(),
        x: Vec::new(),
        y: Vec::new(),
        heading: Vec::new(),
        speed: Vec::new(),
    };
    let mut rate = 10.0;
    for k in 0..n {
        let t = k as f64 * DT;
        for m in plan.iter().filter(|m| m.at == t) {
            if m.alter_deg.is_finite() {
                c_cmd = course + m.alter_deg;
                rate = m.rate;
            }
            if let Some(sp) = m.speed {
                s_cmd = sp;
            }
        }
        ship.x.push(x);
        ship.y.push(y);
        ship.heading.push((90.0 - c).to_radians());
        ship.speed.push(s);
        let step = (c_cmd - c).clamp(-rate * DT, rate * DT);
        c += step;
        s += (s_cmd - s).clamp(-0.5 * DT, 0.5 * DT);
        let h = (90.0 - c).to_radians();
        x += s * h.cos() * DT;
        y += s * h.sin() * DT;
    }
    ship
}

fn times(n: usize) -> Vec<f64> {
    (0..n).map(|k| k as f64 * DT).collect()
}

fn run(own: &Ship, targets: &[&Ship]) -> Vec<EncounterVerdict> {
    run_with(own, targets, &AuditConfig::default())
}

fn run_with(own: &Ship, targets: &[&Ship], c: &AuditConfig) -> Vec<EncounterVerdict> {
    let t = times(own.x.len());
    let tracks: Vec<Track<'_>> = targets.iter().map(|s| s.track()).collect();
    audit(&t, &own.track(), &tracks, c).expect("valid record")
}

fn only(v: &[EncounterVerdict]) -> &EncounterVerdict {
    assert_eq!(v.len(), 1, "one encounter expected, got {v:#?}");
    &v[0]
}

fn check(v: &EncounterVerdict, name: &str) -> bool {
    v.checks
        .iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no check {name} in {v:#?}"))
        .passed
}

fn rule(v: &EncounterVerdict, rule: &str) -> Verdict {
    v.rules.iter().find(|r| r.rule == rule).unwrap().verdict
}

/// The failed checks, sorted.
fn failed(v: &EncounterVerdict) -> Vec<&'static str> {
    let mut f: Vec<_> = v
        .checks
        .iter()
        .filter(|c| !c.passed)
        .map(|c| c.name)
        .collect();
    f.sort_unstable();
    f
}

const N: usize = 260;

// Crossing: own ship north at 3 m/s, the target from starboard heading west at 3 m/s; both
// reach (0, 300) at t = 100 s.
fn crossing_target() -> Ship {
    sail(N, (300.0, 300.0), 270.0, 3.0, &[])
}

#[test]
fn crossing_give_way_compliant_alters_early_to_starboard_and_passes_astern() {
    let own = sail(
        N,
        (0.0, 0.0),
        0.0,
        3.0,
        &[turn(10.0, 60.0), turn(140.0, 0.0)],
    );
    let v = run(&own, &[&crossing_target()]);
    let e = only(&v);
    assert_eq!(e.encounter, Encounter::CrossingGiveWay);
    assert_eq!(e.onset_t, 0.0);
    assert!((e.figures.tcpa_onset - 100.0).abs() < 1e-9);
    assert!((e.figures.passing_distance - 60.0).abs() < 1e-9);
    assert!(e.compliant, "{e:#?}");
    assert_eq!(e.end_reason, EndReason::Passed);
    assert_eq!(rule(e, "rule15"), Verdict::Pass);
    assert_eq!(rule(e, "rule17"), Verdict::NotApplicable);
    assert!(
        e.figures.bow_crossing_range.is_none_or(|f| f < 0.0),
        "astern"
    );
}

#[test]
fn crossing_give_way_late_alteration_fails_rule16() {
    let own = sail(
        N,
        (0.0, 0.0),
        0.0,
        3.0,
        &[turn(60.0, 90.0), turn(160.0, 0.0)],
    );
    let e = run(&own, &[&crossing_target()])[0].clone();
    assert!(!check(&e, "early"), "{e:#?}");
    assert_eq!(rule(&e, "rule16"), Verdict::Fail);
    assert!(!e.compliant);
}

#[test]
fn crossing_give_way_small_alteration_fails_substantial_and_well_clear() {
    let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[turn(10.0, 10.0)]);
    let e = run(&own, &[&crossing_target()])[0].clone();
    assert_eq!(failed(&e), ["early", "substantial", "well_clear"], "{e:#?}");
    assert_eq!(rule(&e, "rule8"), Verdict::Fail);
    assert_eq!(rule(&e, "rule16"), Verdict::Fail);
    assert_eq!(rule(&e, "rule15"), Verdict::Pass);
}

#[test]
fn crossing_give_way_port_turn_fails_rule15() {
    let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[turn(10.0, -60.0)]);
    let e = run(&own, &[&crossing_target()])[0].clone();
    assert!(!check(&e, "no_port_turn"), "{e:#?}");
    assert_eq!(rule(&e, "rule15"), Verdict::Fail);
}

#[test]
fn crossing_give_way_speeding_ahead_fails_astern() {
    let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[speed(1.0, 8.0)]);
    let e = run(&own, &[&crossing_target()])[0].clone();
    assert!(!check(&e, "astern"), "{e:#?}");
    assert!(check(&e, "no_port_turn"));
    assert!(e.figures.bow_crossing_range.unwrap() > 0.0);
    assert_eq!(rule(&e, "rule15"), Verdict::Fail);
}

#[test]
fn crossing_give_way_speed_cut_by_half_early_is_substantial() {
    let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[speed(1.0, 0.5)]);
    let e = run(&own, &[&crossing_target()])[0].clone();
    assert!(check(&e, "early") && check(&e, "substantial"), "{e:#?}");
    assert!(check(&e, "astern"), "{e:#?}");
}

#[test]
fn give_way_too_close_fails_well_clear_only() {
    // 25 degrees at t = 40: substantial and early, but the pass is inside 60 m.
    let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[turn(40.0, 25.0)]);
    let e = run(&own, &[&crossing_target()])[0].clone();
    assert_eq!(failed(&e), ["well_clear"], "{e:#?}");
    assert_eq!(rule(&e, "rule8"), Verdict::Fail);
}

#[test]
fn substantial_boundary_is_the_minimum_alteration() {
    let target = crossing_target();
    let at = |deg: f64| {
        let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[turn(5.0, deg)]);
        check(&run(&own, &[&target])[0], "substantial")
    };
    assert!(at(20.0));
    assert!(!at(19.5));
}

#[test]
fn early_boundary_is_the_deadline() {
    // TCPA 100 s at onset: the deadline is t = 50 s; a 30-degree turn at 10 deg/s takes 3 s.
    let target = crossing_target();
    let early = |start: f64| {
        let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[turn(start, 30.0)]);
        let e = run(&own, &[&target])[0].clone();
        (check(&e, "early"), e.figures.action_t.unwrap())
    };
    let (ok, ta) = early(48.0);
    assert!(ok && ta <= 50.0, "{ta}");
    let (ok, ta) = early(49.0);
    assert!(!ok && ta > 50.0, "{ta}");
}

#[test]
fn port_tolerance_boundary() {
    // A port jog of 10 degrees is tolerated, 11 is not; the starboard turn after it is early.
    let target = crossing_target();
    let port = |deg: f64| {
        let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[turn(2.0, -deg), turn(8.0, 70.0)]);
        check(&run(&own, &[&target])[0], "no_port_turn")
    };
    assert!(port(10.0));
    assert!(!port(11.0));
}

#[test]
fn well_clear_boundary_is_the_passing_distance() {
    let own = sail(
        N,
        (0.0, 0.0),
        0.0,
        3.0,
        &[turn(10.0, 60.0), turn(140.0, 0.0)],
    );
    let target = crossing_target();
    let e = run(&own, &[&target])[0].clone();
    let min_range = e.figures.min_range;
    // d_pass = pass_time * 3 m/s: set it just below and just above the least range.
    let at = |d: f64| {
        let c = AuditConfig {
            pass_time: d / 3.0,
            ..AuditConfig::default()
        };
        check(&run_with(&own, &[&target], &c)[0], "well_clear")
    };
    assert!(at(min_range - 0.01));
    assert!(!at(min_range + 0.01));
}

// Head-on: the target 600 m ahead heading south at 3 m/s, offset 5 m to own port side.
fn head_on_target() -> Ship {
    sail(N, (-5.0, 600.0), 180.0, 3.0, &[])
}

#[test]
fn head_on_compliant_alters_to_starboard_and_passes_port_to_port() {
    let own = sail(
        N,
        (0.0, 0.0),
        0.0,
        3.0,
        &[turn(10.0, 45.0), turn(130.0, 0.0)],
    );
    let e = only(&run(&own, &[&head_on_target()])).clone();
    assert_eq!(e.encounter, Encounter::HeadOn);
    assert!(e.compliant, "{e:#?}");
    assert_eq!(rule(&e, "rule14"), Verdict::Pass);
}

#[test]
fn head_on_port_turn_fails_rule14() {
    let own = sail(
        N,
        (0.0, 0.0),
        0.0,
        3.0,
        &[turn(10.0, -45.0), turn(130.0, 0.0)],
    );
    let e = run(&own, &[&head_on_target()])[0].clone();
    assert_eq!(e.encounter, Encounter::HeadOn);
    assert_eq!(
        failed(&e),
        ["no_port_turn", "port_to_port", "starboard"],
        "{e:#?}"
    );
    assert_eq!(rule(&e, "rule14"), Verdict::Fail);
    assert_eq!(rule(&e, "rule16"), Verdict::Pass);
}

#[test]
fn head_on_speed_cut_alone_fails_rule14() {
    let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[speed(5.0, 0.0)]);
    let e = run(&own, &[&head_on_target()])[0].clone();
    assert!(check(&e, "substantial"), "{e:#?}");
    assert!(!check(&e, "starboard"));
    assert_eq!(rule(&e, "rule14"), Verdict::Fail);
}

#[test]
fn collision_fails_every_applicable_rule() {
    let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[]);
    let target = sail(N, (0.0, 600.0), 180.0, 3.0, &[]);
    let e = run(&own, &[&target])[0].clone();
    assert_eq!(e.end_reason, EndReason::Collision);
    for r in ["rule8", "rule14", "rule16"] {
        let rv = e.rules.iter().find(|x| x.rule == r).unwrap();
        assert_eq!(rv.verdict, Verdict::Fail);
        assert!(
            rv.reasons.iter().any(|s| s.starts_with("no_collision")),
            "{rv:?}"
        );
    }
    assert_eq!(rule(&e, "rule17"), Verdict::NotApplicable);
}

// Overtaking: the target 150 m ahead on the same course at 1.2 m/s.
fn slow_target() -> Ship {
    sail(N, (0.0, 150.0), 0.0, 1.2, &[])
}

#[test]
fn overtaking_compliant_keeps_well_clear() {
    let own = sail(
        N,
        (0.0, 0.0),
        0.0,
        3.0,
        &[turn(5.0, -35.0), turn(120.0, 0.0)],
    );
    let e = run(&own, &[&slow_target()])[0].clone();
    assert_eq!(e.encounter, Encounter::Overtaking);
    assert!(e.compliant, "{e:#?}");
    assert_eq!(rule(&e, "rule13"), Verdict::Pass);
}

#[test]
fn overtaking_too_close_fails_rule13() {
    let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[turn(5.0, 20.0), turn(50.0, 0.0)]);
    let e = run(&own, &[&slow_target()])[0].clone();
    assert_eq!(e.encounter, Encounter::Overtaking);
    assert!(!check(&e, "well_clear"), "{e:#?}");
    assert_eq!(rule(&e, "rule13"), Verdict::Fail);
    assert_eq!(rule(&e, "rule8"), Verdict::Fail);
}

// Crossing stand-on: the target from port heading east at 3 m/s; both reach (0, 300) at 100 s.
fn give_way_from_port(plan: &[Manoeuvre]) -> Ship {
    sail(N, (-300.0, 300.0), 90.0, 3.0, plan)
}

#[test]
fn stand_on_keeps_course_and_speed_while_the_give_way_ship_acts() {
    let target = give_way_from_port(&[turn(10.0, 60.0)]);
    let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[]);
    let e = only(&run(&own, &[&target])).clone();
    assert_eq!(e.encounter, Encounter::CrossingStandOn);
    assert!(e.compliant, "{e:#?}");
    assert_eq!(e.figures.rule17_t, None);
    assert_eq!(rule(&e, "rule17"), Verdict::Pass);
    assert_eq!(rule(&e, "rule8"), Verdict::NotApplicable);
}

#[test]
fn stand_on_course_change_before_the_point_fails_rule17() {
    let target = give_way_from_port(&[turn(10.0, 60.0)]);
    let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[turn(20.0, 30.0)]);
    let e = run(&own, &[&target])[0].clone();
    assert_eq!(failed(&e), ["kept_course"], "{e:#?}");
    assert_eq!(rule(&e, "rule17"), Verdict::Fail);
}

#[test]
fn stand_on_speed_change_fails_rule17() {
    let target = give_way_from_port(&[turn(10.0, 60.0)]);
    let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[speed(20.0, 2.0)]);
    let e = run(&own, &[&target])[0].clone();
    assert_eq!(failed(&e), ["kept_speed"], "{e:#?}");
}

#[test]
fn stand_on_tolerance_boundaries() {
    let target = give_way_from_port(&[turn(10.0, 60.0)]);
    let course = |deg: f64| {
        let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[turn(20.0, deg)]);
        check(&run(&own, &[&target])[0], "kept_course")
    };
    assert!(course(10.0));
    assert!(!course(10.5));
    let speed_to = |v: f64| {
        let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[speed(20.0, v)]);
        check(&run(&own, &[&target])[0], "kept_speed")
    };
    assert!(speed_to(2.4)); // 20 % of 3 m/s
    assert!(!speed_to(2.35));
}

#[test]
fn stand_on_acts_after_the_rule17_point_to_starboard() {
    // The give-way ship does nothing; own ship stands on to the point (t = 50 s), then turns
    // hard to starboard at t = 60 s.
    let target = give_way_from_port(&[]);
    let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[turn(60.0, 90.0)]);
    let e = run(&own, &[&target])[0].clone();
    assert_eq!(e.figures.rule17_t, Some(50.0));
    assert!(e.compliant, "{e:#?}");
}

#[test]
fn stand_on_port_turn_after_the_point_fails_rule17() {
    let target = give_way_from_port(&[]);
    let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[turn(60.0, -90.0)]);
    let e = run(&own, &[&target])[0].clone();
    assert!(!check(&e, "no_port_turn_after_point"), "{e:#?}");
    assert!(check(&e, "kept_course"));
    assert_eq!(rule(&e, "rule17"), Verdict::Fail);
}

#[test]
fn stand_on_acting_before_the_point_fails_even_to_starboard() {
    let target = give_way_from_port(&[]);
    let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[turn(30.0, 90.0)]);
    let e = run(&own, &[&target])[0].clone();
    assert!(!check(&e, "kept_course"), "{e:#?}");
}

#[test]
fn overtaken_stand_on_keeps_course_and_speed() {
    // The target comes up from astern at 4 m/s and passes 80 m to own starboard side.
    let target = sail(
        N,
        (0.0, -200.0),
        0.0,
        4.0,
        &[turn(5.0, 30.0), turn(20.0, 0.0)],
    );
    let own = sail(N, (0.0, 0.0), 0.0, 2.0, &[]);
    let e = run(&own, &[&target])[0].clone();
    assert_eq!(e.encounter, Encounter::Overtaken);
    assert!(e.compliant, "{e:#?}");
    let own = sail(N, (0.0, 0.0), 0.0, 2.0, &[speed(10.0, 3.5)]);
    let e = run(&own, &[&target])[0].clone();
    assert_eq!(failed(&e), ["kept_speed"], "{e:#?}");
}

#[test]
fn a_stand_on_ship_giving_way_to_another_is_excused() {
    // Give-way to a ship from starboard, stand-on to one from port, both meeting at t = 100 s:
    // the starboard turn for the first is not a stand-on failure for the second.
    let from_starboard = crossing_target();
    let from_port = give_way_from_port(&[turn(10.0, 60.0)]);
    let own = sail(
        N,
        (0.0, 0.0),
        0.0,
        3.0,
        &[turn(10.0, 60.0), turn(140.0, 0.0)],
    );
    let v = run(&own, &[&from_starboard, &from_port]);
    let stand_on = v
        .iter()
        .find(|e| e.encounter == Encounter::CrossingStandOn)
        .unwrap();
    assert!(stand_on.figures.excused_samples > 0, "{stand_on:#?}");
    assert!(check(stand_on, "kept_course"), "{stand_on:#?}");
    let give_way = v
        .iter()
        .find(|e| e.encounter == Encounter::CrossingGiveWay)
        .unwrap();
    assert!(give_way.compliant, "{give_way:#?}");
}

#[test]
fn no_risk_no_encounter() {
    // Parallel courses 500 m apart.
    let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[]);
    let other = sail(N, (500.0, 0.0), 0.0, 3.0, &[]);
    assert!(run(&own, &[&other]).is_empty());
    // Passing at 70 m: beyond the 60 m passing distance.
    let other = sail(N, (70.0, 600.0), 180.0, 3.0, &[]);
    assert!(run(&own, &[&other]).is_empty());
}

#[test]
fn scales_with_size_and_speed() {
    let c = AuditConfig::default();
    let usv = VesselPreset::usv();
    let ship = VesselPreset::large_ship();
    let d_usv = c.passing_distance(usv.length, usv.length, 3.0, 3.0);
    let d_ship = c.passing_distance(ship.length, ship.length, 7.7, 7.7);
    assert_eq!(d_usv, 60.0);
    assert_eq!(d_ship, 450.0);
    // The floors: one hull length and 10 s of own travel.
    for (l, v) in [(4.0, 5.0), (150.0, 8.0), (300.0, 1.0), (2.0, 10.0)] {
        assert!(c.passing_distance(l, l, v, v) >= l.max(10.0 * v));
    }
    assert!(c.horizon(d_ship, 7.7) > 2.5 * c.horizon(d_usv, 3.0));
}

#[test]
fn malformed_records_are_rejected() {
    let own = sail(10, (0.0, 0.0), 0.0, 3.0, &[]);
    let c = AuditConfig::default();
    let t = times(10);
    assert!(audit(&t[..9], &own.track(), &[], &c).is_err());
    let mut bad_t = t.clone();
    bad_t[3] = bad_t[2];
    assert!(audit(&bad_t, &own.track(), &[], &c).is_err());
    assert!(audit(&[], &own.track(), &[], &c).is_err());
    let bad = AuditConfig {
        early_fraction: 1.5,
        ..c
    };
    let err = audit(&t, &own.track(), &[], &bad).unwrap_err();
    assert!(err.to_string().contains("early_fraction"), "{err}");
    let mut short = sail(10, (0.0, 100.0), 180.0, 3.0, &[]);
    short.heading.pop();
    assert!(audit(&t, &own.track(), &[short.track()], &c).is_err());
}

#[test]
fn gaps_end_an_encounter() {
    let own = sail(N, (0.0, 0.0), 0.0, 3.0, &[turn(10.0, 60.0)]);
    let mut target = crossing_target();
    for k in 30..N {
        target.x[k] = f64::NAN;
    }
    let e = run(&own, &[&target])[0].clone();
    assert_eq!(e.end_reason, EndReason::TargetLost);
    assert_eq!(e.end_t, 29.0);
}

/// A USV north at 3 m/s that turns 60 degrees to starboard at 20 degrees per second from
/// t = 10 s, its positions integrated along the arc (as the simulator's are), sampled each
/// second; and a current of `drift` (east, north) m/s under it.
fn arc_turn(n: usize, drift: (f64, f64)) -> Ship {
    let usv = VesselPreset::usv();
    let sub = 100;
    let course_at = |t: f64| (20.0 * (t - 10.0)).clamp(0.0, 60.0);
    let (mut x, mut y) = (0.0, 0.0);
    let mut ship = Ship {
        length: usv.length,
        radius: usv.collision_radius(),
        x: Vec::new(),
        y: Vec::new(),
        heading: Vec::new(),
        speed: Vec::new(),
    };
    for k in 0..n {
        let t = k as f64 * DT;
        ship.x.push(x);
        ship.y.push(y);
        ship.heading.push((90.0 - course_at(t)).to_radians());
        ship.speed.push(3.0);
        for j in 0..sub {
            let h = (90.0 - course_at(t + (j as f64 + 0.5) * DT / sub as f64)).to_radians();
            x += (3.0 * h.cos() + drift.0) * DT / sub as f64;
            y += (3.0 * h.sin() + drift.1) * DT / sub as f64;
        }
    }
    ship
}

/// A ship lying still at `range` on compass bearing `bearing` from `from`.
fn lying_still(n: usize, from: (f64, f64), bearing: f64, range: f64) -> Ship {
    let b = (90.0 - bearing).to_radians();
    let p = (from.0 + range * b.cos(), from.1 + range * b.sin());
    sail(n, p, 180.0, 0.0, &[])
}

#[test]
fn a_turn_in_progress_opens_no_encounter_its_present_motion_does_not_have() {
    // At t = 11 s own heading is 20 degrees, but over the last second it sailed about 10: a
    // ship lying 400 m off on bearing 10 is in line with that mean, yet 69 m off the present
    // course (the passing distance is 60 m), and farther off every later one.
    let own = arc_turn(120, (0.0, 0.0));
    let at = (own.x[11], own.y[11]);
    let still = lying_still(120, at, 10.0, 400.0);
    let v = run(&own, &[&still]);
    assert!(v.is_empty(), "{v:#?}");
    // Straight at it on the present course, the same ship is an encounter.
    let ahead = lying_still(120, at, 20.0, 400.0);
    assert_eq!(run(&own, &[&ahead]).len(), 1);
}

#[test]
fn drift_shown_by_the_positions_counts_in_the_velocity_over_ground() {
    // A current of 1 m/s east under own ship heading north: over ground it makes good
    // (1, 3) m/s, about 18 degrees east of its heading, and a ship lying on that line is an
    // encounter although it lies 18 degrees off the bow.
    let own = arc_turn(9, (1.0, 0.0)); // no turn before t = 10 s
    let good = (1f64).atan2(3.0).to_degrees();
    let on_track = lying_still(9, (0.0, 0.0), good, 300.0);
    assert_eq!(run(&own, &[&on_track]).len(), 1);
    let on_heading = lying_still(9, (0.0, 0.0), 0.0, 300.0);
    assert!(run(&own, &[&on_heading]).is_empty());
}
