//! Pass-through and the selection: minimal correction, every cone, the held command, inflation.

use super::*;

#[test]
fn config_defaults_serde_and_validation() {
    let c = ShieldConfig::default();
    c.validate().unwrap();
    assert_eq!(c.mode, ShieldMode::Hivo);
    assert_eq!(c.inflation, Inflation::Tracked);
    assert!(c.colreg);
    assert_eq!(serde_json::from_str::<ShieldConfig>("{}").unwrap(), c);
    let s = serde_json::to_string(&c).unwrap();
    assert_eq!(serde_json::from_str::<ShieldConfig>(&s).unwrap(), c);
    let j: ShieldConfig =
        serde_json::from_str(r#"{"mode": "off", "inflation": "adaptive", "range": null}"#).unwrap();
    assert_eq!(
        (j.mode, j.inflation, j.range),
        (ShieldMode::Off, Inflation::Adaptive, None)
    );
    assert!(serde_json::from_str::<ShieldConfig>(r#"{"horizn": 3}"#).is_err());
    assert!(serde_json::from_str::<ShieldConfig>(r#"{"rule17": {"tcpa": 1, "x": 2}}"#).is_err());
    assert!(serde_json::from_str::<ShieldConfig>(r#"{"inflation": "dsafe"}"#).is_err());
    for bad in [
        ShieldConfig { horizon: 0.0, ..c },
        ShieldConfig {
            action_period: -1.0,
            ..c
        },
        ShieldConfig {
            range: Some(0.0),
            ..c
        },
    ] {
        assert!(Shield::new(bad).is_err(), "{bad:?}");
    }
}

#[test]
fn off_passes_the_command_through_and_still_reports() {
    let (own, vcs) = own_usv();
    let mut shield = Shield::new(config(ShieldMode::Off, Inflation::DSafe, true)).unwrap();
    let target = contact(0.0, 300.0, 0.0, -3.0, 10.0);
    // Even a command outside the VCS passes unchanged.
    for command in [own.velocity_over_ground, v(9.0, -9.0)] {
        let r = shield
            .filter(command, &own, &vcs, &[target], &[], &[])
            .unwrap();
        assert_eq!(r.executed, command);
        assert!(!r.intervened && !r.infeasible && r.correction == 0.0 && r.cones == 0);
        let want = ref_ttc(
            target.position,
            command - target.velocity,
            own.radius + 10.0,
        );
        assert!((r.min_ttc_before - want).abs() < 1e-9 * (1.0 + want) || want.is_infinite());
        assert_eq!(r.min_ttc_after, r.min_ttc_before);
    }
    let r = shield
        .filter(own.velocity_over_ground, &own, &vcs, &[target], &[], &[])
        .unwrap();
    assert!((r.min_ttc_before - (300.0 - 12.15) / 6.0).abs() < 0.01);
}

#[test]
fn a_safe_command_passes_unchanged() {
    let (own, vcs) = own_usv();
    let contacts = [
        contact(400.0, 0.0, 3.0, 0.0, 10.0),    // abeam, same speed away
        contact(0.0, -300.0, 0.0, 2.0, 10.0),   // astern, slower
        contact(-500.0, 800.0, 0.0, 3.0, 40.0), // far on the port bow, parallel
    ];
    let statics = [StaticDisc {
        center: v(200.0, 200.0),
        radius: 5.0,
    }];
    for mode in [ShieldMode::Vo, ShieldMode::Ivo, ShieldMode::Hivo] {
        for inflation in [Inflation::None, Inflation::DSafe, Inflation::Adaptive] {
            let mut shield = Shield::new(config(mode, inflation, true)).unwrap();
            let roles = [Some(Encounter::None), None, Some(Encounter::None)];
            let r = shield
                .filter(
                    own.velocity_over_ground,
                    &own,
                    &vcs,
                    &contacts,
                    &statics,
                    &roles,
                )
                .unwrap();
            assert_eq!(
                r.executed, own.velocity_over_ground,
                "{mode:?} {inflation:?}"
            );
            assert!(!r.intervened && r.cones == 4 && r.rules == 0);
        }
    }
}

#[test]
fn an_unsafe_command_is_corrected_outside_every_cone_and_inside_the_vcs() {
    let (own, vcs) = own_usv();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let mut corrected = 0;
    for _ in 0..300 {
        let (contacts, statics) = random_scene(&mut rng);
        for mode in [ShieldMode::Vo, ShieldMode::Ivo, ShieldMode::Hivo] {
            let inflation =
                [Inflation::None, Inflation::DSafe, Inflation::Adaptive][rng.random_range(0..3)];
            let mut shield = Shield::new(config(mode, inflation, false)).unwrap();
            let r = shield
                .filter(
                    own.velocity_over_ground,
                    &own,
                    &vcs,
                    &contacts,
                    &statics,
                    &[],
                )
                .unwrap();
            assert!(vcs.contains(r.executed), "{r:?}");
            if r.infeasible {
                continue;
            }
            corrected += r.intervened as usize;
            for cone in shield.cones() {
                assert!(!forbidden(cone, r.executed), "{mode:?}: {r:?} in {cone:?}");
            }
            if mode == ShieldMode::Vo && inflation == Inflation::DSafe {
                // Independently: the d_safe discs of eq. 4 stay apart for the horizon.
                for c in &contacts {
                    let rel = own.velocity_over_ground - c.velocity;
                    let r0 = own.radius + c.radius;
                    let d_safe = r0 + rel.norm() * 1.0 + 0.5 * 0.5;
                    let d = brute_min_distance(c.position, r.executed - c.velocity, 120.0);
                    assert!(d >= d_safe * (1.0 - 1e-6), "{d} < {d_safe}: {r:?}");
                }
            }
        }
    }
    assert!(
        corrected > 300,
        "too few corrections exercised: {corrected}"
    );
}

/// The shield builds only the cones that can reach the VCS, and every cone after an
/// infeasible step; its pick is the selection's over every cone, built by hand here.
#[test]
fn the_shield_selects_as_if_it_built_every_cone() {
    let (own, vcs) = own_usv();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let mut scratch = searoom_sim::geometry::SelectionScratch::new();
    let (mut left_out, mut total, mut infeasible_left_out) = (0, 0, 0);
    for _ in 0..400 {
        let (mut contacts, statics) = random_scene(&mut rng);
        // Far traffic, most of whose cones cannot reach the VCS.
        for _ in 0..rng.random_range(0..6) {
            let bearing = rng.random_range(-PI..PI);
            let course = rng.random_range(-PI..PI);
            contacts.push(contact(
                bearing.cos() * rng.random_range(200.0..2500.0),
                bearing.sin() * rng.random_range(200.0..2500.0),
                course.cos() * rng.random_range(0.0..8.0),
                course.sin() * rng.random_range(0.0..8.0),
                rng.random_range(2.0..30.0),
            ));
        }
        let command = v(rng.random_range(-4.0..4.0), rng.random_range(-1.0..5.0));
        for mode in [ShieldMode::Vo, ShieldMode::Ivo, ShieldMode::Hivo] {
            let inflation =
                [Inflation::None, Inflation::DSafe, Inflation::Adaptive][rng.random_range(0..3)];
            let cfg = config(mode, inflation, false);
            let mut shield = Shield::new(cfg).unwrap();
            let r = shield
                .filter(command, &own, &vcs, &contacts, &statics, &[])
                .unwrap();
            let range = cfg.range.unwrap_or(f64::INFINITY);
            let kind = mode.cone_kind().unwrap();
            let v_r = own.velocity_over_ground;
            // (kind, p, v_o, inflated radius) per cone, contacts in range then statics.
            let mut inputs = Vec::new();
            for c in contacts.iter().filter(|c| c.position.norm() <= range) {
                let p = c.position - own.position;
                let radius = shield
                    .inflated_radius(
                        own.radius + c.radius,
                        p,
                        v_r - c.velocity,
                        cfg.obstacle_accel_max,
                    )
                    .unwrap();
                inputs.push((kind, p, c.velocity, radius));
            }
            for s in &statics {
                let p = s.center - own.position;
                let radius = shield
                    .inflated_radius(own.radius + s.radius, p, v_r, 0.0)
                    .unwrap();
                inputs.push((ConeKind::Vo, p, Vec2::zeros(), radius));
            }
            let every: Vec<VelocityObstacle> = inputs
                .iter()
                .map(|&(k, p, v_o, radius)| {
                    VelocityObstacle::new(k, p, v_r, v_o, radius, cfg.horizon).unwrap()
                })
                .collect();
            let (bc, br) = vcs.bounding_disc();
            let unreachable = inputs
                .iter()
                .filter(|&&(k, p, v_o, radius)| {
                    !VelocityObstacle::may_reach(k, p, v_r, v_o, radius, cfg.horizon, bc, br)
                })
                .count();
            let reference = searoom_sim::geometry::safe_velocity_with_rules_untimed(
                command,
                &vcs,
                &every,
                &[],
                &mut scratch,
            )
            .unwrap();
            assert_eq!(r.cones, every.len());
            assert_eq!(r.infeasible, reference.infeasible, "{r:?} {reference:?}");
            assert!(
                (r.executed - reference.velocity).norm() <= 1e-9,
                "{r:?} {reference:?}"
            );
            total += every.len();
            if r.infeasible {
                // The fallback saw every cone.
                assert_eq!(shield.cones().len(), every.len());
                infeasible_left_out += usize::from(unreachable > 0);
            } else {
                assert_eq!(shield.cones().len(), every.len() - unreachable);
                left_out += unreachable;
            }
        }
    }
    assert!(left_out * 4 > total, "{left_out} of {total} cones left out");
    assert!(
        infeasible_left_out > 0,
        "no infeasible step left a cone out at first"
    );
}

#[test]
fn held_constant_the_executed_velocity_keeps_the_true_hulls_apart() {
    let (own, vcs) = own_usv();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let mut checked = 0;
    for _ in 0..300 {
        let (contacts, statics) = random_scene(&mut rng);
        for inflation in [Inflation::None, Inflation::DSafe, Inflation::Adaptive] {
            let mut shield = Shield::new(config(ShieldMode::Vo, inflation, false)).unwrap();
            let r = shield
                .filter(
                    own.velocity_over_ground,
                    &own,
                    &vcs,
                    &contacts,
                    &statics,
                    &[],
                )
                .unwrap();
            if r.infeasible {
                continue;
            }
            checked += 1;
            let horizon = shield.config().horizon;
            for c in &contacts {
                let d = brute_min_distance(c.position, r.executed - c.velocity, horizon);
                let hull = own.radius + c.radius;
                assert!(d >= hull * (1.0 - 1e-7), "{d} < {hull}: {r:?} {c:?}");
            }
            for s in &statics {
                let d = brute_min_distance(s.center, r.executed, horizon);
                assert!(d >= (own.radius + s.radius) * (1.0 - 1e-7), "{r:?} {s:?}");
            }
            assert!(r.min_ttc_after > horizon * (1.0 - 1e-9), "{r:?}");
        }
    }
    assert!(checked > 600);
}

#[test]
fn inflation_rules_are_monotone() {
    let (own, vcs) = own_usv();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let probes: Vec<Vec2> = vcs.grid(25, 49).collect();
    let mut strict = 0;
    for _ in 0..100 {
        let (contacts, statics) = random_scene(&mut rng);
        let forbidden = |inflation| {
            let mut shield = Shield::new(config(ShieldMode::Hivo, inflation, false)).unwrap();
            shield
                .filter(
                    own.velocity_over_ground,
                    &own,
                    &vcs,
                    &contacts,
                    &statics,
                    &[],
                )
                .unwrap();
            probes
                .iter()
                .map(|&u| shield.cones().iter().any(|c| c.contains(u)))
                .collect::<Vec<bool>>()
        };
        let (none, adaptive, d_safe) = (
            forbidden(Inflation::None),
            forbidden(Inflation::Adaptive),
            forbidden(Inflation::DSafe),
        );
        for k in 0..probes.len() {
            assert!(!none[k] || adaptive[k], "none forbids what adaptive allows");
            assert!(
                !adaptive[k] || d_safe[k],
                "adaptive forbids what d_safe allows"
            );
            strict += (d_safe[k] && !none[k]) as usize;
        }
    }
    assert!(strict > 0, "the inflation never mattered");
    // The radii themselves, against eq. 4 by hand.
    let shield = Shield::new(config(ShieldMode::Vo, Inflation::DSafe, false)).unwrap();
    let r = shield
        .inflated_radius(10.0, v(100.0, 0.0), v(4.0, 0.0), 0.5)
        .unwrap();
    assert!((r - (10.0 + 4.0 + 0.25)).abs() < 1e-12);
    let shield = Shield::new(config(ShieldMode::Vo, Inflation::Adaptive, false)).unwrap();
    let a = shield
        .inflated_radius(10.0, v(100.0, 0.0), v(4.0, 0.0), 0.5)
        .unwrap();
    assert!(a > 10.0 && a < r);
}

#[test]
fn tracked_inflation_is_d_safe_plus_a_chance_bound_grown_to_the_closest_approach() {
    let tracked = |confidence: f64, lookahead: f64| {
        Shield::new(ShieldConfig {
            inflation: Inflation::Tracked,
            tracked_confidence: confidence,
            tracked_lookahead: lookahead,
            ..ShieldConfig::default()
        })
        .unwrap()
    };
    let plain = Shield::new(config(ShieldMode::Hivo, Inflation::DSafe, true)).unwrap();
    let (r0, a) = (4.3, 0.5);
    // Closing head-on at 3 m/s from 300 m: the closest approach is 100 s ahead.
    let (p, rel) = (v(0.0, 300.0), v(0.0, 3.0));
    let cov = TrackCovariance {
        position: 4.0,
        cross: 0.0,
        velocity: 0.01,
    };
    let d_safe = plain.inflated_radius(r0, p, rel, a).unwrap();
    let s = tracked(0.99, f64::INFINITY);
    let (r, bound) = s.inflated_radius_tracked(r0, p, rel, a, &cov).unwrap();
    // k = sqrt(-2 ln 0.01) (Rayleigh at 99 %), sigma(100 s) = sqrt(4 + 100^2 0.01).
    let k = (-2.0 * 0.01f64.ln()).sqrt();
    assert!((k - 3.034_854).abs() < 1e-6);
    assert!((bound - k * 104f64.sqrt()).abs() < 1e-9, "{bound}");
    assert!((r - (d_safe + bound)).abs() < 1e-9);
    // Monotone in the uncertainty, the time ahead and the chance level.
    let wider = TrackCovariance {
        velocity: 0.02,
        ..cov
    };
    let farther = v(0.0, 600.0);
    let grow = |s: &Shield, p, c: &TrackCovariance| s.inflated_radius_tracked(r0, p, rel, a, c);
    assert!(grow(&s, p, &wider).unwrap().1 > bound);
    assert!(grow(&s, farther, &cov).unwrap().1 > bound);
    assert!(grow(&tracked(0.9, f64::INFINITY), p, &cov).unwrap().1 < bound);
    // The look-ahead caps the time: 10 s ahead, sigma = sqrt(4 + 1).
    let capped = grow(&tracked(0.99, 10.0), p, &cov).unwrap().1;
    assert!((capped - k * 5f64.sqrt()).abs() < 1e-9);
    // Diverging: the position spread only; exact: d_safe bit for bit.
    let away = s.inflated_radius_tracked(r0, p, -rel, a, &cov).unwrap().1;
    assert!((away - 2.0 * k).abs() < 1e-9);
    let exact = s
        .inflated_radius_tracked(r0, p, rel, a, &TrackCovariance::EXACT)
        .unwrap();
    assert_eq!((exact.0.to_bits(), exact.1), (d_safe.to_bits(), 0.0));
    // Settings outside their domain are named.
    for (bad, field) in [
        (tracked_config(1.0, 10.0), "shield.tracked_confidence"),
        (tracked_config(f64::NAN, 10.0), "shield.tracked_confidence"),
        (tracked_config(0.99, -1.0), "shield.tracked_lookahead"),
    ] {
        match Shield::new(bad) {
            Err(searoom_sim::SimError::Invalid { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{other:?}"),
        }
    }
}

fn tracked_config(confidence: f64, lookahead: f64) -> ShieldConfig {
    ShieldConfig {
        inflation: Inflation::Tracked,
        tracked_confidence: confidence,
        tracked_lookahead: lookahead,
        ..ShieldConfig::default()
    }
}

#[test]
fn the_report_gives_the_tracked_bound_per_contact() {
    let (own, vcs) = own_usv();
    let mut shield = Shield::new(tracked_config(0.99, 10.0)).unwrap();
    let mut spread = contact(0.0, 300.0, 0.0, -3.0, 2.15);
    spread.covariance = TrackCovariance {
        position: 9.0,
        cross: 0.0,
        velocity: 0.0,
    };
    let exact = contact(200.0, 100.0, -3.0, 0.0, 2.15);
    let r = shield
        .filter(
            own.velocity_over_ground,
            &own,
            &vcs,
            &[exact, spread],
            &[],
            &[],
        )
        .unwrap();
    let k = (-2.0 * 0.01f64.ln()).sqrt();
    assert_eq!(shield.inflations().len(), 2);
    assert_eq!(shield.inflations()[0], 0.0);
    assert!((shield.inflations()[1] - 3.0 * k).abs() < 1e-9);
    assert_eq!(r.max_inflation, shield.inflations()[1]);
}

#[test]
fn the_path_margin_widens_every_cone_only_when_switched_on() {
    let (own, vcs) = own_usv();
    let target = contact(0.0, 200.0, 0.0, -3.0, 2.15);
    let correction = |on: bool, margin: f64| {
        let mut shield = Shield::new(ShieldConfig {
            path_margin: on,
            colreg: false,
            ..ShieldConfig::default()
        })
        .unwrap();
        shield.set_path_margin(margin).unwrap();
        shield
            .filter(own.velocity_over_ground, &own, &vcs, &[target], &[], &[])
            .unwrap()
            .correction
    };
    let base = correction(false, 0.0);
    assert!(base > 0.0);
    assert_eq!(correction(false, 5.0), base, "off: the margin is ignored");
    assert_eq!(correction(true, 0.0), base);
    assert!(
        correction(true, 5.0) > base,
        "on: a wider cone, a larger correction"
    );
    let mut shield = Shield::new(ShieldConfig::default()).unwrap();
    match shield.set_path_margin(-1.0) {
        Err(searoom_sim::SimError::Invalid { field, .. }) => assert_eq!(field, "path_margin"),
        other => panic!("{other:?}"),
    }
}
