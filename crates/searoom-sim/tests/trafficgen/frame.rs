//! The local frame: compass conversion and the ellipsoid.

use super::*;

#[test]
fn compass_to_enu_cardinal_points() {
    for (deg, rad) in [
        (0.0, FRAC_PI_2),
        (90.0, 0.0),
        (180.0, -FRAC_PI_2),
        (270.0, PI),
        (360.0, FRAC_PI_2),
        (45.0, PI / 4.0),
        (315.0, 3.0 * PI / 4.0),
    ] {
        let got = compass_deg_to_enu_rad(deg);
        assert!(close(got, rad, 1e-12), "{deg} deg -> {got}, want {rad}");
        assert!(got > -PI && got <= PI);
    }
    // East of north is clockwise, i.e. a negative ENU turn.
    assert!(compass_deg_to_enu_rad(10.0) < compass_deg_to_enu_rad(0.0));
    assert!(close(KNOT_MPS, 0.514_444_444_444, 1e-12));
}

proptest! {
    #[test]
    fn compass_round_trip(deg in 0.0f64..360.0) {
        let back = enu_rad_to_compass_deg(compass_deg_to_enu_rad(deg));
        let d = (back - deg).abs();
        prop_assert!(d < 1e-9 || (360.0 - d) < 1e-9, "{} -> {}", deg, back);
        prop_assert!((0.0..360.0).contains(&back));
    }

    #[test]
    fn frame_round_trip(lat0 in -85.0f64..85.0, lon0 in -180.0f64..180.0,
                        e in -2e5f64..2e5, n in -2e5f64..2e5) {
        let frame = LocalFrame::new(GeoPoint { lat_deg: lat0, lon_deg: lon0 }).unwrap();
        let p = Vec2::new(e, n);
        let g = frame.to_geo(p);
        prop_assert!(g.lon_deg.abs() <= 180.0);
        let back = frame.to_local(g);
        prop_assert!((back - p).norm() < 1e-6, "{:?} -> {:?} -> {:?}", p, g, back);
    }
}

#[test]
fn frame_matches_the_ellipsoid_nearby() {
    // Meridian arcs from pyproj's WGS-84 geodesic (Geod(ellps="WGS84").inv).
    for (lat0, lon0, lat1, geodesic_m) in [
        (58.763449, 10.490654, 58.8465724, 9259.260385),
        (0.0, 0.0, 0.1, 11057.427695),
        (-33.85, 18.3, -33.95, -11092.058117),
    ] {
        let frame = LocalFrame::new(GeoPoint {
            lat_deg: lat0,
            lon_deg: lon0,
        })
        .unwrap();
        let p = frame.to_local(GeoPoint {
            lat_deg: lat1,
            lon_deg: lon0,
        });
        assert!(p.x.abs() < 1e-9);
        assert!(
            close(p.y, geodesic_m, 0.1),
            "{lat0}: {} vs {geodesic_m}",
            p.y
        );
    }
    // Across the antimeridian a small step east stays small and east.
    let frame = LocalFrame::new(GeoPoint {
        lat_deg: 10.0,
        lon_deg: 179.95,
    })
    .unwrap();
    let p = frame.to_local(GeoPoint {
        lat_deg: 10.0,
        lon_deg: -179.95,
    });
    assert!(p.x > 10_000.0 && p.x < 12_000.0, "{p:?}");
    assert!(
        LocalFrame::new(GeoPoint {
            lat_deg: 89.0,
            lon_deg: 0.0
        })
        .is_none()
    );
}
