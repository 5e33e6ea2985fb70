//! The VCS: limits, errors, velocities, membership, sampling.

use super::*;

#[test]
fn vcs_from_limits() {
    let vcs = Vcs::from_limits(FRAC_PI_2, 5.0, &limits(), 2.0, v(0.0, 0.0)).unwrap();
    assert_eq!(vcs.speed_range(), (3.0, 6.0));
    assert!(close(vcs.half_width(), 0.2, 1e-15));
    assert!(close(vcs.heading(), FRAC_PI_2, 0.0));
    assert!(!vcs.is_full_circle());
    // Clipped by the speed band.
    let vcs = Vcs::from_limits(0.0, 7.5, &limits(), 2.0, v(0.0, 0.0)).unwrap();
    assert_eq!(vcs.speed_range(), (5.5, 8.0));
    let vcs = Vcs::from_limits(0.0, 1.5, &limits(), 2.0, v(0.0, 0.0)).unwrap();
    assert_eq!(vcs.speed_range(), (1.0, 2.5));
    // Above the band and unable to return within dt: the reachable speed nearest the band.
    let vcs = Vcs::from_limits(0.0, 12.0, &limits(), 2.0, v(0.0, 0.0)).unwrap();
    assert_eq!(vcs.speed_range(), (10.0, 10.0));
    // Below the band (e.g. drifting): accelerate as much as possible.
    let vcs = Vcs::from_limits(0.0, 0.0, &limits(), 1.0, v(0.0, 0.0)).unwrap();
    assert_eq!(vcs.speed_range(), (0.5, 0.5));
    // Large yaw rate: a full annulus.
    let mut l = limits();
    l.yaw_rate_max = 10.0;
    let vcs = Vcs::from_limits(0.0, 5.0, &l, 1.0, v(0.0, 0.0)).unwrap();
    assert!(vcs.is_full_circle() && close(vcs.half_width(), PI, 0.0));
    // The current shifts the sector.
    let vcs = Vcs::from_limits(0.0, 5.0, &limits(), 2.0, v(0.5, -0.5)).unwrap();
    assert_eq!(vcs.center(), v(0.5, -0.5));
    assert!(vcs.contains(v(5.5, -0.5)) && !vcs.contains(v(5.0, 1.5)));
    // Speed is through the water: 3.2 m/s over ground east is 2.75 m/s through the water.
    assert!(!vcs.contains(v(3.2, 0.0)));
}

#[test]
fn vcs_errors() {
    let l = limits();
    assert!(matches!(
        Vcs::from_limits(f64::NAN, 5.0, &l, 1.0, v(0.0, 0.0)),
        Err(GeometryError::NonFinite { name: "heading" })
    ));
    assert!(matches!(
        Vcs::from_limits(0.0, -1.0, &l, 1.0, v(0.0, 0.0)),
        Err(GeometryError::Negative { name: "speed", .. })
    ));
    assert!(Vcs::from_limits(0.0, 1.0, &l, f64::INFINITY, v(0.0, 0.0)).is_err());
    assert!(Vcs::from_limits(0.0, 1.0, &l, 1.0, v(f64::NAN, 0.0)).is_err());
    let mut bad = l;
    bad.speed_min = 9.0;
    assert!(matches!(
        Vcs::from_limits(0.0, 1.0, &bad, 1.0, v(0.0, 0.0)),
        Err(GeometryError::InvalidRange { .. })
    ));
    let mut bad = l;
    bad.yaw_rate_max = -0.1;
    assert!(Vcs::from_limits(0.0, 1.0, &bad, 1.0, v(0.0, 0.0)).is_err());
    let mut bad = l;
    bad.accel_max = f64::INFINITY;
    assert!(Vcs::from_limits(0.0, 1.0, &bad, 1.0, v(0.0, 0.0)).is_err());
    assert!(Vcs::new(v(0.0, 0.0), 0.0, 0.1, 3.0, 2.0).is_err());
    assert!(Vcs::new(v(0.0, 0.0), 0.0, -0.1, 1.0, 2.0).is_err());
}

#[test]
fn vcs_velocity_is_the_axis_turned_by_the_offset() {
    // Against the angle's own sine and cosine, on both sides of the series' domain (|x| <= 0.5).
    for (k, &hw) in [0.05, 0.3, 0.5, 0.7, 1.4, PI].iter().enumerate() {
        let heading = -3.0 + 1.1 * k as f64;
        let center = v(0.4, -0.3);
        let vcs = Vcs::new(center, heading, hw, 1.0, 7.0).unwrap();
        for i in -8..=8 {
            let offset = hw * i as f64 / 8.0;
            let h = heading + offset;
            let want = center + v(h.cos(), h.sin()) * 7.0;
            let got = vcs.velocity(7.0, offset);
            assert!(
                (got - want).norm() <= 1e-14,
                "hw {hw} offset {offset}: {got} vs {want}"
            );
        }
        // The corners are admissible (the edges are built from the same sine and cosine).
        for s in [1.0, 7.0] {
            assert!(vcs.contains(vcs.velocity(s, hw)) && vcs.contains(vcs.velocity(s, -hw)));
        }
    }
}

