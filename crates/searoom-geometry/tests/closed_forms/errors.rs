//! Non-finite, negative and degenerate inputs.

use super::*;

#[test]
fn non_finite_and_negative_inputs_are_errors() {
    let nan = f64::NAN;
    let inf = f64::INFINITY;
    assert!(matches!(
        time_to_collision(v(nan, 0.0), v(1.0, 0.0), 1.0),
        Err(GeometryError::NonFinite { name: "p" })
    ));
    assert!(matches!(
        time_to_collision(v(1.0, 0.0), v(inf, 0.0), 1.0),
        Err(GeometryError::NonFinite { name: "v" })
    ));
    assert!(matches!(
        time_to_collision(v(1.0, 0.0), v(1.0, 0.0), -1.0),
        Err(GeometryError::Negative { name: "r", .. })
    ));
    assert!(time_to_collision(v(1.0, 0.0), v(1.0, 0.0), inf).is_err());
    assert!(cpa(v(1.0, nan), v(0.0, 0.0)).is_err());
    assert!(min_distance(v(1.0, 0.0), v(0.0, 0.0), nan).is_err());
    assert!(min_distance(v(1.0, 0.0), v(0.0, 0.0), -1.0).is_err());
    assert!(min_distance(v(1.0, 0.0), v(0.0, 0.0), inf).is_ok());
    // Pushed cones: every input checked and named (a VO's `v_r` too); inputs within the bound
    // whose magnitudes add up beyond it are still valid, finite ones beyond it are not.
    for kind in [ConeKind::Vo, ConeKind::Ivo, ConeKind::Hivo] {
        let build = |p, v_r, v_o, r, h| {
            let mut out = Vec::new();
            let pushed = VelocityObstacle::push_new(&mut out, kind, p, v_r, v_o, r, h);
            assert_eq!(pushed.is_ok(), out.len() == 1);
            pushed
        };
        let (p, u, o) = (v(100.0, 0.0), v(1.0, 0.0), v(-1.0, 0.0));
        assert!(build(p, u, o, 10.0, inf).is_ok());
        let m = searoom_geometry::MAX_MAGNITUDE;
        let big = v(m, -m);
        assert!(build(big, big, big, m, 60.0).is_ok(), "{kind:?}: large sum");
        assert!(matches!(
            build(v(1e308, 0.0), u, o, 10.0, 60.0),
            Err(GeometryError::TooLarge { name: "p", .. })
        ));
        assert!(matches!(
            build(p, u, o, 10.0, 1e13),
            Err(GeometryError::TooLarge {
                name: "horizon",
                ..
            })
        ));
        assert!(matches!(
            build(v(nan, 0.0), u, o, 10.0, 60.0),
            Err(GeometryError::NonFinite { name: "p" })
        ));
        assert!(matches!(
            build(p, u, v(0.0, inf), 10.0, 60.0),
            Err(GeometryError::NonFinite { name: "v_o" })
        ));
        assert!(matches!(
            build(p, v(nan, 0.0), o, 10.0, 60.0),
            Err(GeometryError::NonFinite { name: "v_r" })
        ));
        assert!(matches!(
            build(p, u, o, -1.0, 60.0),
            Err(GeometryError::Negative { name: "r", .. })
        ));
        assert!(build(p, u, o, nan, 60.0).is_err());
        assert!(build(p, u, o, 10.0, nan).is_err());
        assert!(build(p, u, o, 10.0, -1.0).is_err());
    }
    assert!(Cone::rcc(v(1.0, 0.0), nan, 1.0).is_err());
    assert!(Cone::rcc(v(1.0, 0.0), 1.0, nan).is_err());
    assert!(matches!(
        Cone::rcc(v(1.0, 0.0), 1.0, -2.0),
        Err(GeometryError::Negative {
            name: "horizon",
            ..
        })
    ));
    assert!(Cone::vo(v(10.0, 0.0), v(nan, 0.0), 1.0, 1.0).is_err());
    assert!(Cone::ivo(v(10.0, 0.0), v(0.0, inf), v(0.0, 0.0), 1.0, 1.0).is_err());
    assert!(Hivo::new(v(inf, 0.0), v(0.0, 0.0), v(0.0, 0.0), 1.0, 1.0).is_err());
    let vcs = Vcs::new(v(0.0, 0.0), 0.0, 1.0, 0.0, 2.0).unwrap();
    let mut s = SelectionScratch::new();
    assert!(matches!(
        safe_velocity(v(nan, 0.0), &vcs, &[], &mut s),
        Err(GeometryError::NonFinite { name: "command" })
    ));
    // Display is informative.
    let e = Cone::rcc(v(1.0, 0.0), -1.0, 1.0).unwrap_err();
    assert!(e.to_string().contains('r') && e.to_string().contains("-1"));
}

