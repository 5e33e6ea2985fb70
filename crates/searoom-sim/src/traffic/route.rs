//! Route following: the LOS course along waypoints, and the crab angle that holds a course
//! over ground in a cross current.

use crate::Vec2;
use crate::angle::{direction_angle, unit};

#[derive(Debug, Clone, Copy)]
pub(super) struct Route {
    pub(super) first: usize,
    pub(super) len: usize,
    pub(super) next: usize,
    pub(super) prev: Vec2,
    pub(super) cyclic: bool,
    pub(super) lookahead: f64,
    pub(super) acceptance: f64,
    pub(super) done: bool,
}

pub(super) fn crab(course: f64, drift: Vec2, speed: f64) -> f64 {
    if speed <= 0.0 {
        return course;
    }
    let cross = drift.perp(&unit(course)); // det(drift, course direction)
    course + (cross / speed).clamp(-1.0, 1.0).asin()
}

pub(super) fn rotate(v: Vec2, a: f64) -> Vec2 {
    let (s, c) = a.sin_cos();
    Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// Advances the route past reached waypoints and returns the LOS course over ground, or `None`
/// once an open route is done.
pub(super) fn los_course(route: &mut Route, pos: Vec2, waypoints: &[Vec2]) -> Option<f64> {
    if route.done {
        return None;
    }
    for _ in 0..=route.len {
        let wp = waypoints[route.first + route.next];
        let leg = wp - route.prev;
        let l2 = leg.norm_squared();
        let abeam = l2 > 0.0 && leg.dot(&(pos - route.prev)) >= l2;
        if (wp - pos).norm() > route.acceptance && !abeam {
            break;
        }
        route.prev = wp;
        route.next += 1;
        if route.next == route.len {
            if !route.cyclic {
                route.done = true;
                return None;
            }
            route.next = 0;
        }
    }
    let wp = waypoints[route.first + route.next];
    let leg = wp - route.prev;
    let l = leg.norm();
    if l <= 1e-9 {
        return Some(direction_angle(wp - pos));
    }
    let along = leg / l;
    let d = pos - route.prev;
    let e = along.x * d.y - along.y * d.x; // left of the leg is positive
    Some(direction_angle(leg) + (-e).atan2(route.lookahead))
}

#[cfg(test)]
mod tests {
    use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_4, PI};

    use searoom_geometry::VelocityObstacle;

    use super::*;

    #[test]
    fn crab_compensates_a_cross_current() {
        // Course north at 3 m/s with 1 m/s setting east: head west of north.
        let h = crab(PI / 2.0, Vec2::new(1.0, 0.0), 3.0);
        let over_ground = unit(h) * 3.0 + Vec2::new(1.0, 0.0);
        assert!(over_ground.x.abs() < 1e-12 && over_ground.y > 0.0, "{h}");
    }

    #[test]
    fn side_wedge_is_the_closing_port_quarter() {
        let p = Vec2::new(0.0, 100.0);
        let axis = rotate(p / 100.0, FRAC_PI_4);
        let c = VelocityObstacle::vo(axis, Vec2::zeros(), FRAC_1_SQRT_2, f64::INFINITY).unwrap();
        assert!(c.contains(Vec2::new(-1.0, 1.0)), "closing, passing to port");
        assert!(!c.contains(Vec2::new(1.0, 1.0)), "closing, starboard side");
        assert!(!c.contains(Vec2::new(-1.0, -0.1)), "opening");
    }
}
