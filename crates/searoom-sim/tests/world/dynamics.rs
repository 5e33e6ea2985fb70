//! Pair reports, determinism, velocity commands and the dynamics of targets.

use super::*;

#[test]
fn pair_cpa_matches_the_geometry_of_the_true_states() {
    let sc = busy_scenario();
    let mut w = World::new(&sc, 3).unwrap();
    for _ in 0..150 {
        w.step(HOLD_NORTH);
        let own = w.own();
        let v_own = unit(own.state.heading) * own.state.speed + w.drift();
        assert_eq!(w.events().pairs().len(), w.targets().len());
        for (i, (t, pr)) in w.targets().iter().zip(w.events().pairs()).enumerate() {
            let v_t = if w.traffic().is_anchored(i) {
                Vec2::zeros()
            } else {
                unit(t.state.heading) * t.state.speed + w.target_drift_now()
            };
            let p = t.state.position - own.state.position;
            let want = cpa(p, v_own - v_t).unwrap();
            assert!((pr.tcpa - want.tcpa).abs() <= 1e-9 * (1.0 + want.tcpa.abs()));
            assert!((pr.dcpa - want.dcpa).abs() <= 1e-9 * (1.0 + want.dcpa));
            assert!((pr.range - p.norm()).abs() <= 1e-9 * p.norm());
            assert_eq!(pr.encounter, w.trackers()[i].role());
            assert_eq!((pr.index, pr.id), (i, t.id));
            // The bearing and sector worked out on demand are those of the full assessment.
            let pose = |s: &searoom_sim::world::Ship| Pose {
                position: s.state.position,
                heading: s.state.heading,
                velocity: s.velocity,
            };
            let a = assess(&pose(own), &pose(t), w.colreg());
            assert_eq!(w.bearing_deg(i), a.bearing_deg);
            assert_eq!(w.course_difference_deg(i), a.course_difference_deg);
            assert_eq!(w.sector(i), a.sector);
        }
    }
}

#[test]
fn same_seed_same_history_bit_for_bit_and_seeds_differ_under_noise() {
    let a = history(11);
    assert_eq!(a, history(11));
    assert_ne!(a, history(12));
}

#[test]
fn velocity_commands_reach_what_the_vcs_admits() {
    let mut sc = scenario(vec![], vec![]);
    sc.disturbances.current.velocity = [0.4, -0.3];
    let mut w = World::new(&sc, 1).unwrap();
    for k in 0..20 {
        let vcs = w.own_vcs().unwrap();
        let target = vcs.sample(0.3 + 0.03 * k as f64, 0.9 - 0.04 * k as f64);
        w.step_velocity(target);
        let own = w.own();
        let v = unit(own.state.heading) * own.state.speed + sc_current(&sc);
        assert!((v - target).norm() < 1e-8, "step {k}: {v:?} vs {target:?}");
    }
}

proptest! {
    #[test]
    fn grid_neighbours_match_brute_force(
        pts in prop::collection::vec((-500.0f64..500.0, -500.0f64..500.0), 0..120),
        cell in 1.0f64..300.0,
        center in (-600.0f64..600.0, -600.0f64..600.0),
        radius in 0.0f64..400.0,
    ) {
        let pts: Vec<Vec2> = pts.into_iter().map(|(x, y)| Vec2::new(x, y)).collect();
        let mut grid = HashGrid::new(pts.len(), cell);
        grid.rebuild(&pts);
        let c = Vec2::new(center.0, center.1);
        let mut got = Vec::new();
        grid.within(&pts, c, radius, &mut got);
        let want: Vec<usize> =
            (0..pts.len()).filter(|&i| (pts[i] - c).norm() <= radius).collect();
        prop_assert_eq!(got, want);
        let mut count = vec![0u32; pts.len()];
        grid.for_each_candidate(c, radius, |i| count[i] += 1);
        prop_assert!(count.iter().all(|&n| n <= 1), "a point reported twice");
    }
}

#[test]
fn constant_velocity_target_moves_as_the_dynamics_say() {
    let mut sc = scenario(
        vec![target(
            [-800.0, 200.0],
            0.3,
            2.5,
            Behaviour::ConstantVelocity,
        )],
        vec![],
    );
    sc.disturbances.current.velocity = [0.2, -0.3];
    let mut w = World::new(&sc, 1).unwrap();
    let preset = VesselPreset::usv();
    let mut s = w.targets()[0].state;
    let drift = Vec2::new(0.2, -0.3);
    for _ in 0..50 {
        w.step(HOLD_NORTH);
        s = searoom_sim::advance(&preset, &s, &Command::hold(&s), 1.0, drift).unwrap();
        let t = w.targets()[0].state;
        assert!((t.position - s.position).norm() < 1e-9);
        // `advance` rounds the held heading by an ulp or two; the closed form keeps it.
        assert!((t.heading - s.heading).abs() < 1e-12 && (t.speed - s.speed).abs() < 1e-12);
    }
}
