//! COLREG traffic among buoys and each other, currents, every family and trafficgen worlds, the VCS.

use super::*;

#[test]
fn colreg_target_keeps_clear_of_a_buoy_on_its_course_and_resumes() {
    let buoy = StaticObstacle::Disc {
        center: [-1700.0, 0.0],
        radius: 5.0,
    };
    let sc = scenario(
        vec![target([-2000.0, 0.0], EAST, 3.0, colreg())],
        vec![buoy],
    );
    let mut w = World::new(&sc, 1).unwrap();
    let mut min_gap = f64::INFINITY;
    run(&mut w, 250, |w| {
        assert!(w.events().traffic_collisions().is_empty());
        let p = w.targets()[0].state.position;
        min_gap = min_gap.min((p - Vec2::new(-1700.0, 0.0)).norm() - 5.0);
    });
    assert!(min_gap > usv_radius(), "cleared the buoy by {min_gap} m");
    let end = wrap_pi(w.targets()[0].state.heading - EAST);
    assert!(
        end.abs() < deg(1.0),
        "back on its heading: {}",
        end.to_degrees()
    );
}

#[test]
fn colreg_target_gives_way_to_another_target() {
    // Far from own ship: A (colreg, northbound) has B (constant velocity, westbound) on its
    // starboard bow, so A gives way and passes astern of B.
    let sc = scenario(
        vec![
            target([-3000.0, 0.0], NORTH, 3.0, colreg()),
            target([-2700.0, 300.0], WEST, 3.0, Behaviour::ConstantVelocity),
        ],
        vec![],
    );
    let mut w = World::new(&sc, 1).unwrap();
    let mut lo = 0.0f64;
    let mut crossing = None;
    run(&mut w, 300, |w| {
        assert!(w.events().traffic_collisions().is_empty());
        let (a, b) = (&w.targets()[0].state, &w.targets()[1].state);
        lo = lo.min(wrap_pi(a.heading - NORTH));
        // When A crosses B's track (y = 300), B must already be past (west of A).
        if crossing.is_none() && a.position.y >= 300.0 {
            crossing = Some(b.position.x - a.position.x);
        }
    });
    assert!(
        lo < -deg(20.0),
        "A turned to starboard: {}",
        lo.to_degrees()
    );
    let behind = crossing.expect("A crosses B's track");
    assert!(behind < -50.0, "A passed astern of B: {behind}");
}

#[test]
fn overtaking_target_keeps_out_of_the_way() {
    // A faster colreg target comes up from astern of own ship (same course).
    let sc = scenario(vec![target([0.0, -300.0], NORTH, 5.0, colreg())], vec![]);
    let mut w = World::new(&sc, 1).unwrap();
    let mut min_range = f64::INFINITY;
    let mut abeam = None;
    let mut step = 0;
    run(&mut w, 400, |w| {
        step += 1;
        assert!(!w.events().collided());
        if step == 1 {
            let e = w.traffic().agents()[0].encounters().collect::<Vec<_>>();
            assert_eq!(e[0].1, Encounter::Overtaking);
            assert_eq!(w.events().pairs()[0].encounter, Encounter::Overtaken);
        }
        min_range = min_range.min(w.events().pairs()[0].range);
        let (t, o) = (w.targets()[0].state.position, w.own().state.position);
        if abeam.is_none() && t.y >= o.y {
            abeam = Some(t.x - o.x);
        }
    });
    assert!(
        min_range > 2.0 * usv_radius() + 50.0,
        "min range {min_range}"
    );
    let side = abeam.expect("the target overtakes");
    assert!(
        side > 50.0,
        "passes clear, on own ship's starboard side: {side}"
    );
}

#[test]
fn targets_drift_with_the_current_unless_configured_not_to() {
    let mut sc = scenario(
        vec![target(
            [-800.0, 200.0],
            EAST,
            2.0,
            Behaviour::ConstantVelocity,
        )],
        vec![],
    );
    sc.disturbances.current.velocity = [0.0, 0.5];
    for drift in [true, false] {
        let config = searoom_sim::WorldConfig {
            targets_drift: drift,
            ..Default::default()
        };
        let mut w = World::with_config(&sc, 1, config).unwrap();
        run(&mut w, 10, |_| {});
        let want = Vec2::new(-780.0, if drift { 205.0 } else { 200.0 });
        let t = &w.targets()[0];
        assert!(
            (t.state.position - want).norm() < 1e-9,
            "{drift}: {:?}",
            t.state.position
        );
        assert_eq!(
            w.target_drift_now(),
            Vec2::new(0.0, if drift { 0.5 } else { 0.0 })
        );
    }
}

#[test]
fn a_planner_setting_out_of_range_is_an_error_naming_it() {
    // Refused with the field named, never built with a target left without its planner.
    let sc = scenario(vec![target([-300.0, 300.0], EAST, 2.0, colreg())], vec![]);
    let mut config = searoom_sim::WorldConfig::default();
    config.traffic.stand_on_act_tcpa = f64::NAN;
    let err = World::with_config(&sc, 1, config).unwrap_err().to_string();
    assert!(err.contains("stand_on_act_tcpa"), "{err}");
    config.traffic.stand_on_act_tcpa = 60.0;
    assert!(World::with_config(&sc, 1, config).is_ok());
}

