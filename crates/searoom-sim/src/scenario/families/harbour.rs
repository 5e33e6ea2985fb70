//! The `harbour` family: a basin with breakwaters, moored traffic and a channel.

use std::f64::consts::{FRAC_PI_2, PI};

use rand::RngExt;

use super::{Layout, ScenarioBuilder, bounds_around, ship, to_point};
use crate::Vec2;
use crate::angle::direction_angle;
use crate::scenario::{Behaviour, OwnShipSpec, StaticObstacle, TargetSpec};

impl ScenarioBuilder<'_> {
    pub(super) fn harbour(&mut self) -> Layout {
        let s = self.scale;
        let k = s.harbour_factor();
        let rotation = self.rng.random_range(-PI..PI);
        let (sin, cos) = rotation.sin_cos();
        // Layout frame: breakwater along x at y = 0, basin to the south; scaled, then rotated.
        let at = |x: f64, y: f64| Vec2::new(k * (cos * x - sin * y), k * (sin * x + cos * y));
        let pts = |p: &[(f64, f64)]| {
            p.iter()
                .map(|&(x, y)| to_point(at(x, y)))
                .collect::<Vec<_>>()
        };
        let width = self.uniform((25.0, 50.0));
        let centre = self.uniform((-80.0, 80.0));
        let r = 4.0;
        let (west, east) = (centre - 0.5 * width - r, centre + 0.5 * width + r);
        let mut obstacles = vec![
            StaticObstacle::DiscChain {
                points: pts(&[(-400.0, 0.0), (west, 0.0)]),
                radius: k * r,
            },
            StaticObstacle::DiscChain {
                points: pts(&[(east, 0.0), (400.0, 0.0)]),
                radius: k * r,
            },
            StaticObstacle::DiscChain {
                points: pts(&[(-400.0, 0.0), (-400.0, -350.0)]),
                radius: k * r,
            },
            StaticObstacle::DiscChain {
                points: pts(&[(400.0, 0.0), (400.0, -350.0)]),
                radius: k * r,
            },
            StaticObstacle::Polygon {
                vertices: pts(&[
                    (-400.0, -400.0),
                    (400.0, -400.0),
                    (400.0, -350.0),
                    (-400.0, -350.0),
                ]),
            },
        ];
        let pier_x = if self.rng.random_bool(0.5) {
            250.0
        } else {
            -280.0
        };
        obstacles.push(StaticObstacle::Polygon {
            vertices: pts(&[
                (pier_x, -350.0),
                (pier_x + 30.0, -350.0),
                (pier_x + 30.0, -150.0),
                (pier_x, -150.0),
            ]),
        });
        let half = 0.5 * width + 10.0;
        for y in [40.0, 100.0] {
            for x in [centre - half, centre + half] {
                obstacles.push(StaticObstacle::Disc {
                    center: to_point(at(x, y)),
                    radius: k,
                });
            }
        }

        let own_local = (self.uniform((-150.0, 150.0)), -250.0);
        let goal_local = (self.uniform((-200.0, 200.0)), 320.0);
        let own = at(own_local.0, own_local.1);
        let goal = at(goal_local.0, goal_local.1);
        let gap = at(centre, 0.0);
        let own_heading = direction_angle(gap - own);
        let v_own = self.uniform((1.5, 3.0));
        let inbound_local = (centre + self.uniform((-0.25 * width, 0.25 * width)), 300.0);
        let west_local = (-450.0, self.uniform((140.0, 260.0)));
        let east_local = (450.0, self.uniform((140.0, 260.0)));
        let targets_local = [
            (inbound_local, -FRAC_PI_2, self.uniform((1.5, 3.0))),
            (west_local, 0.0, self.uniform((2.0, 4.0))),
            (east_local, PI, self.uniform((2.0, 4.0))),
        ];
        let mut targets: Vec<TargetSpec> = targets_local
            .iter()
            .enumerate()
            .map(|(i, &((x, y), heading, v))| TargetSpec {
                ship: ship(s, Some(i as u32 + 1), at(x, y), heading + rotation, v),
                behaviour: Behaviour::ConstantVelocity,
            })
            .collect();
        // Anchored in the basin, clear of own ship and the structures.
        let anchored = loop {
            let p = at(self.uniform((-300.0, 300.0)), self.uniform((-300.0, -80.0)));
            if (p - own).norm() >= 40.0 * k
                && obstacles.iter().all(|o| o.signed_distance(p) >= 15.0 * k)
            {
                break p;
            }
        };
        targets.push(TargetSpec {
            ship: ship(s, Some(4), anchored, self.rng.random_range(-PI..PI), 0.0),
            behaviour: Behaviour::Anchored,
        });
        // Isolated buoys beyond the traffic lanes, off the channel and clear of the goal and
        // the inbound ship.
        let buoys = self.rng.random_range(0..=3usize);
        let mut laid = 0;
        while laid < buoys {
            let (x, y) = (self.uniform((-380.0, 380.0)), self.uniform((290.0, 420.0)));
            let p = (x, y);
            let far = |q: (f64, f64)| (q.0 - p.0).hypot(q.1 - p.1) >= 30.0;
            if (x - centre).abs() > 0.5 * width + 20.0 && far(goal_local) && far(inbound_local) {
                obstacles.push(StaticObstacle::Disc {
                    center: to_point(at(x, y)),
                    radius: 1.5 * k,
                });
                laid += 1;
            }
        }
        let corners = [
            at(-500.0, -420.0),
            at(500.0, -420.0),
            at(500.0, 480.0),
            at(-500.0, 480.0),
        ];
        let passage = (gap - own).norm() + (goal - gap).norm();
        Layout {
            own: OwnShipSpec {
                ship: ship(s, None, own, own_heading, v_own),
                goal: to_point(goal),
                goal_radius: s.goal_radius,
            },
            targets,
            obstacles,
            time_limit: (3.0 * passage / v_own).ceil(),
            bounds: bounds_around(&corners, 0.0),
            detail: format!(" passage {:.0} m", k * width),
        }
    }
}
