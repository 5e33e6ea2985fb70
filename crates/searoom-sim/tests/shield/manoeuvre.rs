//! The COLREG manoeuvre setting.

use super::*;

#[test]
fn the_manoeuvre_setting_commits_to_a_large_starboard_alteration() {
    // A crossing from starboard 300 m off: the plain cones ask for a few degrees, the
    // manoeuvre setting for the VCS's starboard edge first and 30 degrees once reachable.
    let (own, vcs) = own_usv();
    let target = contact(300.0, 300.0, -3.0, 0.0, 2.2);
    let roles = [Some(Encounter::CrossingGiveWay)];
    let command = own.velocity_over_ground;
    let turn = |u: Vec2| -(u.y.atan2(u.x) - FRAC_PI_2).to_degrees();
    let mut plain = Shield::new(ShieldConfig::default()).unwrap();
    let r = plain
        .filter(command, &own, &vcs, &[target], &[], &roles)
        .unwrap();
    assert!(turn(r.executed) < 10.0, "{r:?}");
    let mut shield = Shield::new(manoeuvre_config()).unwrap();
    let r = shield
        .filter(command, &own, &vcs, &[target], &[], &roles)
        .unwrap();
    assert!(!r.rules_relaxed && !r.infeasible, "{r:?}");
    let (edge, half) = (vcs.heading() - vcs.half_width(), vcs.half_width());
    assert!(half < 30f64.to_radians(), "the edge is the nearer");
    let executed = r.executed.y.atan2(r.executed.x);
    assert!((executed - edge).abs() < 1e-3, "{} vs {}", executed, edge);
    // Once own ship has turned 40 degrees, it may not come back inside 30.
    let heading = FRAC_PI_2 - 40f64.to_radians();
    let state = VesselState::new(v(0.0, 0.0), heading, 3.0);
    let turned = OwnKinematics {
        velocity_over_ground: state.velocity_over_ground(Vec2::zeros()),
        ..own
    };
    let vcs2 = vcs_of(&state);
    let r = shield
        .filter(command, &turned, &vcs2, &[target], &[], &roles)
        .unwrap();
    assert!(
        turn(r.executed) >= 30.0 - 1e-6,
        "{}: {r:?}",
        turn(r.executed)
    );
    // The passing distance: the executed velocity keeps the centres 60 m apart or more.
    let w = r.executed - target.velocity;
    let p = target.position - turned.position;
    let tcpa = (p.dot(&w) / w.norm_squared()).max(0.0);
    assert!((p - w * tcpa).norm() >= 60.0, "{r:?}");
}

/// Own ship north at 3 m/s from the origin and a ship from port heading east at 3 m/s, both
/// reaching (0, 240) at t = 80 s: own kinematics, VCS and the contact at time `t`.
fn crossing_from_port_at(t: f64) -> (OwnKinematics, Vcs, ContactDisc) {
    let (own, _) = own_usv();
    let state = VesselState::new(v(0.0, 3.0 * t), FRAC_PI_2, 3.0);
    let here = OwnKinematics {
        position: state.position,
        velocity_over_ground: state.velocity_over_ground(Vec2::zeros()),
        ..own
    };
    (
        here,
        vcs_of(&state),
        contact(-240.0 + 3.0 * t, 240.0, 3.0, 0.0, 2.2),
    )
}

#[test]
fn the_manoeuvre_setting_holds_stand_on_until_the_rule17_point() {
    // A ship from port reaching (0, 240) with own ship at t = 80 s: the plain hold ends at
    // tcpa 60 s, the manoeuvre setting's at 40 s (half the tcpa when the role began).
    let roles = [Some(Encounter::CrossingStandOn)];
    let mut plain = Shield::new(ShieldConfig::default()).unwrap();
    let mut shield = Shield::new(manoeuvre_config()).unwrap();
    for k in 0..=35 {
        let t = k as f64;
        let (here, vcs, target) = crossing_from_port_at(t);
        let command = v(-2.0, 2.0); // a goal to port
        let a = plain
            .filter(command, &here, &vcs, &[target], &[], &roles)
            .unwrap();
        let b = shield
            .filter(command, &here, &vcs, &[target], &[], &roles)
            .unwrap();
        let tcpa = 80.0 - t;
        if tcpa > 60.0 {
            assert!(a.stand_on_held && b.stand_on_held, "t = {t}");
        } else if tcpa > 40.0 {
            assert!(!a.stand_on_held && b.stand_on_held, "t = {t}: {a:?} {b:?}");
        }
    }
}