#[test]
fn every_family_builds_a_world_that_steps() {
    use searoom_sim::scenario::families::{FAMILIES, FamilyParams, ROUGH_SUFFIX, generate_by_name};
    let params = FamilyParams::default();
    for name in FAMILIES {
        for variant in [name.to_string(), format!("{name}{ROUGH_SUFFIX}")] {
            for seed in 0..4 {
                let sc = generate_by_name(&variant, seed, &params).unwrap();
                let mut w = World::new(&sc, seed).unwrap_or_else(|e| panic!("{variant}: {e}"));
                let hold = Command::hold(&w.own().state);
                let n = w.targets().len();
                for _ in 0..100 {
                    let ev = w.step(hold);
                    assert_eq!(ev.pairs().len(), n);
                    if ev.terminated() {
                        break;
                    }
                }
                for s in w.ships() {
                    let p = s.state.position;
                    assert!(p.x.is_finite() && p.y.is_finite() && s.state.heading.is_finite());
                }
            }
        }
    }
}

#[test]
fn trafficgen_situations_build_worlds_that_step() {
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/trafficgen/generated");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let sc = searoom_sim::load_scenario_file(&path).unwrap();
        let mut w = World::new(&sc, 1).unwrap_or_else(|e| panic!("{path:?}: {e}"));
        assert_eq!(w.events().pairs().len(), sc.targets.len());
        let hold = Command::hold(&w.own().state);
        for _ in 0..50 {
            w.step(hold);
        }
        for s in w.ships() {
            assert!(s.state.position.x.is_finite() && s.state.speed.is_finite());
        }
        n += 1;
    }
    assert!(n >= 6, "fixtures found: {n}");
}

#[test]
fn own_vcs_is_that_of_the_present_state_after_every_step() {
    // The reachable set is kept between steps; it must follow the state it was built from.
    let mut sc = scenario(vec![], vec![]);
    sc.disturbances.current = CurrentConfig {
        velocity: [0.3, -0.2],
        variation: CurrentVariation::OrnsteinUhlenbeck {
            sigma: 0.05,
            time_constant: 20.0,
        },
    };
    let mut world = World::new(&sc, 5).unwrap();
    for k in 0..40 {
        let own = world.own().clone();
        let fresh = searoom_sim::vcs(&own.preset, &own.state, world.dt(), world.drift()).unwrap();
        let mut plain = world.clone();
        assert_eq!(world.own_vcs().unwrap(), fresh, "step {k}");
        assert_eq!(world.own_vcs_kept().unwrap(), fresh, "step {k}");
        assert_eq!(world.own_vcs().unwrap(), fresh, "step {k}");
        let turn = if k % 7 < 3 { 0.6 } else { -0.4 };
        let speed = 1.0 + (k % 5) as f64;
        let command = Command {
            speed,
            heading: own.state.heading + turn,
        };
        // The kept reachable set drives the same dynamics as one built afresh.
        world.step(command);
        plain.step(command);
        assert_eq!(world.own().state, plain.own().state, "step {k}");
    }
}

/// Audits every COLREG target's encounters, each target as own ship, in `episodes` episodes
/// of `family` with own ship holding its course and speed: (encounters, compliant, failed
/// checks).
fn audit_traffic(family: &str, seeds: std::ops::Range<u64>) -> (usize, usize, Vec<String>) {
    use searoom_sim::colreg::audit::{AuditConfig, Track, audit};
    use searoom_sim::scenario::families::{FamilyParams, TargetBehaviour, generate_by_name};
    let params = FamilyParams {
        behaviour: TargetBehaviour::Colreg,
        ..FamilyParams::default()
    };
    let (mut total, mut compliant, mut failed) = (0, 0, Vec::new());
    for seed in seeds {
        let sc = generate_by_name(family, seed, &params).unwrap();
        let mut w = World::new(&sc, seed).unwrap();
        let n = w.targets().len() + 1;
        let (mut t, mut rec) = (Vec::new(), vec![[vec![], vec![], vec![], vec![]]; n]);
        let steps = (sc.time_limit / sc.dt) as usize;
        for k in 0..=steps {
            t.push(k as f64 * sc.dt);
            let ships = std::iter::once(w.own()).chain(w.targets().iter());
            for (r, s) in rec.iter_mut().zip(ships) {
                r[0].push(s.state.position.x);
                r[1].push(s.state.position.y);
                r[2].push(s.state.heading);
                r[3].push(s.state.speed);
            }
            if k < steps {
                w.step(Command::hold(&w.own().state));
            }
        }
        let hulls: Vec<_> = std::iter::once(w.own())
            .chain(w.targets().iter())
            .map(|s| (s.preset.length, s.radius))
            .collect();
        let track = |i: usize| Track {
            length: hulls[i].0,
            radius: hulls[i].1,
            x: &rec[i][0],
            y: &rec[i][1],
            heading: &rec[i][2],
            speed: &rec[i][3],
        };
        for me in 1..n {
            let others: Vec<_> = (0..n).filter(|&j| j != me).map(track).collect();
            for v in audit(&t, &track(me), &others, &AuditConfig::default()).unwrap() {
                total += 1;
                compliant += usize::from(v.compliant);
                for c in v.checks.iter().filter(|c| !c.passed) {
                    failed.push(format!("{family} seed {seed} target {me}: {}", c.reason));
                }
            }
        }
    }
    (total, compliant, failed)
}

#[test]
fn colreg_traffic_passes_the_encounter_audit_in_the_single_encounter_families() {
    // The target meets own ship, which holds its course and speed: the target gives way,
    // stands on or keeps out of the way as its role says, as the audit judges it.
    for family in [
        "head_on",
        "crossing_give_way",
        "crossing_stand_on",
        "overtaking",
        "overtaken",
    ] {
        let (total, compliant, failed) = audit_traffic(family, 0..12);
        assert!(total >= 12, "{family}: {total} encounters");
        // At least 90 % (the planner's overtaking alteration is sometimes short of 20 deg).
        assert!(
            10 * compliant >= 9 * total,
            "{compliant}/{total}: {failed:#?}"
        );
    }
}
