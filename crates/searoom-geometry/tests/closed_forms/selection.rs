//! Safe-velocity selection and may_reach by hand.

use super::*;

#[test]
fn selection_by_hand() {
    // Stationary obstacle 100 m north, r = 50: VO half-angle 30 deg about north. Own ship
    // commands 5 m/s north; the VCS is the full disc of radius 6 m/s.
    let vcs = Vcs::new(v(0.0, 0.0), FRAC_PI_2, PI, 0.0, 6.0).unwrap();
    let obs = [VelocityObstacle::vo(v(0.0, 100.0), v(0.0, 0.0), 50.0, f64::INFINITY).unwrap()];
    let mut s = SelectionScratch::new();
    let out = safe_velocity(v(0.0, 5.0), &vcs, &obs, &mut s).unwrap();
    // Nearest point on a leg: distance 5 sin 30 = 2.5.
    assert!(out.intervened && !out.infeasible && out.command_admissible);
    assert!(close(out.correction, 2.5, 1e-9), "{out:?}");
    assert!(close(out.velocity.norm(), 5.0 * (FRAC_PI_6).cos(), 1e-9));
    assert_eq!(out.min_ttc_command, 10.0);
    // On the leg the ships only graze: no penetration, so no time to collision (the free
    // function reports the touching time l / |u| = 86.60 / 4.330 = 20 s).
    assert!(out.min_ttc.is_infinite(), "{}", out.min_ttc);
    let touch = time_to_collision(v(0.0, 100.0), out.velocity, 50.0).unwrap();
    assert!(close(touch, 20.0, 1e-6), "{touch}");
    assert!(obs[0].time_to_collision(out.velocity).is_infinite());
    // A command outside the cone passes unchanged.
    let out = safe_velocity(v(4.0, 1.0), &vcs, &obs, &mut s).unwrap();
    assert!(!out.intervened && out.velocity == v(4.0, 1.0) && out.correction == 0.0);
    // Command outside the VCS and safe: projected onto the VCS.
    let out = safe_velocity(v(-10.0, 0.0), &vcs, &obs, &mut s).unwrap();
    assert!(!out.command_admissible && (out.velocity - v(-6.0, 0.0)).norm() < 1e-9);
}

#[test]
fn selection_overlap_pushes_apart() {
    // Already overlapping a ship 3 m east (r = 5); it moves north at 1 m/s.
    let vcs = Vcs::new(v(0.0, 0.0), 0.0, PI, 0.0, 4.0).unwrap();
    let p = v(3.0, 0.0);
    let v_o = v(0.0, 1.0);
    let obs = [VelocityObstacle::vo(p, v_o, 5.0, 10.0).unwrap()];
    let mut s = SelectionScratch::new();
    let out = safe_velocity(v(3.0, 0.0), &vcs, &obs, &mut s).unwrap();
    assert!(!out.infeasible && out.intervened);
    assert!((out.velocity - v_o).dot(&p) <= 1e-9, "{out:?}");
    // The nearest non-closing velocity: relative velocity tangential, u = (0, anything).
    assert!(close(out.velocity.x, 0.0, 1e-9), "{out:?}");
}

#[test]
fn selection_infeasible_maximises_ttc() {
    // A fast ship dead ahead closing at 10 m/s; own ship limited to a narrow sector at 1-2 m/s.
    let vcs = Vcs::new(v(0.0, 0.0), 0.0, 0.1, 1.0, 2.0).unwrap();
    let obs = [VelocityObstacle::vo(v(200.0, 0.0), v(-10.0, 0.0), 50.0, 60.0).unwrap()];
    let mut s = SelectionScratch::new();
    let out = safe_velocity(v(2.0, 0.0), &vcs, &obs, &mut s).unwrap();
    assert!(out.infeasible, "{out:?}");
    assert!(vcs.contains(out.velocity));
    assert!(out.min_ttc.is_finite() && !out.velocity.x.is_nan());
    // The largest TTC in this VCS: slowest speed, widest heading. Check against a fine grid.
    let mut best = 0.0f64;
    for u in vcs.grid(200, 200) {
        best = best.max(obs[0].time_to_collision(u));
    }
    assert!(
        out.min_ttc >= best * (1.0 - 1e-6),
        "{} < {best}",
        out.min_ttc
    );
}

#[test]
fn scratch_stops_growing_after_warm_up() {
    // The selection's only allocations are its scratch buffers; once warm, they keep their size
    // whatever the scene (intervening, passing, infeasible with the bisection fallback).
    let v_r = v(0.0, 5.0);
    let mut scenes = Vec::new();
    for kind in [ConeKind::Vo, ConeKind::Ivo, ConeKind::Hivo] {
        let obstacles: Vec<_> = (0..12)
            .map(|i| {
                let a = FRAC_PI_2 + 0.35 * (i as f64 - 6.0);
                let p = v(a.cos(), a.sin()) * (200.0 + 40.0 * i as f64);
                let v_o = v(-a.cos(), -a.sin()) * 2.0;
                VelocityObstacle::new(kind, p, v_r, v_o, 30.0, 120.0).unwrap()
            })
            .collect();
        scenes.push((
            Vcs::new(v(0.0, 0.0), FRAC_PI_2, PI, 0.0, 6.0).unwrap(),
            obstacles.clone(),
        ));
        scenes.push((
            Vcs::new(v(0.0, 0.0), FRAC_PI_2, 0.05, 4.9, 5.0).unwrap(),
            obstacles,
        ));
    }
    let mut scratch = SelectionScratch::new();
    let run = |scratch: &mut SelectionScratch| {
        let mut infeasible = 0;
        for (vcs, obstacles) in &scenes {
            for command in [v_r, v(1.0, 4.0), v(-3.0, 3.0)] {
                infeasible += safe_velocity(command, vcs, obstacles, scratch)
                    .unwrap()
                    .infeasible as usize;
            }
        }
        infeasible
    };
    assert!(
        run(&mut scratch) > 0,
        "the scenes must exercise the fallback too"
    );
    let warm = scratch.capacity();
    assert!(warm > 0);
    for _ in 0..3 {
        run(&mut scratch);
        assert_eq!(scratch.capacity(), warm);
    }
}

