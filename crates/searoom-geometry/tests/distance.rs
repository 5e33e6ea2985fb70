//! Point-to-segment and point-to-polygon distances against brute force and closed forms.

use searoom_geometry::{Vec2, polygon_signed_distance, segment_distance};

/// A deterministic stream of numbers in `[-1, 1)`.
fn stream(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// The smallest distance from `p` to `n + 1` points evenly along `ab`.
fn sampled_distance(p: Vec2, a: Vec2, b: Vec2, n: usize) -> f64 {
    (0..=n)
        .map(|k| (p - (a + (b - a) * (k as f64 / n as f64))).norm())
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn segment_distance_is_the_sampled_minimum() {
    let mut r = stream(7);
    for _ in 0..2000 {
        let mut v = || Vec2::new(100.0 * r(), 100.0 * r());
        let (p, a, b) = (v(), v(), v());
        let d = segment_distance(p, a, b);
        let n = 4000;
        let sampled = sampled_distance(p, a, b, n);
        // Sampling overestimates by at most half a sample spacing.
        let spacing = (b - a).norm() / n as f64;
        assert!(d <= sampled + 1e-9, "{d} > {sampled}");
        assert!(sampled - d <= 0.5 * spacing + 1e-9, "{d} vs {sampled}");
    }
}

#[test]
fn segment_distance_closed_forms() {
    let (a, b) = (Vec2::new(0.0, 0.0), Vec2::new(10.0, 0.0));
    // Above the segment: the perpendicular distance; beyond an end: the distance to it.
    assert_eq!(segment_distance(Vec2::new(3.0, 4.0), a, b), 4.0);
    assert_eq!(segment_distance(Vec2::new(13.0, 4.0), a, b), 5.0);
    assert_eq!(segment_distance(Vec2::new(-3.0, -4.0), a, b), 5.0);
    // A degenerate segment is its point.
    assert_eq!(segment_distance(Vec2::new(3.0, 4.0), a, a), 5.0);
}

#[test]
fn polygon_signed_distance_of_a_square() {
    let square = [
        Vec2::new(0.0, 0.0),
        Vec2::new(2.0, 0.0),
        Vec2::new(2.0, 2.0),
        Vec2::new(0.0, 2.0),
    ];
    let d = |x: f64, y: f64| polygon_signed_distance(Vec2::new(x, y), square);
    assert_eq!(d(1.0, 1.0), -1.0, "the centre is one inside");
    assert_eq!(d(0.5, 1.0), -0.5);
    assert_eq!(d(3.0, 1.0), 1.0, "beside an edge");
    assert_eq!(d(5.0, 6.0), 5.0, "beyond a corner");
    assert_eq!(d(2.0, 1.0), -0.0, "on the outline");
    assert_eq!(
        polygon_signed_distance(Vec2::zeros(), []),
        f64::INFINITY,
        "no polygon"
    );
}

/// Inside a convex polygon the distance is the smallest distance to an edge line; outside it
/// is the sampled minimum over the outline.
#[test]
fn polygon_signed_distance_of_a_regular_polygon_is_the_brute_force_one() {
    let mut r = stream(11);
    for n in 3..9 {
        let verts: Vec<Vec2> = (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                Vec2::new(10.0 * a.cos(), 10.0 * a.sin())
            })
            .collect();
        for _ in 0..300 {
            let p = Vec2::new(25.0 * r(), 25.0 * r());
            let d = polygon_signed_distance(p, verts.iter().copied());
            let edges = (0..n).map(|k| (verts[k], verts[(k + 1) % n]));
            let sampled = edges
                .clone()
                .map(|(a, b)| sampled_distance(p, a, b, 2000))
                .fold(f64::INFINITY, f64::min);
            let inside = edges.clone().all(|(a, b)| {
                let e = b - a;
                e.x * (p.y - a.y) - e.y * (p.x - a.x) >= 0.0
            });
            let spacing = (verts[1] - verts[0]).norm() / 2000.0;
            assert!(
                (d.abs() - sampled).abs() <= 0.5 * spacing + 1e-9,
                "n {n}: {d} vs {sampled}"
            );
            assert_eq!(d <= 0.0, inside, "n {n} p {p:?}: {d}");
        }
    }
}
