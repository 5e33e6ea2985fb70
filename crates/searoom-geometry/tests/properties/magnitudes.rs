//! Large and tiny magnitudes: exact answers or errors, never NaN.

use super::*;

// ------------------------------------------------------------------ (9) the whole accepted range

/// Below this (m), squares underflow: answers are exact to this absolute error only.
const UNDERFLOW: f64 = 1e-140;

/// A magnitude anywhere in the accepted range: 0, the bound itself, or `m 10^e` for exponents
/// from the smallest normal numbers up to the bound.
fn magnitude() -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(0.0),
        1 => Just(MAX_MAGNITUDE),
        8 => (-300i32..=11, 1.0..10.0f64).prop_map(|(e, m)| (m * 10f64.powi(e)).min(MAX_MAGNITUDE)),
    ]
}

fn signed() -> impl Strategy<Value = f64> {
    (magnitude(), any::<bool>()).prop_map(|(m, neg)| if neg { -m } else { m })
}

fn any_vec() -> impl Strategy<Value = Vec2> {
    (signed(), signed()).prop_map(|(x, y)| v(x, y))
}

/// Horizons: the accepted magnitudes and an untruncated cone.
fn any_horizon() -> impl Strategy<Value = f64> {
    prop_oneof![1 => Just(f64::INFINITY), 6 => magnitude()]
}

/// The power of two at or above the largest magnitude of `xs` (1 for all zeros): dividing by it
/// is exact, and brings the largest to `(0.5, 1]`.
fn pow2_scale(xs: &[f64]) -> f64 {
    let m = xs.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if m == 0.0 {
        1.0
    } else {
        2f64.powi(m.log2().ceil() as i32)
    }
}

/// `(ttc, near)`: the reference time to collision, by the textbook quadratic on inputs scaled to
/// unit size, and whether the motion grazes the disc or starts on its outline (where rounding
/// decides, so a property does not judge there): within 1e-6 of the size of the scene, or
/// within 1e-6 m, the crate's tolerances being absolute at that scale.
fn scaled_ttc(p: Vec2, w: Vec2, r: f64) -> (f64, bool) {
    let s = pow2_scale(&[p.x, p.y, r]);
    let k = pow2_scale(&[w.x, w.y]);
    let (ps, ws, rs) = (p / s, w / k, r / s);
    let dist = ps.norm();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * (1.0 + b) || (a - b).abs() * s <= 1e-6;
    let outline = close(dist, rs);
    if w.norm_squared() <= searoom_geometry::REL_SPEED_SQ_EPS * (1.0 + 1e-6) {
        // Below the crate's zero-speed threshold, or at it.
        let near = w.norm_squared() >= searoom_geometry::REL_SPEED_SQ_EPS * (1.0 - 1e-6);
        let t = if dist <= rs { 0.0 } else { f64::INFINITY };
        return (t, near || outline);
    }
    let closest = ref_min_dist(ps, ws, f64::INFINITY);
    let near = outline || close(closest, rs);
    if dist <= rs {
        return (0.0, near);
    }
    let t = ref_ttc(ps, ws, rs);
    (t * (s / k), near)
}

