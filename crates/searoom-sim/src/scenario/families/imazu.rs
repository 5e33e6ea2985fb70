//! The Imazu problems: the 22 standard encounter cases by bearing, course and speed.

use std::f64::consts::FRAC_PI_2;

use super::{Layout, ScenarioBuilder, bounds_around, deg, ship};
use crate::Vec2;
use crate::angle::{compass_to_enu, unit};
use crate::colreg::Encounter;
use crate::scenario::{Behaviour, OwnShipSpec, TargetSpec};

/// One Imazu target: initial relative bearing from own bow and course (compass degrees,
/// clockwise; own ship heads 000), and speed as a fraction of own ship's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImazuTarget {
    /// Relative bearing at the start (degrees); follows from course and speed.
    pub bearing_deg: f64,
    /// Course (degrees).
    pub course_deg: f64,
    /// Speed over own ship's.
    pub speed_ratio: f64,
}

const fn imazu_target(bearing_deg: f64, course_deg: f64, speed_ratio: f64) -> ImazuTarget {
    ImazuTarget {
        bearing_deg,
        course_deg,
        speed_ratio,
    }
}

/// The 22 Imazu problems, case `n` at index `n - 1` (see the module docs for the source).
pub const IMAZU_CASES: [&[ImazuTarget]; 22] = [
    &[imazu_target(0.0, 180.0, 1.0)],
    &[imazu_target(45.0, 270.0, 1.0)],
    &[imazu_target(0.0, 0.0, 0.7)],
    &[imazu_target(292.5, 45.0, 1.0)],
    &[
        imazu_target(0.0, 180.0, 1.0),
        imazu_target(45.0, 270.0, 1.0),
    ],
    &[
        imazu_target(85.0, 350.0, 1.0),
        imazu_target(67.5, 315.0, 1.0),
    ],
    &[imazu_target(0.0, 0.0, 0.7), imazu_target(67.5, 315.0, 1.0)],
    &[
        imazu_target(0.0, 180.0, 1.0),
        imazu_target(45.0, 270.0, 1.0),
    ],
    &[
        imazu_target(75.0, 330.0, 1.0),
        imazu_target(45.0, 270.0, 1.0),
    ],
    &[
        imazu_target(45.0, 270.0, 1.0),
        imazu_target(277.5, 15.0, 1.0),
    ],
    &[
        imazu_target(315.0, 90.0, 1.0),
        imazu_target(75.0, 330.0, 1.0),
    ],
    &[
        imazu_target(67.5, 315.0, 1.0),
        imazu_target(85.0, 350.0, 1.0),
    ],
    &[
        imazu_target(0.0, 180.0, 1.0),
        imazu_target(275.0, 10.0, 1.0),
        imazu_target(292.5, 45.0, 1.0),
    ],
    &[
        imazu_target(85.0, 350.0, 1.0),
        imazu_target(67.5, 315.0, 1.0),
        imazu_target(45.0, 270.0, 1.0),
    ],
    &[
        imazu_target(0.0, 0.0, 0.7),
        imazu_target(67.5, 315.0, 1.0),
        imazu_target(45.0, 270.0, 1.0),
    ],
    &[
        imazu_target(292.5, 45.0, 1.0),
        imazu_target(315.0, 90.0, 1.0),
        imazu_target(45.0, 270.0, 1.0),
    ],
    &[
        imazu_target(0.0, 0.0, 0.7),
        imazu_target(275.0, 10.0, 1.0),
        imazu_target(67.5, 315.0, 1.0),
    ],
    &[
        imazu_target(22.5, 225.0, 1.0),
        imazu_target(82.5, 345.0, 1.0),
        imazu_target(75.0, 330.0, 1.0),
    ],
    &[
        imazu_target(277.5, 15.0, 1.0),
        imazu_target(82.5, 345.0, 1.0),
        imazu_target(22.5, 225.0, 1.0),
    ],
    &[
        imazu_target(0.0, 0.0, 0.7),
        imazu_target(82.5, 345.0, 1.0),
        imazu_target(45.0, 270.0, 1.0),
    ],
    &[
        imazu_target(82.5, 345.0, 1.0),
        imazu_target(277.5, 15.0, 1.0),
        imazu_target(45.0, 270.0, 1.0),
    ],
    &[
        imazu_target(0.0, 0.0, 0.7),
        imazu_target(67.5, 315.0, 1.0),
        imazu_target(45.0, 270.0, 1.0),
    ],
];

/// The encounter of Imazu cases 1-4 (one target each).
pub fn imazu_encounter(case: u8) -> Option<Encounter> {
    match case {
        1 => Some(Encounter::HeadOn),
        2 => Some(Encounter::CrossingGiveWay),
        3 => Some(Encounter::Overtaking),
        4 => Some(Encounter::CrossingStandOn),
        _ => None,
    }
}

impl ScenarioBuilder<'_> {
    pub(super) fn imazu(&mut self, case: u8) -> Layout {
        let s = self.scale;
        let v = s.imazu_speed;
        let t = s.imazu_time;
        let own_heading = FRAC_PI_2;
        let own = Vec2::new(0.0, -v * t);
        let mut points = vec![own, Vec2::new(0.0, v * t)];
        let targets = IMAZU_CASES[usize::from(case - 1)]
            .iter()
            .enumerate()
            .map(|(i, target)| {
                let heading = compass_to_enu(deg(target.course_deg));
                let speed = v * target.speed_ratio;
                let start = -unit(heading) * (speed * t);
                points.extend([start, -start]);
                TargetSpec {
                    ship: ship(s, Some(i as u32 + 1), start, heading, speed),
                    behaviour: Behaviour::ConstantVelocity,
                }
            })
            .collect();
        Layout {
            own: OwnShipSpec {
                ship: ship(s, None, own, own_heading, v),
                goal: [0.0, v * t],
                goal_radius: s.goal_radius,
            },
            targets,
            obstacles: Vec::new(),
            time_limit: 4.0 * t,
            bounds: bounds_around(&points, s.margin),
            detail: format!(" case {case}"),
        }
    }
}