#[test]
fn a_stand_on_ship_keeps_its_course_against_the_command_to_the_pass() {
    // The crossing of the test above, with a goal 45 degrees to starboard. Past the plain
    // hold (tcpa 60 s) the plain shield follows the command; the manoeuvre setting keeps
    // aiming at the course and speed it had when standing on began, through its hold and
    // after the Rule 17 point (tcpa 40 s), deviating only as far as the cone needs, and
    // reports the command it was given.
    let roles = [Some(Encounter::CrossingStandOn)];
    let mut plain = Shield::new(ShieldConfig::default()).unwrap();
    let mut shield = Shield::new(manoeuvre_config()).unwrap();
    let off_north = |u: Vec2| (u.y.atan2(u.x) - FRAC_PI_2).abs().to_degrees();
    let command = v(2.0, 2.0);
    let (mut kept, mut followed) = (0, 0);
    for k in 0..=50 {
        let t = k as f64;
        let (here, vcs, target) = crossing_from_port_at(t);
        let a = plain
            .filter(command, &here, &vcs, &[target], &[], &roles)
            .unwrap();
        let b = shield
            .filter(command, &here, &vcs, &[target], &[], &roles)
            .unwrap();
        assert!(!b.infeasible, "t = {t}: {b:?}");
        assert_eq!(b.commanded, command);
        assert_eq!(b.intervened, b.executed != command);
        assert!((b.correction - (b.executed - command).norm()).abs() < 1e-12);
        // Never farther from the course than the plain shield, which turns for the goal.
        assert!(
            off_north(b.executed) <= off_north(a.executed) + 1e-9,
            "t = {t}"
        );
        let tcpa = 80.0 - t;
        if tcpa < 60.0 && tcpa > 42.0 {
            // Between the plain hold's end and (a step short of) the Rule 17 point.
            followed += usize::from(off_north(a.executed) > 5.0);
            kept += usize::from(off_north(b.executed) < 1.0);
        }
    }
    assert!(
        followed == 17 && kept == 17,
        "followed {followed}, kept {kept}"
    );
}

#[test]
fn a_stand_on_ship_that_also_gives_way_follows_its_give_way_rules() {
    // A second contact from starboard that own ship must give way to: keeping the course
    // gives way to the starboard alteration.
    let (own, vcs) = own_usv();
    let stand_on = contact(-240.0, 240.0, 3.0, 0.0, 2.2);
    let give_way = contact(300.0, 300.0, -3.0, 0.0, 2.2);
    let roles = [
        Some(Encounter::CrossingStandOn),
        Some(Encounter::CrossingGiveWay),
    ];
    let mut shield = Shield::new(manoeuvre_config()).unwrap();
    let r = shield
        .filter(
            own.velocity_over_ground,
            &own,
            &vcs,
            &[stand_on, give_way],
            &[],
            &roles,
        )
        .unwrap();
    let turn = -(r.executed.y.atan2(r.executed.x) - FRAC_PI_2).to_degrees();
    assert!(turn > 5.0, "{turn}: {r:?}");
}

