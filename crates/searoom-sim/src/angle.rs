//! Angle conventions, written once.
//!
//! The simulation works in ENU: x east, y north, headings counter-clockwise from east (rad).
//! Mariners measure clockwise: compass courses from north, relative bearings from the bow with
//! starboard positive. Every conversion between the two lives here.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use crate::Vec2;

/// `a` wrapped into `[-pi, pi)`.
#[inline]
pub fn wrap_pi(a: f64) -> f64 {
    // Within a turn of the range (every difference of two wrapped angles) one shift does it;
    // the remainder is a slow software routine.
    let w = if (-PI..PI).contains(&a) {
        return a;
    } else if (PI..3.0 * PI).contains(&a) {
        a - TAU
    } else if (-3.0 * PI..-PI).contains(&a) {
        a + TAU
    } else {
        (a + PI).rem_euclid(TAU) - PI
    };
    // Rounding may land on an end of the range.
    if w >= PI {
        w - TAU
    } else if w < -PI {
        w + TAU
    } else {
        w
    }
}

/// `a` wrapped into `[0, 2 pi)`.
#[inline]
pub fn wrap_two_pi(a: f64) -> f64 {
    let w = if (0.0..TAU).contains(&a) {
        return a;
    } else if (-TAU..0.0).contains(&a) {
        a + TAU
    } else if (TAU..2.0 * TAU).contains(&a) {
        a - TAU
    } else {
        a.rem_euclid(TAU)
    };
    // rem_euclid or the shift may round up to TAU itself for tiny negative inputs.
    if w >= TAU { 0.0 } else { w }
}

/// ENU angle of a direction (counter-clockwise from east).
#[inline]
pub fn direction_angle(d: Vec2) -> f64 {
    d.y.atan2(d.x)
}

/// Unit vector along the ENU angle `a`.
#[inline]
pub fn unit(a: f64) -> Vec2 {
    Vec2::new(a.cos(), a.sin())
}

/// ENU heading to a compass course (clockwise from north, `[0, 2 pi)`).
#[inline]
pub fn enu_to_compass(heading: f64) -> f64 {
    wrap_two_pi(FRAC_PI_2 - heading)
}

/// Compass course (clockwise from north) to an ENU heading in `[-pi, pi)`.
#[inline]
pub fn compass_to_enu(course: f64) -> f64 {
    wrap_pi(FRAC_PI_2 - course)
}

/// Relative bearing, as a mariner reads it, of the ENU direction angle `direction` seen from a
/// ship with ENU heading `heading`: clockwise from the bow, in `[0, 2 pi)` (90 degrees is the
/// starboard beam, 270 degrees the port beam).
#[inline]
pub fn relative_bearing_of_direction(heading: f64, direction: f64) -> f64 {
    wrap_two_pi(heading - direction)
}

/// Relative bearing of the point `to` seen from a ship at `from` with ENU heading `heading`
/// (clockwise from the bow, `[0, 2 pi)`). A coincident point has bearing 0.
#[inline]
pub fn relative_bearing(from: Vec2, heading: f64, to: Vec2) -> f64 {
    let d = to - from;
    if d.x == 0.0 && d.y == 0.0 {
        return 0.0;
    }
    relative_bearing_of_direction(heading, direction_angle(d))
}

/// Course difference: the other ship's heading relative to own heading, measured clockwise
/// (`[0, 2 pi)`; 180 degrees is reciprocal, 90 degrees means the other heads to own starboard).
#[inline]
pub fn course_difference(own_heading: f64, other_heading: f64) -> f64 {
    wrap_two_pi(own_heading - other_heading)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn deg(x: f64) -> f64 {
        x.to_radians()
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn wraps_stay_in_range() {
        for k in -2000..2000 {
            let a = k as f64 * 0.01 * PI;
            let w = wrap_pi(a);
            assert!((-PI..PI).contains(&w), "{a} -> {w}");
            assert!(close(w.sin(), a.sin()) && close(w.cos(), a.cos()));
            let u = wrap_two_pi(a);
            assert!((0.0..TAU).contains(&u), "{a} -> {u}");
        }
        // The shifts agree with the remainder to rounding, and an angle in range is kept.
        for k in -3000..3000 {
            let a = k as f64 * 0.00317 * PI + 1e-3;
            let slow = (a + PI).rem_euclid(TAU) - PI;
            // At the ends of the range the two may round to opposite ends.
            let d = (wrap_pi(a) - slow).abs();
            assert!(d < 1e-12 || (d - TAU).abs() < 1e-12, "{a}");
            assert!(close(wrap_two_pi(a), a.rem_euclid(TAU)) || wrap_two_pi(a) < 1e-12);
        }
        assert_eq!(wrap_pi(1.25), 1.25);
        assert_eq!(wrap_two_pi(4.5), 4.5);
        assert_eq!(wrap_two_pi(-1e-300), 0.0);
        assert!(wrap_two_pi(-1e-17) < TAU);
        assert_eq!(wrap_pi(PI), -PI);
    }

    #[test]
    fn compass_conversion_round_trips() {
        // East is compass 090, north 000, west 270, south 180.
        assert!(close(enu_to_compass(0.0), deg(90.0)));
        assert!(close(enu_to_compass(FRAC_PI_2), 0.0));
        assert!(close(enu_to_compass(PI), deg(270.0)));
        assert!(close(enu_to_compass(-FRAC_PI_2), deg(180.0)));
        for k in 0..360 {
            let c = deg(k as f64);
            assert!(close(wrap_two_pi(enu_to_compass(compass_to_enu(c))), c) || k == 0);
        }
    }

    #[test]
    fn relative_bearing_is_clockwise_from_the_bow() {
        let north = FRAC_PI_2;
        let o = Vec2::zeros();
        let cases = [
            (Vec2::new(0.0, 10.0), 0.0),
            (Vec2::new(10.0, 10.0), 45.0),
            (Vec2::new(10.0, 0.0), 90.0), // starboard beam
            (Vec2::new(0.0, -10.0), 180.0),
            (Vec2::new(-10.0, 0.0), 270.0), // port beam
            (Vec2::new(-10.0, 10.0), 315.0),
        ];
        for (p, b) in cases {
            assert!(close(relative_bearing(o, north, p), deg(b)), "{p:?}");
        }
        // Heading east: a ship due south is on the starboard beam.
        assert!(close(
            relative_bearing(o, 0.0, Vec2::new(0.0, -5.0)),
            deg(90.0)
        ));
        // Starboard means clockwise: a small starboard turn decreases the ENU heading, so a
        // point fine on the starboard bow is a small positive bearing.
        let b = relative_bearing(o, north, Vec2::new(1.0, 100.0));
        assert!(b > 0.0 && b < deg(1.0));
        assert_eq!(relative_bearing(o, 1.0, o), 0.0);
    }

    #[test]
    fn course_difference_is_clockwise() {
        let north = FRAC_PI_2;
        assert!(close(course_difference(north, 0.0), deg(90.0))); // other heads east
        assert!(close(course_difference(north, PI), deg(270.0))); // other heads west
        assert!(close(course_difference(north, -FRAC_PI_2), deg(180.0)));
        assert!(close(course_difference(north, north), 0.0));
    }
}