#[test]
fn degenerate_ttc_and_cpa() {
    // Overlap, touching, p = 0, v = 0, r = 0.
    assert_eq!(
        time_to_collision(v(1.0, 0.0), v(-5.0, 0.0), 2.0).unwrap(),
        0.0
    );
    assert_eq!(
        time_to_collision(v(2.0, 0.0), v(1.0, 0.0), 2.0).unwrap(),
        0.0
    );
    assert_eq!(
        time_to_collision(v(0.0, 0.0), v(0.0, 0.0), 2.0).unwrap(),
        0.0
    );
    assert!(
        time_to_collision(v(5.0, 0.0), v(0.0, 0.0), 2.0)
            .unwrap()
            .is_infinite()
    );
    assert!(close(
        time_to_collision(v(5.0, 0.0), v(1.0, 0.0), 0.0).unwrap(),
        5.0,
        1e-12
    ));
    assert!(
        time_to_collision(v(5.0, 0.0), v(1.0, 0.1), 0.0)
            .unwrap()
            .is_infinite()
    );
    let c = cpa(v(0.0, 0.0), v(0.0, 0.0)).unwrap();
    assert_eq!((c.tcpa, c.dcpa), (0.0, 0.0));
    let c = cpa(v(0.0, 0.0), v(1.0, 0.0)).unwrap();
    assert_eq!((c.tcpa, c.dcpa), (0.0, 0.0));
    // Tiny relative speed: treated as zero, no blow-up.
    let c = cpa(v(3.0, 4.0), v(1e-12, 0.0)).unwrap();
    assert!(c.tcpa.is_finite() && close(c.dcpa, 5.0, 1e-9));
}

#[test]
fn degenerate_cones() {
    let probes = [
        v(0.0, 0.0),
        v(1.0, 0.0),
        v(-1.0, 0.0),
        v(0.0, 1.0),
        v(3.0, -2.0),
    ];
    // Overlap: a half-plane of closing velocities; separating and tangential are allowed.
    let c = Cone::vo(v(1.0, 0.0), v(0.0, 0.0), 2.0, 5.0).unwrap();
    assert!(c.is_overlap() && c.left_leg().is_none() && c.half_angle().is_none());
    assert!(c.cutoff().is_none());
    assert!(c.contains(v(1.0, 0.0)) && !c.contains(v(-1.0, 0.0)) && !c.contains(v(0.0, 1.0)));
    assert_eq!(c.time_to_collision(v(1.0, 0.0)), 0.0);
    assert!(c.time_to_collision(v(-1.0, 0.0)).is_infinite());
    // Touching (to rounding): a half-plane too, not a 90-degree cone with a vanishing tangent.
    for p in [v(2.0, 0.0), v(2.0 + 1e-14, 0.0)] {
        let c = Cone::vo(p, v(0.0, 0.0), 2.0, 5.0).unwrap();
        assert!(c.is_overlap(), "{p:?}");
        assert!(c.contains(v(1.0, 1e-3)) && !c.contains(v(-1e-3, 1.0)));
    }
    // p = 0: every motion separates, nothing is forbidden.
    let c = Cone::vo(v(0.0, 0.0), v(0.0, 0.0), 2.0, 5.0).unwrap();
    assert!(probes.iter().all(|&u| !c.contains(u)) && c.is_empty());
    // r = 0: a point obstacle, nothing strictly penetrates.
    let c = Cone::vo(v(5.0, 0.0), v(0.0, 0.0), 0.0, 5.0).unwrap();
    assert!(probes.iter().all(|&u| !c.contains(u)) && c.is_empty());
    // tau = 0: nothing is forbidden, but the geometry (legs, TTC) is still reported.
    let c = Cone::vo(v(10.0, 0.0), v(0.0, 0.0), 2.0, 0.0).unwrap();
    assert!(probes.iter().all(|&u| !c.contains(u)) && c.is_empty());
    assert!(c.left_leg().is_some() && c.cutoff().is_none());
    assert!(close(c.time_to_collision(v(2.0, 0.0)), 4.0, 1e-12));
    // tau = inf: untruncated; a very slow closing velocity is still forbidden.
    let c = Cone::vo(v(10.0, 0.0), v(0.0, 0.0), 2.0, f64::INFINITY).unwrap();
    assert!(c.contains(v(1e-6, 0.0)) && !c.contains(v(0.0, 0.0)));
    for c in [
        Cone::vo(v(1.0, 0.0), v(0.0, 0.0), 2.0, 5.0).unwrap(),
        Cone::vo(v(0.0, 0.0), v(0.0, 0.0), 2.0, 5.0).unwrap(),
        Cone::vo(v(5.0, 0.0), v(0.0, 0.0), 0.0, 0.0).unwrap(),
    ] {
        for u in probes {
            let t = c.time_to_collision(u);
            assert!(!t.is_nan() && t >= 0.0);
        }
    }
}

#[test]
fn with_horizon_retruncates() {
    let c = Cone::vo(v(10.0, 0.0), v(0.0, 0.0), 2.0, f64::INFINITY).unwrap();
    let t = c.with_horizon(2.0).unwrap();
    assert!(!t.contains(v(3.5, 0.0)) && t.contains(v(4.5, 0.0)));
    assert!(c.with_horizon(f64::NAN).is_err());
}
