//! Reciprocity of IVO and VO between two agents.

use super::*;

// ------------------------------------------------------------------ reciprocity

struct Agent {
    pos: Vec2,
    vel: Vec2,
    goal: Vec2,
}

fn preferred(a: &Agent, speed: f64) -> Vec2 {
    let d = a.goal - a.pos;
    if d.norm() < 1e-9 {
        v(0.0, 0.0)
    } else {
        d / d.norm() * speed.min(d.norm())
    }
}

/// Two agents head-on, both re-selecting by `kind` every step; returns the smallest distance.
fn two_agents(kind_a: ConeKind, kind_b: Option<ConeKind>, offset: f64) -> f64 {
    let r = 4.0;
    let tau = 30.0;
    let dt = 0.2;
    let mut a = Agent {
        pos: v(-60.0, 0.0),
        vel: v(2.0, 0.0),
        goal: v(60.0, 0.0),
    };
    let mut b = Agent {
        pos: v(60.0, offset),
        vel: v(-2.0, 0.0),
        goal: v(-60.0, offset),
    };
    let vcs = Vcs::new(v(0.0, 0.0), 0.0, PI, 0.0, 3.0).unwrap();
    let mut scratch = SelectionScratch::new();
    let mut min_d = f64::INFINITY;
    for _ in 0..800 {
        let choose = |me: &Agent, other: &Agent, kind: ConeKind, scratch: &mut SelectionScratch| {
            let o =
                VelocityObstacle::new(kind, other.pos - me.pos, me.vel, other.vel, r, tau).unwrap();
            safe_velocity(preferred(me, 2.0), &vcs, &[o], scratch)
                .unwrap()
                .velocity
        };
        let va = choose(&a, &b, kind_a, &mut scratch);
        let vb = match kind_b {
            Some(k) => choose(&b, &a, k, &mut scratch),
            None => b.vel, // does not reciprocate: keeps its velocity
        };
        // Segment CPA over the step.
        let (p, w) = (b.pos - a.pos, va - vb);
        min_d = min_d.min(ref_min_dist(p, w, dt));
        a.pos += va * dt;
        b.pos += vb * dt;
        a.vel = va;
        b.vel = vb;
    }
    assert!(
        (a.pos - a.goal).norm() < 1.0,
        "agent A reached its goal: {:?}",
        a.pos
    );
    min_d
}

#[test]
fn reciprocity_ivo_both_sides_avoid() {
    for offset in [0.0, 0.5, -1.5, 3.0] {
        let d = two_agents(ConeKind::Ivo, Some(ConeKind::Ivo), offset);
        // Reciprocal avoidance grazes at r; re-planning in discrete steps may dip a little.
        assert!(d >= 4.0 * 0.97, "offset {offset}: IVO-IVO min distance {d}");
        let d = two_agents(ConeKind::Vo, Some(ConeKind::Vo), offset);
        assert!(d >= 4.0 * 0.97, "offset {offset}: VO-VO min distance {d}");
    }
}

#[test]
fn ivo_against_a_non_reciprocating_ship_is_unsafe_vo_is_safe() {
    // One decision, held constant; the other ship keeps its velocity.
    let r = 4.0;
    let (p, v_r, v_o) = (v(60.0, 1.0), v(2.0, 0.0), v(-2.0, 0.0));
    let vcs = Vcs::new(v(0.0, 0.0), 0.0, PI, 0.0, 3.0).unwrap();
    let mut scratch = SelectionScratch::new();
    let obs = Obs { p, v_o, r };
    let ivo = VelocityObstacle::ivo(p, v_r, v_o, r, f64::INFINITY).unwrap();
    let u_ivo = safe_velocity(v_r, &vcs, &[ivo], &mut scratch).unwrap();
    assert!(u_ivo.intervened && !u_ivo.infeasible);
    let d_ivo = simulate_min_distance(&obs, u_ivo.velocity, 100.0);
    assert!(
        d_ivo < r * 0.9,
        "IVO choice held against a non-reciprocating ship: {d_ivo}"
    );
    let vo = VelocityObstacle::vo(p, v_o, r, f64::INFINITY).unwrap();
    let u_vo = safe_velocity(v_r, &vcs, &[vo], &mut scratch).unwrap();
    let d_vo = simulate_min_distance(&obs, u_vo.velocity, 100.0);
    assert!(d_vo >= r * (1.0 - 1e-7), "VO choice: {d_vo}");
    // And when the other ship does reciprocate (takes the mirrored half), IVO is enough.
    let vb = v_o - (u_ivo.velocity - v_r);
    let d = ref_min_dist(p, u_ivo.velocity - vb, f64::INFINITY);
    assert!(d >= r * (1.0 - 1e-7), "reciprocated IVO: {d}");
}

#[test]
fn ivo_replanning_against_a_non_reciprocating_ship_comes_closer_than_vo() {
    let d_ivo = two_agents(ConeKind::Ivo, None, 1.0);
    let d_vo = two_agents(ConeKind::Vo, None, 1.0);
    assert!(d_vo >= 4.0 * 0.97, "VO vs non-reciprocating: {d_vo}");
    assert!(d_ivo < d_vo, "IVO {d_ivo} vs VO {d_vo}");
}

proptest! {
    #![proptest_config(cfg(2000))]

    /// The observation's leg-free membership test agrees with the full cone, including
    /// overlapping discs, zero radii and zero horizons.
    #[test]
    fn vo_contains_is_the_cones_membership(
        px in -300.0..300.0f64, py in -300.0..300.0f64,
        ox in -10.0..10.0f64, oy in -10.0..10.0f64,
        ux in -10.0..10.0f64, uy in -10.0..10.0f64,
        r in prop_oneof![Just(0.0), 0.0..400.0f64],
        horizon in prop_oneof![Just(0.0), Just(f64::INFINITY), 0.0..500.0f64],
    ) {
        let (p, v_o, u) = (v(px, py), v(ox, oy), v(ux, uy));
        let full = Cone::vo(p, v_o, r, horizon).unwrap().contains(u);
        prop_assert_eq!(Cone::vo_contains(p, v_o, r, horizon, u).unwrap(), full);
    }
}

proptest! {
    #![proptest_config(cfg(300))]

    /// The untimed selection picks the same velocity with the same flags; only the times are
    /// left out.
    #[test]
    fn untimed_selection_is_the_timed_one(s in scene_strategy(), mask in 0u32..64) {
        let rules: Vec<Wedge> = (0..s.obs.len())
            .filter(|i| mask >> i & 1 == 1)
            .map(|i| Wedge::colreg(s.obs[i].p, s.obs[i].v_o).unwrap())
            .collect();
        let (vcs, obstacles) = (crate_vcs(&s), crate_obstacles(&s));
        let mut scratch = SelectionScratch::new();
        let timed = safe_velocity_with_rules(s.command, &vcs, &obstacles, &rules, &mut scratch)
            .unwrap();
        let untimed =
            safe_velocity_with_rules_untimed(s.command, &vcs, &obstacles, &rules, &mut scratch)
                .unwrap();
        prop_assert!(untimed.min_ttc.is_nan() && untimed.min_ttc_command.is_nan());
        let strip = |o: SafeVelocity| SafeVelocity { min_ttc: 0.0, min_ttc_command: 0.0, ..o };
        prop_assert_eq!(strip(untimed), strip(timed));
    }
}
