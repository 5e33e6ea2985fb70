//! Closed loops over seeded encounters, currents and bad inputs.

use super::*;

#[test]
fn closed_loop_shielded_never_collides_unshielded_does() {
    let n = 200;
    let off = closed_loop(ShieldMode::Off, Inflation::DSafe, n);
    let vo = closed_loop(ShieldMode::Vo, Inflation::DSafe, n);
    // For comparison only: HIVO (safe only against reciprocating ships) and the other
    // inflation rules (the bare hulls leave no margin for the turning transient).
    let hivo = closed_loop(ShieldMode::Hivo, Inflation::DSafe, n);
    let vo_none = closed_loop(ShieldMode::Vo, Inflation::None, n);
    let vo_adaptive = closed_loop(ShieldMode::Vo, Inflation::Adaptive, n);
    for (name, t) in [
        ("off", &off),
        ("vo, d_safe", &vo),
        ("hivo, d_safe", &hivo),
        ("vo, none", &vo_none),
        ("vo, adaptive", &vo_adaptive),
    ] {
        println!(
            "{name:>12}: {} episodes, collisions {} ({:.1} %), without an infeasible step {}, \
             episodes with an infeasible step {}, interventions {:.1} % of {} steps, \
             rules relaxed {}; per kind (head-on, crossing from starboard, from port, \
             overtaking) [collisions, infeasible episodes, relaxed steps] {:?}",
            n,
            t.collisions,
            100.0 * t.collisions as f64 / n as f64,
            t.collisions_without_infeasible,
            t.episodes_with_infeasible,
            100.0 * t.interventions as f64 / t.steps as f64,
            t.steps,
            t.rules_relaxed,
            t.by_kind,
        );
    }
    assert!(
        off.collisions as f64 >= 0.2 * n as f64,
        "the setups must be dangerous: {off:?}"
    );
    assert_eq!(vo.collisions_without_infeasible, 0, "{vo:?}");
    assert_eq!(vo.collisions, 0, "{vo:?}");
}

#[test]
fn stand_on_hold_yields_to_an_immediate_danger() {
    let (own, vcs) = own_usv();
    let roles = [Some(Encounter::CrossingStandOn)];
    // From port, heading east at 3 m/s, meeting own ship at (0, 240) after 80 s: tcpa 80 s,
    // beyond the threshold.
    let at = |radius: f64| contact(-240.0, 240.0, 3.0, 0.0, radius);
    let mut shield = Shield::new(config(ShieldMode::Vo, Inflation::DSafe, true)).unwrap();
    let r = shield
        .filter(v(-1.0, 3.0), &own, &vcs, &[at(10.0)], &[], &roles)
        .unwrap();
    assert!(r.stand_on_held, "{r:?}");
    assert!((r.executed.y.atan2(r.executed.x) - FRAC_PI_2).abs() < 1.01f64.to_radians());
    // A ship so big that, held, the hulls would touch within the threshold: act now
    // (Rule 17(b)).
    shield.reset();
    let r = shield
        .filter(
            own.velocity_over_ground,
            &own,
            &vcs,
            &[at(90.0)],
            &[],
            &roles,
        )
        .unwrap();
    assert!(r.min_ttc_before < 60.0, "{r:?}");
    assert!(!r.stand_on_held && r.intervened, "{r:?}");
    assert!(r.min_ttc_after > r.min_ttc_before, "{r:?}");
}

#[test]
fn under_current_the_shield_speaks_over_ground() {
    let preset = VesselPreset::usv();
    let drift = v(0.6, -0.3);
    let state = VesselState::new(v(0.0, 0.0), FRAC_PI_2, 3.0);
    let vcs = vcs(&preset, &state, 1.0, drift).unwrap();
    let own = OwnKinematics {
        position: state.position,
        velocity_over_ground: state.velocity_over_ground(drift),
        radius: preset.collision_radius(),
    };
    // Dead ahead over ground: the target meets own ship's track over ground.
    let ahead = own.velocity_over_ground.normalize() * 400.0;
    let target = ContactDisc {
        position: ahead,
        velocity: -own.velocity_over_ground.normalize() * 3.0,
        radius: 10.0,
        covariance: TrackCovariance::EXACT,
    };
    let mut shield = Shield::new(config(ShieldMode::Vo, Inflation::DSafe, true)).unwrap();
    let r = shield
        .filter(
            own.velocity_over_ground,
            &own,
            &vcs,
            &[target],
            &[],
            &[Some(Encounter::HeadOn)],
        )
        .unwrap();
    assert!(
        r.intervened && !r.infeasible && vcs.contains(r.executed),
        "{r:?}"
    );
    assert!(
        det(own.velocity_over_ground, r.executed) < 0.0,
        "starboard: {r:?}"
    );
    // The autopilot reaches the executed velocity over ground at the end of the interval.
    let cmd = Command::from_velocity_over_ground(r.executed, drift, state.heading);
    let next = advance(&preset, &state, &cmd, 1.0, drift).unwrap();
    assert!((next.velocity_over_ground(drift) - r.executed).norm() < 1e-6);
}

/// Each bad input of a filter is an error naming it; finite inputs are accepted even when their
/// sum overflows (the one-pass check must fall back, not reject).
#[test]
fn bad_filter_inputs_are_named_errors() {
    let (own, vcs) = own_usv();
    let mut shield = Shield::new(config(ShieldMode::Hivo, Inflation::DSafe, true)).unwrap();
    let target = contact(0.0, 300.0, 0.0, -3.0, 10.0);
    let rock = StaticDisc {
        center: v(200.0, 200.0),
        radius: 5.0,
    };
    let cmd = own.velocity_over_ground;
    let named = |r: searoom_sim::Result<_>, field: &str| match r {
        Err(searoom_sim::SimError::Invalid { field: f, .. }) => assert_eq!(f, field),
        other => panic!("{field}: expected an error, got {other:?}"),
    };
    let nan = f64::NAN;
    named(
        shield.filter(v(nan, 0.0), &own, &vcs, &[target], &[rock], &[]),
        "commanded",
    );
    let mut bad_own = own;
    bad_own.position.y = f64::INFINITY;
    named(
        shield.filter(cmd, &bad_own, &vcs, &[target], &[rock], &[]),
        "own.position",
    );
    let mut bad = target;
    bad.velocity.x = nan;
    named(
        shield.filter(cmd, &own, &vcs, &[bad], &[rock], &[]),
        "contacts.velocity",
    );
    bad = target;
    bad.radius = -1.0;
    named(
        shield.filter(cmd, &own, &vcs, &[bad], &[rock], &[]),
        "contacts.radius",
    );
    let bad_rock = StaticDisc {
        radius: nan,
        ..rock
    };
    named(
        shield.filter(cmd, &own, &vcs, &[target], &[bad_rock], &[]),
        "statics.radius",
    );
    // Within the geometry's bound each, though their magnitudes add up beyond it: valid.
    let m = searoom_sim::geometry::MAX_MAGNITUDE;
    let far = contact(m, m, 0.0, -3.0, 10.0);
    let far_too = contact(-m, m, 0.0, 3.0, 10.0);
    assert!(
        shield
            .filter(cmd, &own, &vcs, &[far, far_too], &[rock], &[])
            .is_ok()
    );
    // Finite but beyond it: named, not answered with overflowed arithmetic.
    named(
        shield.filter(
            cmd,
            &own,
            &vcs,
            &[contact(1e308, 0.0, 0.0, 3.0, 10.0)],
            &[rock],
            &[],
        ),
        "contacts.position",
    );
}
