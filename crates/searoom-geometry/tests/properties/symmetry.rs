//! Invariance under rotation, mirroring and degenerate scenes.

use super::*;

// ------------------------------------------------------------------ (6) equivariance

/// Transforms a scene's velocities and positions by a linear isometry `f` (and the heading by
/// `fh`), optionally shifting every velocity by `shift` (a uniform current).
fn transform(s: &Scene, f: impl Fn(Vec2) -> Vec2, fh: impl Fn(f64) -> f64, shift: Vec2) -> Scene {
    Scene {
        v_r: f(s.v_r) + shift,
        obs: s
            .obs
            .iter()
            .map(|o| Obs {
                p: f(o.p),
                v_o: f(o.v_o) + shift,
                r: o.r,
            })
            .collect(),
        center: f(s.center) + shift,
        heading: fh(s.heading),
        command: f(s.command) + shift,
        ..s.clone()
    }
}

/// Whether `u` is at least `m` (relative) away from every cone boundary of the scene.
fn clear_of_boundaries(s: &Scene, u: Vec2, m: f64) -> bool {
    s.obs.iter().all(|o| {
        let dd = depth(s, o, u).abs() > m * (1.0 + o.p.norm());
        let los = if s.kind == ConeKind::Hivo {
            let w = u - o.v_o;
            wrap(w.y.atan2(w.x) - o.p.y.atan2(o.p.x)).abs() > m
        } else {
            true
        };
        dd && los
    })
}

proptest! {
    #![proptest_config(cfg(300))]

    #[test]
    fn p6_rotation_translation_equivariance(
        s in scene_strategy(),
        angle in -PI..PI,
        shift in (-3.0..3.0f64, -3.0..3.0f64),
        offset in (-1e4..1e4f64, -1e4..1e4f64),
    ) {
        let shift = v(shift.0, shift.1);
        let t = transform(&s, |u| rot(angle, u), |h| h + angle, shift);
        // Translating both ships' positions leaves the relative position unchanged.
        let off = v(offset.0, offset.1);
        for o in &s.obs {
            let (p_rel, v_rel) = relative(off, s.v_r, off + o.p, o.v_o);
            prop_assert!((p_rel - o.p).norm() < 1e-9 * (1.0 + off.norm()));
            prop_assert_eq!(v_rel, s.v_r - o.v_o);
        }
        // Membership.
        let (a, b) = (crate_obstacles(&s), crate_obstacles(&t));
        for u in disc_points(s.v_r, 8.0, 300) {
            if !clear_of_boundaries(&s, u, 1e-6) {
                continue;
            }
            let ut = rot(angle, u) + shift;
            for (oa, ob) in a.iter().zip(&b) {
                prop_assert_eq!(oa.contains(u), ob.contains(ut), "u {:?}", u);
            }
        }
        // Selection: same correction; the output maps over unless a near-tie picked another,
        // equally near point.
        let (oa, ob) = (select(&s, s.command), select(&t, t.command));
        let tol = 1e-6 * scale(&s);
        prop_assert_eq!(oa.infeasible, ob.infeasible);
        if !oa.infeasible {
            prop_assert!((oa.correction - ob.correction).abs() <= tol, "{oa:?} vs {ob:?}");
            prop_assert!(out_safe(&t, ob.velocity, 1e-7));
        } else {
            prop_assert!((oa.min_ttc - ob.min_ttc).abs() <= 1e-5 * (1.0 + oa.min_ttc.min(1e6)) || (oa.min_ttc.is_infinite() && ob.min_ttc.is_infinite()));
        }
    }

    #[test]
    fn p6_mirror_symmetry(s in scene_strategy()) {
        let m = transform(&s, mirror, |h| -h, v(0.0, 0.0));
        let (a, b) = (crate_obstacles(&s), crate_obstacles(&m));
        for u in disc_points(s.v_r, 8.0, 300) {
            if !clear_of_boundaries(&s, u, 1e-6) {
                continue;
            }
            for (oa, ob) in a.iter().zip(&b) {
                prop_assert_eq!(oa.contains(u), ob.contains(mirror(u)));
            }
        }
        let (oa, ob) = (select(&s, s.command), select(&m, m.command));
        prop_assert_eq!(oa.infeasible, ob.infeasible);
        if !oa.infeasible {
            prop_assert!((oa.correction - ob.correction).abs() <= 1e-6 * scale(&s), "{oa:?} vs {ob:?}");
            prop_assert!(out_safe(&m, ob.velocity, 1e-7));
        }
    }
}

#[test]
fn p6_head_on_is_mirror_symmetric() {
    // Exactly symmetric head-on: the two legs tie. Mirrored scenes must give mirrored outputs
    // (a sign error in one branch, as in public HRVO code, breaks this).
    for kind in [ConeKind::Vo, ConeKind::Ivo, ConeKind::Hivo] {
        let s = Scene {
            kind,
            tau: 60.0,
            v_r: v(3.0, 0.4),
            obs: vec![Obs {
                p: v(100.0, 8.0),
                v_o: v(-2.0, 0.0),
                r: 20.0,
            }],
            center: v(0.0, 0.0),
            heading: 0.0,
            half_width: 1.0,
            lo: 0.0,
            hi: 5.0,
            command: v(3.0, 0.4),
        };
        let m = transform(&s, mirror, |h| -h, v(0.0, 0.0));
        let (a, b) = (select(&s, s.command), select(&m, m.command));
        assert!(a.intervened, "{kind:?}: {a:?}");
        assert!(
            (mirror(a.velocity) - b.velocity).norm() < 1e-9,
            "{kind:?}: {a:?} vs {b:?}"
        );
    }
}