#[test]
fn hivo_halves_are_the_vo_and_the_ivo() {
    // Hivo::new shares the shape between its cones; each must equal the cone built alone.
    let mut k = 0u32;
    for &(px, py) in &[
        (100.0, 0.0),
        (-30.0, 40.0),
        (3.0, 4.0),
        (0.5, 0.2),
        (0.0, 0.0),
    ] {
        for &r in &[0.0, 1.0, 5.0, 60.0] {
            for &horizon in &[0.0, 10.0, f64::INFINITY] {
                k += 1;
                let p = Vec2::new(px, py);
                let v_r = Vec2::new(1.0 + 0.1 * k as f64, -2.0);
                let v_o = Vec2::new(-0.5, 0.25 * k as f64);
                let h = Hivo::new(p, v_r, v_o, r, horizon).unwrap();
                assert_eq!(h.vo, Cone::vo(p, v_o, r, horizon).unwrap());
                assert_eq!(h.ivo(), Cone::ivo(p, v_r, v_o, r, horizon).unwrap());
            }
        }
    }
    let bad = Vec2::new(f64::NAN, 0.0);
    assert!(Hivo::new(Vec2::new(5.0, 0.0), bad, Vec2::zeros(), 1.0, 10.0).is_err());
}

#[test]
fn may_reach_closed_forms() {
    let own = v(3.0, 0.0);
    // Own ship at `own`, a moored obstacle at `p`.
    let reach = |kind, p, r, horizon, c, rad| {
        VelocityObstacle::may_reach(kind, p, own, v(0.0, 0.0), r, horizon, c, rad)
    };
    let (vo, ivo, hivo) = (ConeKind::Vo, ConeKind::Ivo, ConeKind::Hivo);
    // A moored ship 900 m dead ahead, r = 30: every VCS velocity points into the cone, but
    // within 120 s only relative speeds of 870 / 120 = 7.25 m/s or more reach it. The VCS
    // disc (centre (3, 0), radius 1) has speeds of 4 m/s at most.
    let ahead = v(900.0, 0.0);
    assert!(!reach(vo, ahead, 30.0, 120.0, own, 1.0));
    assert!(reach(vo, ahead, 30.0, f64::INFINITY, own, 1.0));
    // Radius 4.3 reaches 7.3 m/s: just inside the bound.
    assert!(reach(vo, ahead, 30.0, 120.0, own, 4.3));
    // The IVO's speeds are halved: 3.625 m/s from its apex (1.5, 0), which the disc reaches
    // from radius 2.125.
    assert!(reach(ivo, ahead, 30.0, 120.0, own, 2.2));
    assert!(!reach(ivo, ahead, 30.0, 120.0, own, 2.0));
    // Abeam at 900 m: the cone's half-angle is asin(30 / 900), so the disc centre (3, 0) is
    // 3 sin(90 deg - 1.91 deg) = 2.998 m/s from it.
    let abeam = v(0.0, 900.0);
    assert!(!reach(vo, abeam, 30.0, f64::INFINITY, own, 2.99));
    assert!(reach(vo, abeam, 30.0, f64::INFINITY, own, 3.0));
    // The HIVO reaches when either half does.
    assert!(reach(hivo, ahead, 30.0, 120.0, own, 4.3));
    assert!(!reach(hivo, ahead, 30.0, 120.0, own, 2.0));
    assert!(!reach(hivo, abeam, 30.0, f64::INFINITY, own, 1.0));
    // Overlapping discs: the closing half-plane (u . p > 0) is 5 m/s from the centre (-5, 0).
    let close = v(10.0, 0.0);
    assert!(!reach(vo, close, 20.0, 120.0, v(-5.0, 0.0), 4.9));
    assert!(reach(vo, close, 20.0, 120.0, v(-5.0, 0.0), 5.0));
    assert!(reach(vo, close, 20.0, 120.0, v(0.5, 0.0), 0.1));
    // Nothing is forbidden by a point obstacle or at a zero horizon.
    assert!(!reach(vo, ahead, 0.0, 120.0, own, 100.0));
    assert!(!reach(vo, ahead, 30.0, 0.0, own, 100.0));
    // Invalid inputs are left to the constructor to report.
    assert!(reach(vo, v(f64::NAN, 0.0), 30.0, 120.0, own, 1.0));
    assert!(reach(vo, ahead, -1.0, 120.0, own, 1.0));
}
