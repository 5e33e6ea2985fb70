//! Cone legs, truncation, VO and IVO as the equations write them.

use super::*;

#[test]
fn legs_and_half_angle() {
    let c = Cone::rcc(v(10.0, 0.0), 5.0, f64::INFINITY).unwrap();
    assert!(close(c.half_angle().unwrap(), FRAC_PI_6, 1e-12));
    let l = c.left_leg().unwrap();
    let r = c.right_leg().unwrap();
    assert!(
        close(l.x, 0.8660254, 1e-7) && close(l.y, 0.5, 1e-12),
        "{l:?}"
    );
    assert!(
        close(r.x, 0.8660254, 1e-7) && close(r.y, -0.5, 1e-12),
        "{r:?}"
    );
    assert_eq!(c.apex(), v(0.0, 0.0));
    assert_eq!(c.relative_position(), v(10.0, 0.0));
    assert_eq!(c.radius(), 5.0);
    assert!(c.horizon().is_infinite());
    assert!(c.cutoff().is_none());
}

#[test]
fn legs_rotate_with_p() {
    // Obstacle due north: the left leg is counter-clockwise of north, i.e. towards west.
    let c = Cone::rcc(v(0.0, 10.0), 5.0, f64::INFINITY).unwrap();
    let l = c.left_leg().unwrap();
    let r = c.right_leg().unwrap();
    assert!(
        close(l.x, -0.5, 1e-12) && close(l.y, 0.8660254, 1e-7),
        "{l:?}"
    );
    assert!(
        close(r.x, 0.5, 1e-12) && close(r.y, 0.8660254, 1e-7),
        "{r:?}"
    );
}

#[test]
fn legs_graze_at_distance_r() {
    let p = v(7.0, -3.0);
    let c = Cone::rcc(p, 2.5, f64::INFINITY).unwrap();
    for leg in [c.left_leg().unwrap(), c.right_leg().unwrap()] {
        assert!(close(leg.norm(), 1.0, 1e-12));
        let d = min_distance(p, leg * 3.0, f64::INFINITY).unwrap();
        assert!(close(d, 2.5, 1e-9), "leg grazes at {d}");
        assert!(!c.contains(leg * 3.0), "the leg itself is allowed");
    }
}

#[test]
fn cone_points_at_the_neighbour() {
    // Regression for a reversed `position - other.position`: a VO of an obstacle due east must
    // contain eastward velocities and no westward ones.
    let vo = Cone::vo(v(100.0, 0.0), v(0.0, 0.0), 10.0, f64::INFINITY).unwrap();
    assert!(vo.contains(v(1.0, 0.0)));
    assert!(vo.contains(v(5.0, 0.3)));
    assert!(!vo.contains(v(-1.0, 0.0)));
    assert!(!vo.contains(v(0.0, 1.0)));
    let ivo = Cone::ivo(v(100.0, 0.0), v(0.0, 0.0), v(0.0, 0.0), 10.0, f64::INFINITY).unwrap();
    assert!(ivo.contains(v(1.0, 0.0)) && !ivo.contains(v(-1.0, 0.0)));
    // Moving obstacle: the VO is shifted to its velocity, still pointing east from there.
    let vo = Cone::vo(v(100.0, 0.0), v(0.0, 3.0), 10.0, f64::INFINITY).unwrap();
    assert_eq!(vo.apex(), v(0.0, 3.0));
    assert!(vo.contains(v(2.0, 3.0)) && !vo.contains(v(2.0, 0.0)) && !vo.contains(v(-2.0, 3.0)));
}

