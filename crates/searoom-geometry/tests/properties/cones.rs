//! Cone membership against the reference distance and simulation.

use super::*;

// ------------------------------------------------------------------ (1) TTC vs. min distance

proptest! {
    #![proptest_config(cfg(1000))]

    #[test]
    fn p1_ttc_beyond_horizon_means_clear(
        px in -100.0..100.0f64, py in -100.0..100.0f64,
        vx in -10.0..10.0f64, vy in -10.0..10.0f64,
        r in 0.1..40.0f64, tau in 0.1..100.0f64,
    ) {
        let p = v(px, py);
        prop_assume!(p.norm() > r * 1.001);
        let w = v(vx, vy);
        let ttc = time_to_collision(p, w, r).unwrap();
        // Brute force: dense sampling and the per-segment analytic minimum.
        let steps = 2000;
        let dt = tau / steps as f64;
        let mut brute = f64::INFINITY;
        for k in 0..steps {
            let q = p - w * (k as f64 * dt);
            brute = brute.min(q.norm()).min(ref_min_dist(q, w, dt));
        }
        let analytic = min_distance(p, w, tau).unwrap();
        prop_assert!((analytic - brute).abs() <= 1e-9 * (1.0 + p.norm()), "{analytic} vs {brute}");
        if ttc > tau {
            prop_assert!(analytic >= r - 1e-9 * (1.0 + p.norm()), "ttc {ttc} > tau {tau} but min {analytic} < r {r}");
        } else {
            // ... and conversely the collision happens within the horizon.
            prop_assert!(analytic <= r + 1e-9 * (1.0 + p.norm()));
            let at = (p - w * ttc).norm();
            prop_assert!((at - r).abs() <= 1e-7 * (1.0 + p.norm()), "|p - ttc v| = {at} != r");
        }
    }

    #[test]
    fn p1_leg_grazes_at_r(
        px in -100.0..100.0f64, py in -100.0..100.0f64,
        r in 0.1..40.0f64, s in 0.01..20.0f64, left in any::<bool>(),
    ) {
        let p = v(px, py);
        prop_assume!(p.norm() > r * 1.001);
        let c = Cone::rcc(p, r, f64::INFINITY).unwrap();
        let leg = if left { c.left_leg().unwrap() } else { c.right_leg().unwrap() };
        let w = leg * s;
        let m = min_distance(p, w, f64::INFINITY).unwrap();
        prop_assert!((m - r).abs() <= 1e-9 * (1.0 + p.norm()), "{m} vs {r}");
        prop_assert!((ref_min_dist(p, w, f64::INFINITY) - r).abs() <= 1e-9 * (1.0 + p.norm()));
        prop_assert!(!c.contains(w));
        // The leg is on the correct side of the line of sight.
        let side = p.x * leg.y - p.y * leg.x;
        let correct_side = if left { side > 0.0 } else { side < 0.0 };
        prop_assert!(correct_side);
        // Turning the leg a hair inwards enters the cone, outwards leaves it.
        let inward = if left { rot(-1e-6, w) } else { rot(1e-6, w) };
        let outward = if left { rot(1e-6, w) } else { rot(-1e-6, w) };
        prop_assert!(c.contains(inward) && !c.contains(outward));
    }
}

// ------------------------------------------------------------------ (2) held-constant safety

proptest! {
    #![proptest_config(cfg(600))]

    #[test]
    fn p2_held_constant_output_is_safe(s in vo_scene_strategy()) {
        let out = select(&s, s.command);
        prop_assume!(!out.infeasible);
        for o in &s.obs {
            // Untruncated: long enough to pass every CPA in these scenes.
            let t_end = if s.tau.is_finite() { s.tau } else { 2000.0 };
            let d = simulate_min_distance(o, out.velocity, t_end);
            prop_assert!(d >= o.r * (1.0 - 1e-7) - 1e-7, "min distance {d} < r {} for {o:?}, out {out:?}", o.r);
        }
    }
}