#[test]
fn the_manoeuvre_setting_follows_contacts_beyond_the_cones_range() {
    // A 150 m ship crossing from starboard 4.2 km off (beyond the 3 km range of the cones):
    // for such a pair the passing distance is about 450 m and the horizon some 1,500 s, so
    // the encounter has begun and own ship alters now, although no cone is built for it.
    let (own, vcs) = own_usv();
    let ship = contact(
        3000.0,
        3000.0,
        -3.0,
        0.0,
        VesselPreset::large_ship().collision_radius(),
    );
    let roles = [Some(Encounter::CrossingGiveWay)];
    let command = own.velocity_over_ground;
    let turn = |u: Vec2| -(u.y.atan2(u.x) - FRAC_PI_2).to_degrees();
    let mut plain = Shield::new(ShieldConfig::default()).unwrap();
    let r = plain
        .filter(command, &own, &vcs, &[ship], &[], &roles)
        .unwrap();
    assert!(r.cones == 0 && !r.intervened, "{r:?}");
    let mut shield = Shield::new(manoeuvre_config()).unwrap();
    let r = shield
        .filter(command, &own, &vcs, &[ship], &[], &roles)
        .unwrap();
    assert_eq!(r.cones, 0, "{r:?}");
    assert!(!r.rules_relaxed && turn(r.executed) > 5.0, "{r:?}");
}

#[test]
fn the_manoeuvre_setting_is_validated() {
    let bad = |m: ManoeuvreConfig| {
        ShieldConfig {
            colreg_manoeuvre: Some(m),
            ..ShieldConfig::default()
        }
        .validate()
        .unwrap_err()
        .to_string()
    };
    let d = ManoeuvreConfig::default();
    assert!(
        bad(ManoeuvreConfig {
            pass_margin: 0.5,
            ..d
        })
        .contains("pass_margin")
    );
    assert!(
        bad(ManoeuvreConfig {
            alteration_deg: 120.0,
            ..d
        })
        .contains("alteration_deg")
    );
    assert!(
        bad(ManoeuvreConfig {
            early_fraction: 1.0,
            ..d
        })
        .contains("early_fraction")
    );
    assert!(
        bad(ManoeuvreConfig {
            pass_time: f64::NAN,
            ..d
        })
        .contains("pass_time")
    );
    let parsed: ShieldConfig = serde_json::from_str(r#"{"colreg_manoeuvre": {}}"#).unwrap();
    assert_eq!(parsed.colreg_manoeuvre, Some(d));
}

#[test]
fn identified_contacts_keep_their_encounters_while_others_come_and_go() {
    // A ship from starboard (id 7) makes own ship the give-way ship; a far ship (id 3) then
    // joins the list ahead of it and later 7 leaves it.
    let (own, vcs) = own_usv();
    let give_way = contact(240.0, 240.0, -3.0, 0.0, 2.2);
    let far = contact(-2500.0, 2500.0, 0.0, -3.0, 2.2);
    let mut shield = Shield::new(manoeuvre_config()).unwrap();
    let north = v(0.0, 3.0);
    shield
        .filter_identified(&[7], north, &own, &vcs, &[give_way], &[], &[])
        .unwrap();
    let held: Vec<_> = shield.identified_encounters().collect();
    assert_eq!(held, vec![(7, Encounter::CrossingGiveWay)]);
    let both = shield
        .filter_identified(&[3, 7], north, &own, &vcs, &[far, give_way], &[], &[])
        .unwrap();
    let held: Vec<_> = shield.identified_encounters().collect();
    assert_eq!(held, vec![(7, Encounter::CrossingGiveWay)]);
    // Still giving way: the heading rule keeps the command (north) out.
    assert!(both.intervened && both.executed.x > 0.0, "{both:?}");
    shield
        .filter_identified(&[3], north, &own, &vcs, &[far], &[], &[])
        .unwrap();
    assert_eq!(shield.identified_encounters().count(), 0);
    assert!(!shield.remembers_encounters());

    // The ids must match the contacts and ascend.
    for ids in [&[7, 3][..], &[3, 3], &[3]] {
        let e = shield
            .filter_identified(ids, north, &own, &vcs, &[far, give_way], &[], &[])
            .unwrap_err();
        assert!(e.to_string().contains("ids"), "{e}");
    }
}