#[test]
fn truncation_example() {
    let c = Cone::rcc(v(10.0, 0.0), 2.0, 2.0).unwrap();
    assert!(close(
        time_to_collision(v(10.0, 0.0), v(4.5, 0.0), 2.0).unwrap(),
        16.0 / 9.0,
        1e-12
    ));
    assert!(close(
        time_to_collision(v(10.0, 0.0), v(3.5, 0.0), 2.0).unwrap(),
        16.0 / 7.0,
        1e-12
    ));
    assert!(c.contains(v(4.5, 0.0)), "ttc 1.778 s < tau: forbidden");
    assert!(!c.contains(v(3.5, 0.0)), "ttc 2.286 s > tau: allowed");
    assert!(close(c.time_to_collision(v(4.5, 0.0)), 1.7777778, 1e-6));
    let (centre, radius) = c.cutoff().unwrap();
    assert!((centre - v(5.0, 0.0)).norm() < 1e-12 && close(radius, 1.0, 1e-12));
    // The cut-off disc's near edge is the boundary: ttc exactly tau.
    assert!(!c.contains(v(4.0, 0.0)) && c.contains(v(4.0001, 0.0)));
    // Without truncation the slow velocity is forbidden too.
    let full = Cone::rcc(v(10.0, 0.0), 2.0, f64::INFINITY).unwrap();
    assert!(full.contains(v(3.5, 0.0)) && full.contains(v(0.1, 0.0)));
}

#[test]
fn ivo_truncation_sits_at_twice_tau() {
    // IVO = {u | 2u - v_r - v_o in RCC^tau}: with v_r = v_o = 0, u is forbidden iff 2u has
    // ttc <= tau, i.e. u has ttc <= 2 tau. Cut-off disc: centre p / (2 tau), radius r / (2 tau).
    let (p, r, tau) = (v(10.0, 0.0), 2.0, 2.0);
    let ivo = Cone::ivo(p, v(0.0, 0.0), v(0.0, 0.0), r, tau).unwrap();
    let (centre, radius) = ivo.cutoff().unwrap();
    assert!((centre - v(2.5, 0.0)).norm() < 1e-12, "{centre:?}");
    assert!(close(radius, 0.5, 1e-12));
    // u = (2.25, 0): relative velocity 2u = (4.5, 0) has ttc 1.778 < 2: forbidden.
    assert!(ivo.contains(v(2.25, 0.0)));
    // u = (1.75, 0): 2u = (3.5, 0), ttc 2.286 > 2: allowed, although u itself has ttc 4.57 s.
    assert!(!ivo.contains(v(1.75, 0.0)));
    // The cone's TTC is that of the reciprocal relative velocity 2u - v_r - v_o.
    assert!(close(
        ivo.time_to_collision(v(2.25, 0.0)),
        16.0 / 9.0,
        1e-12
    ));
    // With non-zero velocities the cut-off moves with the apex (v_r + v_o) / 2.
    let ivo = Cone::ivo(p, v(4.0, 2.0), v(-2.0, 0.0), r, tau).unwrap();
    assert!((ivo.apex() - v(1.0, 1.0)).norm() < 1e-12);
    let (centre, _) = ivo.cutoff().unwrap();
    assert!((centre - v(3.5, 1.0)).norm() < 1e-12);
}

#[test]
fn ivo_is_eq_2_literally() {
    // 2u - v_r - v_o in RCC, checked on a scattered set of u against the RCC itself.
    let (p, r) = (v(30.0, 12.0), 6.0);
    let (v_r, v_o) = (v(3.0, 1.0), v(-1.5, 0.5));
    let rcc = Cone::rcc(p, r, f64::INFINITY).unwrap();
    let ivo = Cone::ivo(p, v_r, v_o, r, f64::INFINITY).unwrap();
    let mut agree = 0;
    for i in 0..40 {
        for j in 0..40 {
            let u = v(-6.0 + 0.3 * i as f64, -6.0 + 0.3 * j as f64);
            let w = 2.0 * u - v_r - v_o;
            assert_eq!(ivo.contains(u), rcc.contains(w), "u={u:?}");
            agree += rcc.contains(w) as usize;
        }
    }
    assert!(agree > 10, "the sample must hit the cone");
}

#[test]
fn vo_is_eq_1_literally() {
    let (p, r, v_o) = (v(-20.0, 5.0), 4.0, v(1.0, -2.0));
    let rcc = Cone::rcc(p, r, 10.0).unwrap();
    let vo = Cone::vo(p, v_o, r, 10.0).unwrap();
    for i in 0..30 {
        for j in 0..30 {
            let u = v(-8.0 + 0.5 * i as f64, -8.0 + 0.5 * j as f64);
            assert_eq!(vo.contains(u), rcc.contains(u - v_o));
        }
    }
}

