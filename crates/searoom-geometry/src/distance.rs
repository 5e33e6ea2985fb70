//! Distances from a point to segments and convex polygons: static obstacles' outlines.

use crate::Vec2;

/// Distance from `p` to the segment `ab` (m); a degenerate segment is its point.
pub fn segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let ab = b - a;
    let l2 = ab.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm()
}

/// Signed distance from `p` to the outline of the convex polygon with counter-clockwise
/// `vertices` (m): positive outside, negative inside. An empty polygon is infinitely far.
pub fn polygon_signed_distance(p: Vec2, vertices: impl IntoIterator<Item = Vec2>) -> f64 {
    let mut vertices = vertices.into_iter();
    let Some(first) = vertices.next() else {
        return f64::INFINITY;
    };
    let mut outside = false;
    let mut best = f64::INFINITY;
    let mut a = first;
    for b in vertices.chain(std::iter::once(first)) {
        best = best.min(segment_distance(p, a, b));
        let e = b - a;
        if e.x * (p.y - a.y) - e.y * (p.x - a.x) < 0.0 {
            outside = true;
        }
        a = b;
    }
    if outside { best } else { -best }
}