proptest! {
    #![proptest_config(cfg(3000))]

    /// Every closed form over the whole accepted range: defined (never NaN), and equal to the
    /// reference computed on rescaled inputs, away from grazing.
    #[test]
    fn p9_closed_forms_over_the_accepted_range(p in any_vec(), w in any_vec(), r in magnitude()) {
        let ttc = time_to_collision(p, w, r).unwrap();
        prop_assert!(ttc >= 0.0, "ttc {ttc}");
        let (want, near) = scaled_ttc(p, w, r);
        // The time rounding below `UNDERFLOW` metres amounts to.
        let slack = UNDERFLOW / w.norm().max(1e-9);
        if !near {
            if want.is_finite() {
                prop_assert!(
                    (ttc - want).abs() <= 1e-6 * want + slack,
                    "ttc {ttc} vs {want}"
                );
            } else {
                prop_assert!(ttc == f64::INFINITY || ttc <= slack, "ttc {ttc} vs inf");
            }
        }
        let c = searoom_geometry::cpa(p, w).unwrap();
        prop_assert!(c.tcpa.is_finite() && c.dcpa.is_finite(), "{c:?}");
        let s = pow2_scale(&[p.x, p.y]);
        let dist = (p / s).norm();
        prop_assert!(
            c.dcpa <= dist * s * (1.0 + 1e-12) + UNDERFLOW,
            "dcpa {} beyond |p|",
            c.dcpa
        );
        if w.norm_squared() > searoom_geometry::REL_SPEED_SQ_EPS * (1.0 + 1e-6) {
            let k = pow2_scale(&[w.x, w.y]);
            let (ps, ws) = (p / s, w / k);
            let t = ps.dot(&ws) / ws.norm_squared();
            let want = (ps - ws * t.max(0.0)).norm() * s;
            prop_assert!(
                (c.dcpa - want).abs() <= 1e-9 * s + UNDERFLOW,
                "dcpa {} vs {}",
                c.dcpa,
                want
            );
        }
        for h in [0.0, 1.0, MAX_MAGNITUDE, f64::INFINITY] {
            let d = min_distance(p, w, h).unwrap();
            prop_assert!(d.is_finite() && d <= dist * s * (1.0 + 1e-12) + UNDERFLOW);
        }
    }

    /// VO membership over the whole accepted range is what the time to collision says: `u`
    /// is in the VO when the relative motion `u - v_o` reaches the disc within the horizon
    /// (for discs apart; every answer is defined).
    #[test]
    fn p9_vo_membership_over_the_accepted_range(
        p in any_vec(), v_o in any_vec(), u in any_vec(), r in magnitude(), tau in any_horizon(),
    ) {
        let inside = Cone::vo_contains(p, v_o, r, tau, u).unwrap();
        let cone = Cone::vo(p, v_o, r, tau).unwrap();
        prop_assert_eq!(cone.contains(u), inside);
        let crate_ttc = cone.time_to_collision(u);
        prop_assert!(!crate_ttc.is_nan());
        let w = u - v_o;
        // Judged where the subtraction is exact and no square underflows.
        let exact = w + v_o == u && u - w == v_o;
        let (ttc, near) = scaled_ttc(p, w, r);
        let at_horizon = ttc.is_finite() && (ttc - tau).abs() <= 1e-6 * tau.max(ttc);
        // Overlapping discs follow their own convention (forbid further closing; see p8).
        if exact && !near && !at_horizon && ttc > 0.0 {
            let reaches = ttc != f64::INFINITY && ttc <= tau;
            prop_assert_eq!(inside, reaches, "ttc {} tau {}", ttc, tau);
        }
        for kind in [ConeKind::Vo, ConeKind::Ivo, ConeKind::Hivo] {
            let o = VelocityObstacle::new(kind, p, u, v_o, r, tau).unwrap();
            o.contains(u);
            prop_assert!(!o.time_to_collision(u).is_nan());
        }
    }

    /// The selection over the whole accepted range: a finite admissible velocity.
    #[test]
    fn p9_selection_over_the_accepted_range(
        p in any_vec(), v_o in any_vec(), v_r in any_vec(), r in magnitude(), tau in any_horizon(),
        command in any_vec(), heading in -PI..PI, lo in magnitude(), extra in magnitude(),
    ) {
        let hi = (lo + extra).min(MAX_MAGNITUDE);
        let vcs = Vcs::new(v_r, heading, PI, lo, hi).unwrap();
        let o = VelocityObstacle::new(ConeKind::Hivo, p, v_r, v_o, r, tau).unwrap();
        let out = safe_velocity(command, &vcs, &[o], &mut SelectionScratch::new()).unwrap();
        prop_assert!(out.velocity.x.is_finite() && out.velocity.y.is_finite(), "{out:?}");
        prop_assert!(!out.min_ttc.is_nan());
    }

    /// Beyond the bound every checked call says which input and why.
    #[test]
    fn p9_beyond_the_bound_is_rejected_by_name(
        big in (1.0f64..f64::MAX.log10() - 12.0).prop_map(|e| MAX_MAGNITUDE * 10f64.powf(e)),
        which in 0usize..3,
    ) {
        let ok = v(1.0, 2.0);
        let (p, w, r) = match which {
            0 => (v(big, 0.0), ok, 1.0),
            1 => (ok, v(0.0, -big), 1.0),
            _ => (ok, ok, big),
        };
        let name = ["p", "v", "r"][which];
        let e = time_to_collision(p, w, r).unwrap_err();
        prop_assert!(
            matches!(e, GeometryError::TooLarge { name: n, .. } if n == name),
            "{e:?}"
        );
        prop_assert!(e.to_string().contains("1e12"), "{e}");
    }
}

#[test]
fn large_finite_inputs_are_rejected_not_answered_with_nan() {
    // The inputs of the issue: each once gave NaN, a wrong `false` or an infinite distance.
    let too_large = |r: searoom_geometry::Result<f64>| {
        matches!(r, Err(GeometryError::TooLarge { name: "p", .. }))
    };
    assert!(too_large(time_to_collision(
        v(1e80, 0.0),
        v(1e80, 0.0),
        1.0
    )));
    assert!(too_large(time_to_collision(
        v(1e155, 0.0),
        v(1.0, 0.0),
        2e155
    )));
    assert!(matches!(
        Cone::vo_contains(
            v(1e155, 0.0),
            v(0.0, 0.0),
            2e155,
            f64::INFINITY,
            v(1.0, 0.0)
        ),
        Err(GeometryError::TooLarge { name: "p", .. })
    ));
    assert!(matches!(
        searoom_geometry::cpa(v(1e154, 1e154), v(0.0, 0.0)),
        Err(GeometryError::TooLarge { name: "p", .. })
    ));
    // At the bound the answers are exact.
    let m = MAX_MAGNITUDE;
    assert_eq!(time_to_collision(v(m, 0.0), v(m, 0.0), m).unwrap(), 0.0);
    assert_eq!(
        time_to_collision(v(m, 0.0), v(m, 0.0), 0.5 * m).unwrap(),
        0.5
    );
    assert!(
        Cone::vo_contains(v(m, 0.0), v(0.0, 0.0), 0.5 * m, f64::INFINITY, v(1.0, 0.0)).unwrap()
    );
    let c = searoom_geometry::cpa(v(m, m), v(0.0, 0.0)).unwrap();
    assert!(
        (c.dcpa / (m * std::f64::consts::SQRT_2) - 1.0).abs() <= 1e-15,
        "{c:?}"
    );
}
