//! d_safe, the collision distance and the adaptive radius (eqs. 4-7).

use super::*;

#[test]
fn d_safe_eq_4() {
    assert!(close(
        d_safe(10.0, 2.0, 5.0, 0.4).unwrap(),
        10.0 + 10.0 + 5.0,
        1e-12
    ));
    assert!(close(d_safe(10.0, 0.0, 0.0, 0.0).unwrap(), 10.0, 1e-12));
    assert!(matches!(
        d_safe(-1.0, 0.0, 0.0, 0.0),
        Err(GeometryError::Negative { name: "r_or", .. })
    ));
    assert!(matches!(
        d_safe(1.0, f64::NAN, 0.0, 0.0),
        Err(GeometryError::NonFinite { name: "v_or" })
    ));
    assert!(d_safe(1.0, 1.0, f64::INFINITY, 0.0).is_err());
    // The unchecked form is the same value wherever the checked one has one.
    for (r, v, t, a) in [
        (10.0, 2.0, 5.0, 0.4),
        (0.0, 7.5, 1.25, 0.0),
        (3.0, 0.0, 9.0, 2.0),
    ] {
        assert_eq!(
            d_safe_unchecked(r, v, t, a).to_bits(),
            d_safe(r, v, t, a).unwrap().to_bits()
        );
    }
}

#[test]
fn collision_distance_eq_5() {
    assert!(close(collision_distance(30.0, 12.0).unwrap(), 18.0, 1e-12));
    assert!(
        close(collision_distance(5.0, 12.0).unwrap(), -7.0, 1e-12),
        "overlap: negative"
    );
    assert!(collision_distance(-1.0, 1.0).is_err());
    assert!(collision_distance(1.0, f64::INFINITY).is_err());
}

#[test]
fn adaptive_radius_limits() {
    let a = AdaptiveRadius::default();
    let (r_or, ds, t) = (10.0, 60.0, 20.0);
    // Far and slow: the bare combined radius.
    let far = a.radius(r_or, ds, 1e9, f64::INFINITY, t).unwrap();
    assert!(close(far, r_or, 1e-9), "{far}");
    // Close and fast: the safety distance.
    let near = a.radius(r_or, ds, 0.0, 0.0, t).unwrap();
    assert!(close(near, ds, 1e-12), "{near}");
    // Overlapping discs (negative d_c) count as contact.
    assert!(close(a.radius(r_or, ds, -5.0, 0.0, t).unwrap(), ds, 1e-12));
    // Monotone in distance and in time, always within [r_or, d_safe].
    let mut last = f64::INFINITY;
    for k in 0..200 {
        let d_c = k as f64 * 0.7;
        let x = a.radius(r_or, ds, d_c, 3.0, t).unwrap();
        assert!(x <= last + 1e-12 && (r_or..=ds).contains(&x));
        last = x;
    }
    let mut last = f64::INFINITY;
    for k in 0..200 {
        let t_c = k as f64 * 0.5;
        let x = a.radius(r_or, ds, 20.0, t_c, t).unwrap();
        assert!(x <= last + 1e-12 && (r_or..=ds).contains(&x));
        last = x;
    }
    // Strictly decreasing somewhere (not constant).
    assert!(a.radius(r_or, ds, 0.0, 1.0, t).unwrap() > a.radius(r_or, ds, 50.0, 1.0, t).unwrap());
    // A d_safe below r_or (not from eq. 4) never shrinks the radius.
    assert_eq!(a.radius(10.0, 5.0, 0.0, 0.0, t).unwrap(), 10.0);
    // Larger factors shrink the radius sooner.
    let k2 = AdaptiveRadius::new(2.0, 2.0).unwrap();
    assert!(k2.radius(r_or, ds, 20.0, 5.0, t).unwrap() < a.radius(r_or, ds, 20.0, 5.0, t).unwrap());
}

#[test]
fn adaptive_radius_errors() {
    assert!(AdaptiveRadius::new(0.0, 1.0).is_err());
    assert!(AdaptiveRadius::new(1.0, f64::NAN).is_err());
    assert!(AdaptiveRadius::new(-1.0, 1.0).is_err());
    let a = AdaptiveRadius::default();
    assert!(matches!(
        a.radius(1.0, 2.0, f64::NAN, 1.0, 1.0),
        Err(GeometryError::NonFinite { name: "d_c" })
    ));
    assert!(a.radius(1.0, 2.0, 1.0, f64::NAN, 1.0).is_err());
    assert!(a.radius(1.0, 2.0, 1.0, -1.0, 1.0).is_err());
    assert!(matches!(
        a.radius(1.0, 2.0, 1.0, 1.0, 0.0),
        Err(GeometryError::InvalidRange { name: "t", .. })
    ));
    assert!(a.radius(-1.0, 2.0, 1.0, 1.0, 1.0).is_err());
    assert!(
        a.radius(1.0, 2.0, f64::INFINITY, f64::INFINITY, 1.0)
            .unwrap()
            == 1.0
    );
}