#[test]
fn hivo_sign_test_by_hand() {
    // p due east (alpha = 0); v_r - v_o = (1, 1) points north-east: theta = 45 deg > alpha.
    let (p, v_r, v_o) = (v(50.0, 0.0), v(1.0, 1.0), v(0.0, 0.0));
    let h = Hivo::new(p, v_r, v_o, 5.0, f64::INFINITY).unwrap();
    // theta_new = 30 deg: same side (product > 0) -> IVO.
    assert_eq!(h.selected(v(0.866, 0.5)), ConeKind::Ivo);
    // theta_new = -30 deg: other side (product < 0) -> VO.
    assert_eq!(h.selected(v(0.866, -0.5)), ConeKind::Vo);
    // theta_new = alpha (on the line of sight): product 0 -> VO.
    assert_eq!(h.selected(v(2.0, 0.0)), ConeKind::Vo);
    // A velocity pointing backwards on the left (theta_new = 135 deg) is still "same side".
    assert_eq!(h.selected(v(-1.0, 1.0)), ConeKind::Ivo);

    // Obstacle moving: theta_new is the angle of u - v_o.
    let h = Hivo::new(p, v(2.0, -1.0), v(1.0, 0.0), 5.0, f64::INFINITY).unwrap();
    // v_r - v_o = (1, -1): theta = -45 deg, right of the line of sight.
    assert_eq!(h.selected(v(2.0, -0.1)), ConeKind::Ivo); // u - v_o = (1, -0.1)
    assert_eq!(h.selected(v(2.0, 0.1)), ConeKind::Vo); // u - v_o = (1, 0.1)
    assert_eq!(h.selected(v(0.5, -0.1)), ConeKind::Ivo); // u - v_o = (-0.5, -0.1)
}

#[test]
fn hivo_membership_uses_the_selected_cone() {
    let (p, v_r, v_o, r) = (v(40.0, 0.0), v(2.0, 0.4), v(0.0, 0.0), 8.0);
    let hivo = VelocityObstacle::hivo(p, v_r, v_o, r, f64::INFINITY).unwrap();
    let vo = Cone::vo(p, v_o, r, f64::INFINITY).unwrap();
    let ivo = Cone::ivo(p, v_r, v_o, r, f64::INFINITY).unwrap();
    // Left of the line of sight (same side as v_r): IVO decides.
    let u = v(1.5, 0.05);
    assert!(
        vo.contains(u) && !ivo.contains(u),
        "pick a point in VO \\ IVO"
    );
    assert!(!hivo.contains(u));
    // Right of it: VO decides.
    let u = v(2.0, -0.3);
    assert!(vo.contains(u));
    assert!(hivo.contains(u));
    assert_eq!(hivo.kind(), ConeKind::Hivo);
    assert_eq!(
        VelocityObstacle::new(ConeKind::Vo, p, v_r, v_o, r, 1.0)
            .unwrap()
            .kind(),
        ConeKind::Vo
    );
    assert_eq!(
        VelocityObstacle::new(ConeKind::Ivo, p, v_r, v_o, r, 1.0)
            .unwrap()
            .kind(),
        ConeKind::Ivo
    );
}

#[test]
fn hivo_on_the_line_of_sight_is_vo() {
    // v_r - v_o exactly along p: side 0, HIVO is the VO everywhere.
    let (p, r) = (v(40.0, 0.0), 8.0);
    let hivo = VelocityObstacle::hivo(p, v(2.0, 0.0), v(0.0, 0.0), r, f64::INFINITY).unwrap();
    let vo = VelocityObstacle::vo(p, v(0.0, 0.0), r, f64::INFINITY).unwrap();
    for i in 0..20 {
        for j in 0..20 {
            let u = v(-3.0 + 0.31 * i as f64, -3.0 + 0.31 * j as f64);
            assert_eq!(hivo.contains(u), vo.contains(u), "{u:?}");
        }
    }
}
