//! Selection: admissible, nearest, rules.

use super::*;

// ------------------------------------------------------------------ (3), (4) admissible, minimal

/// The pick is admissible and safe, and no safe admissible velocity is nearer the command (on
/// the reference's grid, and densely in the disc of radius `correction` about the command); or
/// it is reported infeasible and the grid has no safe velocity.
fn admissible_and_nearest(s: &Scene) -> Result<(), TestCaseError> {
    let out = select(s, s.command);
    let sc = scale(s);
    prop_assert!(out.velocity.x.is_finite() && out.velocity.y.is_finite());
    prop_assert!(
        ref_admissible(s, out.velocity, 1e-7 * sc),
        "not admissible: {out:?}"
    );
    prop_assert!((out.correction - (out.velocity - s.command).norm()).abs() < 1e-12);
    let grid = ref_grid(s, 200);
    let any_safe = grid.iter().any(|&u| ref_safe(s, u, 1e-6 * sc));
    if out.infeasible {
        prop_assert!(
            !any_safe,
            "infeasible reported but the grid has a safe velocity"
        );
        return Ok(());
    }
    prop_assert!(out_safe(s, out.velocity, 1e-7), "output not safe: {out:?}");
    // No safe admissible velocity nearer the command: on the grid, and densely in the disc
    // of radius `correction` about the command.
    let tol = 1e-6 * sc;
    for &u in &grid {
        if ref_safe(s, u, 0.0) {
            let d = (u - s.command).norm();
            prop_assert!(d >= out.correction - tol, "grid {u:?} at {d} beats {out:?}");
        }
    }
    if out.correction > tol {
        for u in disc_points(s.command, out.correction - tol, 20_000) {
            prop_assert!(
                !ref_safe(s, u, 0.0),
                "{u:?} is safe and nearer than {out:?}"
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(cfg(400))]

    #[test]
    fn p3_p4_admissible_and_nearest(s in scene_strategy()) {
        admissible_and_nearest(&s)?;
    }

    /// Without cones the pick is the admissible velocity nearest the command (the selection's
    /// shortcut when nothing can forbid a velocity of the VCS).
    #[test]
    fn p3_p4_without_cones_the_nearest_admissible(mut s in scene_strategy()) {
        s.obs.clear();
        admissible_and_nearest(&s)?;
        prop_assert!(!select(&s, s.command).infeasible);
    }

    /// `Vcs::project` gives an admissible velocity that no admissible one is nearer than (the
    /// reference's grid, and densely in the disc about the point), from every direction about
    /// the centre, behind it included.
    #[test]
    fn vcs_projection_is_the_nearest_admissible_velocity(
        s in scene_strategy(),
        angle in -PI..PI,
        radius in 0.0..12.0f64,
    ) {
        let u = s.center + v(angle.cos(), angle.sin()) * radius;
        let x = crate_vcs(&s).project(u);
        let sc = scale(&s) + radius;
        prop_assert!(ref_admissible(&s, x, 1e-9 * sc), "{x:?} not admissible for {u:?}");
        let d = (x - u).norm();
        let tol = 1e-9 * sc;
        for g in ref_grid(&s, 60) {
            prop_assert!((g - u).norm() >= d - tol, "grid {g:?} nearer {u:?} than {x:?}");
        }
        if d > tol {
            for q in disc_points(u, d - tol, 4000) {
                prop_assert!(!ref_admissible(&s, q, -tol), "{q:?} admissible, nearer than {x:?}");
            }
        }
    }

    #[test]
    fn p4_safe_command_passes_and_idempotent(s in scene_strategy(), pick in 0.0..1.0f64) {
        let out = select(&s, s.command);
        if !out.infeasible {
            // Idempotence, bit for bit.
            let again = select(&s, out.velocity);
            prop_assert_eq!(again.velocity, out.velocity);
            prop_assert!(!again.intervened && !again.infeasible);
        }
        // A safe admissible command (found by the reference) passes unchanged.
        let safe: Vec<Vec2> = ref_grid(&s, 40)
            .into_iter()
            .filter(|&u| ref_safe(&s, u, 1e-6 * scale(&s)))
            .collect();
        if !safe.is_empty() {
            let c = safe[((pick * safe.len() as f64) as usize).min(safe.len() - 1)];
            let o = select(&s, c);
            prop_assert_eq!(o.velocity, c);
            prop_assert!(!o.intervened && o.command_admissible && o.correction == 0.0);
        }
    }
}

// ------------------------------------------------------------------ (4) with COLREG rules

/// The reference passing-side rule: closing on the obstacle and passing it on own starboard
/// side, each by more than `margin` (m/s).
fn ref_rule_forbids(o: &Obs, u: Vec2, margin: f64) -> bool {
    let n = o.p.norm();
    if n == 0.0 {
        return false;
    }
    let (w, e) = (u - o.v_o, o.p / n);
    w.dot(&e) > margin && e.x * w.y - e.y * w.x > margin
}

proptest! {
    #![proptest_config(cfg(300))]

    #[test]
    fn p4_rules_nearest_or_relaxed(s in scene_strategy(), mask in 0u32..64) {
        let ruled: Vec<usize> = (0..s.obs.len()).filter(|i| mask >> i & 1 == 1).collect();
        let rules: Vec<Wedge> = ruled
            .iter()
            .map(|&i| Wedge::colreg(s.obs[i].p, s.obs[i].v_o).unwrap())
            .collect();
        let (vcs, obstacles) = (crate_vcs(&s), crate_obstacles(&s));
        let mut scratch = SelectionScratch::new();
        let out = safe_velocity_with_rules(s.command, &vcs, &obstacles, &rules, &mut scratch)
            .unwrap();
        let sc = scale(&s);
        let rule_ok = |u: Vec2, m: f64| ruled.iter().all(|&i| !ref_rule_forbids(&s.obs[i], u, m));
        prop_assert!(ref_admissible(&s, out.velocity, 1e-7 * sc), "not admissible: {out:?}");
        let grid = ref_grid(&s, 200);
        let m = 1e-6 * sc;
        if out.infeasible {
            prop_assert!(!out.rules_relaxed);
            prop_assert!(!grid.iter().any(|&u| ref_safe(&s, u, m)));
            return Ok(());
        }
        prop_assert!(out_safe(&s, out.velocity, 1e-7), "output not safe: {out:?}");
        if out.rules_relaxed {
            // Nothing satisfies both, and the answer is the plain selection's.
            prop_assert!(!grid.iter().any(|&u| ref_safe(&s, u, m) && rule_ok(u, m)));
            let plain = safe_velocity(s.command, &vcs, &obstacles, &mut scratch).unwrap();
            prop_assert_eq!(plain.velocity, out.velocity);
            return Ok(());
        }
        prop_assert!(rule_ok(out.velocity, 1e-7 * sc), "breaks a rule: {out:?}");
        let tol = 1e-6 * sc;
        for &u in &grid {
            if ref_safe(&s, u, 0.0) && rule_ok(u, 0.0) {
                let d = (u - s.command).norm();
                prop_assert!(d >= out.correction - tol, "grid {u:?} at {d} beats {out:?}");
            }
        }
        if out.correction > tol {
            for u in disc_points(s.command, out.correction - tol, 20_000) {
                prop_assert!(
                    !(ref_safe(&s, u, 0.0) && rule_ok(u, 0.0)),
                    "{u:?} is allowed and nearer than {out:?}"
                );
            }
        }
    }
}

// ------------------------------------------------------------------ (5) monotonicity

proptest! {
    #![proptest_config(cfg(1000))]

    #[test]
    fn p5_larger_radius_or_horizon_never_shrinks(
        xs in prop::collection::vec(0.0..1.0f64, 64),
        k in 0usize..3,
        dr in 0.0..20.0f64,
        tau_factor in 1.0..5.0f64,
        untruncate in any::<bool>(),
    ) {
        let s = build_scene(&xs, kind_of(k), 1, true);
        let o = s.obs[0];
        let small = VelocityObstacle::new(s.kind, o.p, s.v_r, o.v_o, o.r, s.tau).unwrap();
        let big_tau = if untruncate { f64::INFINITY } else { s.tau * tau_factor };
        let bigger = [
            VelocityObstacle::new(s.kind, o.p, s.v_r, o.v_o, o.r + dr, s.tau).unwrap(),
            VelocityObstacle::new(s.kind, o.p, s.v_r, o.v_o, o.r, big_tau).unwrap(),
            VelocityObstacle::new(s.kind, o.p, s.v_r, o.v_o, o.r + dr, big_tau).unwrap(),
        ];
        for u in disc_points(s.v_r, 8.0, 400) {
            if small.contains(u) {
                for b in &bigger {
                    prop_assert!(b.contains(u), "{u:?} in the small set but not in {b:?}");
                }
            }
            prop_assert!(small.time_to_collision(u) >= bigger[0].time_to_collision(u) - 1e-9);
        }
    }
}
