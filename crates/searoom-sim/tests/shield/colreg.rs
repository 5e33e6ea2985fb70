//! COLREG side rules, Rule 17, the report and allocation.

use super::*;

#[test]
fn head_on_with_colreg_turns_to_starboard() {
    let (own, vcs) = own_usv();
    // Fine on the starboard bow: the nearest way out of the cone alone is a port turn.
    let target = contact(8.0, 600.0, 0.0, -3.0, 10.0);
    let mut plain = Shield::new(config(ShieldMode::Hivo, Inflation::DSafe, false)).unwrap();
    let r = plain
        .filter(
            own.velocity_over_ground,
            &own,
            &vcs,
            &[target],
            &[],
            &[Some(Encounter::HeadOn)],
        )
        .unwrap();
    assert!(r.executed.x < 0.0 && r.rules == 0, "{r:?}");
    for mode in [ShieldMode::Vo, ShieldMode::Ivo, ShieldMode::Hivo] {
        for t in [target, contact(-8.0, 600.0, 0.0, -3.0, 10.0)] {
            let mut shield = Shield::new(config(mode, Inflation::DSafe, true)).unwrap();
            let r = shield
                .filter(
                    own.velocity_over_ground,
                    &own,
                    &vcs,
                    &[t],
                    &[],
                    &[Some(Encounter::HeadOn)],
                )
                .unwrap();
            assert!(r.intervened && !r.rules_relaxed && r.rules == 1, "{r:?}");
            assert!(r.executed.x > 0.0, "{mode:?} {t:?}: {r:?}");
        }
    }
}

#[test]
fn give_way_crossing_with_colreg_turns_to_starboard_and_passes_astern() {
    let (own, vcs) = own_usv();
    // From starboard, heading west, fine enough that the cone alone would cross ahead.
    let target = contact(300.0, 280.0, -3.0, 0.0, 10.0);
    let passes_astern = |u: Vec2| {
        let t = target.position.y / u.y;
        target.position.x - 3.0 * t < u.x * t
    };
    let mut plain = Shield::new(config(ShieldMode::Vo, Inflation::DSafe, false)).unwrap();
    let roles = [Some(Encounter::CrossingGiveWay)];
    let command = own.velocity_over_ground;
    let r = plain
        .filter(command, &own, &vcs, &[target], &[], &roles)
        .unwrap();
    assert!(
        !passes_astern(r.executed),
        "the cone alone crosses ahead: {r:?}"
    );
    for mode in [ShieldMode::Vo, ShieldMode::Hivo] {
        let mut shield = Shield::new(config(mode, Inflation::DSafe, true)).unwrap();
        let r = shield
            .filter(command, &own, &vcs, &[target], &[], &roles)
            .unwrap();
        assert!(!r.rules_relaxed && !r.infeasible, "{r:?}");
        assert!(det(command, r.executed) < 0.0, "starboard: {r:?}");
        assert!(passes_astern(r.executed), "{mode:?}: {r:?}");
    }
}

#[test]
fn stand_on_holds_course_until_rule_17_then_acts() {
    let threshold = ShieldConfig::default().rule17.tcpa;
    let run = stand_on_run(true);
    let first_free = run
        .iter()
        .position(|(_, r)| !r.stand_on_held)
        .expect("the hold ends");
    for (tcpa, r) in &run[..first_free] {
        assert!(*tcpa > threshold);
        // Course and speed kept: within the hold's tolerances of north at 3 m/s.
        let heading = r.executed.y.atan2(r.executed.x);
        assert!((heading - FRAC_PI_2).abs() < 1.5f64.to_radians(), "{r:?}");
        assert!((r.executed.norm() - 3.0).abs() < 0.15, "{r:?}");
    }
    let (tcpa_free, r_free) = run[first_free];
    // The give-way ship has not acted: the hold ends near the threshold (an immediate danger
    // may end it a few seconds early), and own ship then acts to avoid.
    assert!(
        tcpa_free <= threshold + 8.0 && tcpa_free > threshold - 2.0,
        "{tcpa_free}"
    );
    assert!(first_free > 60, "held for {first_free} steps");
    assert!(r_free.intervened);
    // Without COLREG the shield never holds: it acts at once.
    let plain = stand_on_run(false);
    assert!(plain.iter().all(|(_, r)| !r.stand_on_held));
}