#[test]
fn vcs_membership_and_projection() {
    // North, +-0.2 rad, speeds [3, 6].
    let vcs = Vcs::new(v(0.0, 0.0), FRAC_PI_2, 0.2, 3.0, 6.0).unwrap();
    assert!(vcs.contains(v(0.0, 4.0)));
    assert!(vcs.contains(vcs.velocity(6.0, 0.2)), "corner is admissible");
    assert!(!vcs.contains(v(0.0, 2.9)) && !vcs.contains(v(0.0, 6.1)));
    assert!(!vcs.contains(v(0.0, -4.0)), "opposite heading");
    assert!(!vcs.contains(vcs.velocity(4.0, 0.25)));
    // Projections: onto the outer arc, the inner arc, a heading ray, a corner.
    assert!((vcs.project(v(0.0, 10.0)) - v(0.0, 6.0)).norm() < 1e-12);
    assert!((vcs.project(v(0.0, 1.0)) - v(0.0, 3.0)).norm() < 1e-12);
    let left = vcs.velocity(1.0, 0.2);
    let q = vcs.velocity(4.0, 0.2) + 0.5 * v(-left.y, left.x);
    assert!((vcs.project(q) - vcs.velocity(4.0, 0.2)).norm() < 1e-12);
    assert!((vcs.project(v(-20.0, 20.0)) - vcs.velocity(6.0, 0.2)).norm() < 1e-9);
    // From the origin (inside the inner circle, on the axis): nearest is the inner arc's middle.
    assert!((vcs.project(v(0.0, 0.0)) - v(0.0, 3.0)).norm() < 1e-12);
    // Projection is idempotent and admissible.
    for i in 0..50 {
        let q = v((i as f64 * 1.7).sin() * 9.0, (i as f64 * 2.3).cos() * 9.0);
        let x = vcs.project(q);
        assert!(vcs.contains(x));
        assert_eq!(vcs.project(x), x);
        // No grid point is nearer than the projection.
        let d = (x - q).norm();
        for g in vcs.grid(30, 30) {
            assert!((g - q).norm() >= d - 1e-9);
        }
    }
}

#[test]
fn vcs_wide_sector_membership() {
    // Half-width 2 rad (> 90 deg): a non-convex sector.
    let vcs = Vcs::new(v(0.0, 0.0), 0.0, 2.0, 0.0, 5.0).unwrap();
    assert!(vcs.contains(v(-1.0, 3.0))); // heading ~108 deg
    assert!(!vcs.contains(v(-3.0, 0.5))); // heading ~170 deg
    assert!(vcs.contains(v(0.0, 0.0)));
    let full = Vcs::new(v(0.0, 0.0), 0.0, 4.0, 1.0, 5.0).unwrap();
    assert!(full.is_full_circle() && full.contains(v(-3.0, 0.0)) && !full.contains(v(0.5, 0.0)));
}

#[test]
fn vcs_sample_grid_boundary_inside() {
    let vcs = Vcs::new(v(1.0, 2.0), 0.7, 0.5, 2.0, 5.0).unwrap();
    for i in 0..100 {
        for j in 0..10 {
            let u = vcs.sample(i as f64 / 100.0, j as f64 / 10.0);
            assert!(vcs.contains(u), "{u:?}");
        }
    }
    assert!(vcs.contains(vcs.sample(0.9999999, 0.9999999)));
    let g: Vec<_> = vcs.grid(5, 7).collect();
    assert_eq!(g.len(), 35);
    assert!(g.iter().all(|&u| vcs.contains(u)));
    // The grid includes the corners.
    assert!(
        g.iter()
            .any(|&u| (u - vcs.velocity(5.0, 0.5)).norm() < 1e-12)
    );
    assert!(
        g.iter()
            .any(|&u| (u - vcs.velocity(2.0, -0.5)).norm() < 1e-12)
    );
    let b = vcs.boundary(16);
    assert!(b.len() >= 16 && b.iter().all(|&u| vcs.contains(u)));
    // Sampling is uniform in area: about (4.5^2 - 2^2)/(5^2 - 2^2) of the samples are slower
    // than 4.5 m/s... check the median radius instead of the mean.
    let median = {
        let s = vcs.sample(0.5, 0.5);
        (s - vcs.center()).norm()
    };
    assert!(close(median, ((4.0 + 25.0) / 2.0f64).sqrt(), 1e-12));
}
