//! The `rogue` behaviour: a target that holds its course and speed until its moment
//! ([`crate::scenario::Behaviour::Rogue`]'s `turn_at`, drawn from the seed by the families),
//! then turns once onto a collision course with own ship and holds it. The turn is its
//! autopilot's, so within the preset's rate-of-turn and rudder limits, and it is not a
//! pursuit: own ship can get out of its way as from any ship that alters course without
//! warning.
//!
//! The collision course is worked out with own ship's velocity at the moment of the turn: the
//! heading whose velocity over ground meets own ship soonest; with no such heading (own ship
//! too fast away), straight at own ship's position.
//!
//! Uses the traffic's view of the ships and the shared files; its state lives in the target's
//! agent.

use crate::Vec2;
use crate::angle::direction_angle;
use crate::traffic::ShipView;
use crate::vessel::Command;

/// A rogue target's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rogue {
    /// When it turns (s from the start).
    turn_at: f64,
    /// Time so far (s).
    elapsed: f64,
    /// The heading taken at the turn.
    heading: Option<f64>,
}

impl Rogue {
    /// A rogue that turns `turn_at` seconds after the start.
    pub fn new(turn_at: f64) -> Self {
        Self {
            turn_at,
            elapsed: 0.0,
            heading: None,
        }
    }

    /// The heading it turned to, once it has.
    pub fn heading(&self) -> Option<f64> {
        self.heading
    }

    /// The command for the coming interval of `dt` seconds: `reference` (its course and
    /// speed) until the moment, then the collision course with `own` (taken at the first
    /// decision at or after the moment). `drift` acts on the rogue over ground.
    pub fn decide(
        &mut self,
        me: &ShipView,
        own: &ShipView,
        speed: f64,
        drift: Vec2,
        reference: Command,
        dt: f64,
    ) -> Command {
        let now = self.elapsed;
        self.elapsed += dt;
        if self.heading.is_none() && now >= self.turn_at {
            self.heading = Some(collision_heading(
                own.state.position - me.state.position,
                own.velocity - drift,
                speed,
            ));
        }
        match self.heading {
            Some(heading) => Command { speed, heading },
            None => reference,
        }
    }
}

/// The heading that meets a ship at relative position `r` moving at `w` through the water the
/// rogue is in, at speed `s` through the water: the least `t > 0` with `|r + w t| = s t`, and
/// the heading of `r + w t`; straight at `r` when there is none.
pub fn collision_heading(r: Vec2, w: Vec2, s: f64) -> f64 {
    let a = w.norm_squared() - s * s;
    let b = 2.0 * r.dot(&w);
    let c = r.norm_squared();
    let t = if a.abs() < 1e-12 {
        // Equal speeds: one root, `-c / b`.
        if b < 0.0 { -c / b } else { f64::NAN }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc < 0.0 {
            f64::NAN
        } else {
            let q = disc.sqrt();
            let (t1, t2) = ((-b - q) / (2.0 * a), (-b + q) / (2.0 * a));
            let (lo, hi) = (t1.min(t2), t1.max(t2));
            if lo > 0.0 {
                lo
            } else if hi > 0.0 {
                hi
            } else {
                f64::NAN
            }
        }
    };
    if t.is_finite() && t > 0.0 {
        direction_angle(r + w * t)
    } else {
        direction_angle(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vessel::VesselState;

    fn view(x: f64, y: f64, heading: f64, speed: f64) -> ShipView {
        let state = VesselState::new(Vec2::new(x, y), heading, speed);
        ShipView {
            state,
            velocity: state.velocity_through_water(),
            radius: 2.0,
        }
    }

    #[test]
    fn the_collision_course_meets_own_ship() {
        // Own ship north-bound at 3 m/s from the origin; the rogue 400 m east at 4 m/s.
        let (own, me) = (Vec2::zeros(), Vec2::new(400.0, 0.0));
        let w = Vec2::new(0.0, 3.0);
        let h = collision_heading(own - me, w, 4.0);
        // 3-4-5: own ship runs 3 t north, the rogue 4 t along the hypotenuse of 400 m east.
        let t = 400.0 / 7f64.sqrt();
        let rogue_at = me + crate::angle::unit(h) * 4.0 * t;
        let own_at = own + w * t;
        assert!((rogue_at - own_at).norm() < 1e-9, "{rogue_at} vs {own_at}");
        // Own ship too fast and running away: straight at it.
        let h = collision_heading(Vec2::new(100.0, 0.0), Vec2::new(10.0, 0.0), 1.0);
        assert!(h.abs() < 1e-12);
    }

    #[test]
    fn holds_its_course_until_the_moment_then_turns_once() {
        let own = view(0.0, 0.0, std::f64::consts::FRAC_PI_2, 3.0);
        let me = view(300.0, 400.0, std::f64::consts::PI, 3.0);
        let reference = Command {
            speed: 3.0,
            heading: std::f64::consts::PI,
        };
        let mut rogue = Rogue::new(10.0);
        for _ in 0..10 {
            let c = rogue.decide(&me, &own, 3.0, Vec2::zeros(), reference, 1.0);
            assert_eq!(c, reference);
        }
        let turn = rogue.decide(&me, &own, 3.0, Vec2::zeros(), reference, 1.0);
        assert_ne!(turn, reference);
        assert_eq!(Some(turn.heading), rogue.heading());
        // Later decisions hold the heading taken, wherever own ship goes.
        let moved = view(-200.0, 50.0, 0.0, 4.0);
        let later = rogue.decide(&me, &moved, 3.0, Vec2::zeros(), reference, 1.0);
        assert_eq!(later, turn);
    }
}