#[test]
fn report_figures_on_hand_built_cases() {
    // Notes' vectors: own ship at the origin moving east at 2 m/s, combined radius 2.
    let own = OwnKinematics {
        position: v(0.0, 0.0),
        velocity_over_ground: v(2.0, 0.0),
        radius: 1.0,
    };
    let vcs = Vcs::new(v(0.0, 0.0), 0.0, PI, 0.0, 3.0).unwrap();
    let a = contact(10.0, 0.0, 0.0, 0.0, 1.0); // ttc 4
    let b = contact(10.0, 1.0, 0.0, 0.0, 1.0); // ttc 4.133975
    let far = contact(10_000.0, 0.0, -10.0, 0.0, 1.0); // out of range; ttc 999.8/1.2
    let buoy = StaticDisc {
        center: v(0.0, 10.0),
        radius: 1.0,
    };
    let mut shield = Shield::new(config(ShieldMode::Vo, Inflation::None, false)).unwrap();
    let r = shield
        .filter(v(2.0, 0.0), &own, &vcs, &[b, far], &[buoy], &[])
        .unwrap();
    assert!((r.min_ttc_before - 4.133975).abs() < 1e-6, "{r:?}");
    assert_eq!(r.cones, 2, "the far contact is out of range");
    assert!(r.intervened && !r.infeasible);
    assert!((r.correction - (r.executed - v(2.0, 0.0)).norm()).abs() < 1e-12);
    assert_eq!(r.min_ttc_after, f64::INFINITY, "{r:?}");
    let r = shield
        .filter(v(2.0, 0.0), &own, &vcs, &[a, b], &[], &[])
        .unwrap();
    assert!((r.min_ttc_before - 4.0).abs() < 1e-9);
    // Straight at the buoy: 8 m to go at 2 m/s.
    let r = shield
        .filter(v(0.0, 2.0), &own, &vcs, &[far], &[buoy], &[])
        .unwrap();
    assert!((r.min_ttc_before - 4.0).abs() < 1e-9, "{r:?}");
    // Only the far one, closing at 12 m/s from 9998 m.
    let r = shield
        .filter(v(2.0, 0.0), &own, &vcs, &[far], &[], &[])
        .unwrap();
    assert!((r.min_ttc_before - 9998.0 / 12.0).abs() < 1e-6 && !r.intervened);
    // Already overlapping: TTC 0.
    let touching = contact(1.5, 0.0, 0.0, 0.0, 1.0);
    let r = shield
        .filter(v(2.0, 0.0), &own, &vcs, &[touching], &[], &[])
        .unwrap();
    assert_eq!(r.min_ttc_before, 0.0);
    assert!(
        (r.executed - r.commanded).norm() > 0.0 && r.executed.x <= 1e-9,
        "{r:?}"
    );
    // Bad input is refused.
    assert!(
        shield
            .filter(v(f64::NAN, 0.0), &own, &vcs, &[a], &[], &[])
            .is_err()
    );
    assert!(
        shield
            .filter(v(1.0, 0.0), &own, &vcs, &[a], &[], &[None, None])
            .is_err()
    );
}

#[test]
fn allocation_free_after_warm_up() {
    let (own, vcs) = own_usv();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let mut shield = Shield::with_capacity(ShieldConfig::default(), 8).unwrap();
    let scenes: Vec<_> = (0..200).map(|_| random_scene(&mut rng)).collect();
    let roles = [Some(Encounter::HeadOn); 8];
    let run = |shield: &mut Shield| {
        for (contacts, statics) in &scenes {
            let n = contacts.len();
            shield
                .filter(
                    own.velocity_over_ground,
                    &own,
                    &vcs,
                    contacts,
                    statics,
                    &roles[..n],
                )
                .unwrap();
        }
    };
    run(&mut shield);
    let cap = shield.capacity();
    for _ in 0..3 {
        run(&mut shield);
        assert_eq!(shield.capacity(), cap);
    }
}