// ------------------------------------------------------------------ (8) degenerate inputs

proptest! {
    #![proptest_config(cfg(400))]

    #[test]
    fn p8_degenerate_inputs_defined(
        xs in prop::collection::vec(0.0..1.0f64, 64),
        k in 0usize..3,
        n in 1usize..=4,
    ) {
        let s = degenerate_scene(&xs, kind_of(k), n);
        let out = select(&s, s.command);
        let sc = scale(&s);
        prop_assert!(out.velocity.x.is_finite() && out.velocity.y.is_finite(), "{out:?}");
        prop_assert!(out.correction.is_finite() && !out.min_ttc.is_nan() && !out.min_ttc_command.is_nan());
        prop_assert!(out.min_ttc >= 0.0);
        prop_assert!(ref_admissible(&s, out.velocity, 1e-7 * sc), "not admissible: {out:?}");
        for o in crate_obstacles(&s) {
            let t = o.time_to_collision(s.command);
            prop_assert!(!t.is_nan() && t >= 0.0);
        }
        let grid = ref_grid(&s, 120);
        let any_safe = grid.iter().any(|&u| ref_safe(&s, u, 1e-6 * sc));
        if out.infeasible {
            prop_assert!(!any_safe, "flagged infeasible but the grid has a safe velocity");
            // Least bad: no grid velocity has a clearly larger minimum TTC.
            let best = grid.iter().map(|&u| min_ttc(&s, u)).fold(0.0f64, f64::max);
            let got = min_ttc(&s, out.velocity);
            prop_assert!(got >= best * (1.0 - 1e-5) - 1e-9, "min ttc {got} < grid's {best}: {out:?} {s:?} {:?}", s.obs.iter().map(|o| ttc_of(&s, o, out.velocity)).collect::<Vec<_>>());
        } else {
            prop_assert!(out_safe(&s, out.velocity, 1e-7), "output not safe: {out:?} {s:?} {:?}", s.obs.iter().map(|o| (depth(&s, o, out.velocity), hivo_kind(&s, o, out.velocity))).collect::<Vec<_>>());
            // Overlapping obstacles: the output does not close the distance.
            for o in &s.obs {
                if o.p.norm() > 0.0 && touching_or_overlapping(o.p, o.r) && s.tau > 0.0 && o.r > 0.0 {
                    let u = out.velocity;
                    let closing = |k: ConeKind| {
                        let w = rel_vel(k, &s, o, u);
                        w.dot(&o.p) > 1e-7 * (1.0 + o.p.norm()) * (1.0 + w.norm())
                    };
                    let ok = match s.kind {
                        ConeKind::Hivo => {
                            let on_los = on_line_of_sight(o, u, 1e-7);
                            !closing(hivo_kind(&s, o, u))
                                || (on_los && (!closing(ConeKind::Vo) || !closing(ConeKind::Ivo)))
                        }
                        k => !closing(k),
                    };
                    prop_assert!(ok, "closing on an overlapping ship: {out:?} {s:?}");
                }
            }
        }
    }

    #[test]
    fn p8_infeasible_maximises_min_ttc(
        xs in prop::collection::vec(0.0..1.0f64, 64),
        k in 0usize..3,
        n in 1usize..=6,
    ) {
        // Narrow, slow VCS and big, fast traffic aimed at own ship: often infeasible.
        let mut s = build_scene(&xs, kind_of(k), n, xs[62] < 0.7);
        s.half_width = s.half_width.min(0.3);
        s.lo = 0.5;
        s.hi = 1.5;
        for o in s.obs.iter_mut() {
            o.r *= 3.0;
            o.v_o = -o.p / o.p.norm() * 5.0;
            o.p = o.p / o.p.norm() * (o.r + 100.0);
        }
        let out = select(&s, s.command);
        let sc = scale(&s);
        prop_assert!(ref_admissible(&s, out.velocity, 1e-7 * sc));
        let grid = ref_grid(&s, 200);
        if out.infeasible {
            prop_assert!(!grid.iter().any(|&u| ref_safe(&s, u, 1e-6 * sc)));
            let best = grid.iter().map(|&u| min_ttc(&s, u)).fold(0.0f64, f64::max);
            let got = min_ttc(&s, out.velocity);
            prop_assert!(got >= best * (1.0 - 1e-5), "min ttc {got} < grid's {best}: {out:?} {s:?} {:?}", grid.iter().copied().max_by(|a, b| min_ttc(&s, *a).total_cmp(&min_ttc(&s, *b))));
            prop_assert!((got - out.min_ttc).abs() <= 1e-6 * (1.0 + got), "reported {} vs {got}", out.min_ttc);
        } else {
            prop_assert!(out_safe(&s, out.velocity, 1e-7), "{out:?} {s:?} {:?}", s.obs.iter().map(|o| (depth(&s, o, out.velocity), ttc_of(&s, o, out.velocity))).collect::<Vec<_>>());
        }
    }
}
