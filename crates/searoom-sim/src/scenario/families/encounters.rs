//! The encounter families (head-on, crossing, overtaking) and `multi_ship`.

use std::f64::consts::{PI, TAU};

use rand::RngExt;

use super::{Family, Layout, ScenarioBuilder, bounds_around, deg, meeting_start, ship, to_point};
use crate::Vec2;
use crate::angle::unit;
use crate::scenario::{Behaviour, OwnShipSpec, ScenarioError, TargetSpec};

impl ScenarioBuilder<'_> {
    pub(super) fn encounter(&mut self, family: Family) -> Layout {
        let s = self.scale;
        let own_heading = self.rng.random_range(-PI..PI);
        let (v_own, v_target, course_difference) = match family {
            Family::HeadOn => (
                self.uniform(s.speed),
                self.uniform(s.speed),
                180.0 + self.uniform((-3.0, 3.0)),
            ),
            Family::CrossingGiveWay => (
                self.uniform(s.speed),
                self.uniform(s.speed),
                180.0 + self.uniform((35.0, 120.0)),
            ),
            Family::CrossingStandOn => (
                self.uniform(s.speed),
                self.uniform(s.speed),
                180.0 - self.uniform((35.0, 120.0)),
            ),
            Family::Overtaking => {
                let v = self.uniform(s.speed);
                (v, v * self.uniform((0.3, 0.6)), self.uniform((-10.0, 10.0)))
            }
            _ => {
                let v = self.uniform(s.overtaken_own);
                (v, v * self.uniform((1.5, 2.0)), self.uniform((-10.0, 10.0)))
            }
        };
        let t = self.uniform(s.meet_time);
        let e_max = 0.2 * s.colreg.d_min;
        let offset = self.uniform((-e_max, e_max));
        // Clockwise course difference: the target's ENU heading is own heading minus it.
        let target_heading = own_heading - deg(course_difference);
        let own = Vec2::zeros();
        let vo = unit(own_heading) * v_own;
        let vt = unit(target_heading) * v_target;
        let start = meeting_start(own, vo, vt, t, offset);
        let target = TargetSpec {
            ship: ship(s, Some(1), start, target_heading, v_target),
            behaviour: Behaviour::ConstantVelocity,
        };
        let goal = own + vo * (2.0 * t);
        let bounds = bounds_around(&[own, goal, start, start + vt * (2.0 * t)], s.margin);
        Layout {
            own: OwnShipSpec {
                ship: ship(s, None, own, own_heading, v_own),
                goal: to_point(goal),
                goal_radius: s.goal_radius,
            },
            targets: vec![target],
            obstacles: Vec::new(),
            time_limit: (4.0 * t).ceil(),
            bounds,
            detail: String::new(),
        }
    }

    pub(super) fn multi_ship(&mut self, n: usize) -> Result<Layout, ScenarioError> {
        let s = self.scale;
        let own_heading = self.rng.random_range(-PI..PI);
        let v_own = self.uniform(s.speed);
        let vo = unit(own_heading) * v_own;
        let own = Vec2::zeros();
        let spread = (n as f64 / 8.0).sqrt().max(1.0);
        let times = (0.5 * s.meet_time.0, s.meet_time.1 * spread);
        let clearance = 4.0 * s.collision_radius;
        let mut starts = vec![own];
        let mut points = vec![own];
        let mut targets = Vec::with_capacity(n);
        for i in 0..n {
            let mut placed = None;
            for _ in 0..200 {
                let t = self.uniform(times);
                let heading = own_heading - self.rng.random_range(0.0..TAU);
                let v = self.uniform(s.speed);
                let offset = self.uniform((-1.5 * s.colreg.d_min, 1.5 * s.colreg.d_min));
                let vt = unit(heading) * v;
                let start = meeting_start(own, vo, vt, t, offset);
                if starts.iter().all(|p| (p - start).norm() >= clearance) {
                    placed = Some((start, heading, v, vt, t));
                    break;
                }
            }
            let Some((start, heading, v, vt, t)) = placed else {
                return Err(ScenarioError::new(
                    "params.n_ships",
                    format!("could not place target {i} clear of the others; use fewer ships"),
                ));
            };
            starts.push(start);
            points.extend([start, start + vt * t]);
            targets.push(TargetSpec {
                ship: ship(s, Some(i as u32 + 1), start, heading, v),
                behaviour: Behaviour::ConstantVelocity,
            });
        }
        let goal = own + vo * (2.0 * s.meet_time.1);
        points.push(goal);
        Ok(Layout {
            own: OwnShipSpec {
                ship: ship(s, None, own, own_heading, v_own),
                goal: to_point(goal),
                goal_radius: s.goal_radius,
            },
            targets,
            obstacles: Vec::new(),
            time_limit: (4.0 * s.meet_time.1).ceil(),
            bounds: bounds_around(&points, s.margin),
            detail: format!(" {n} ships"),
        })
    }
}
