//! The events of a step: collisions, near misses, traffic collisions and the per-pair
//! encounter reports, computed from the true states at the end of the step.

use searoom_geometry::d_safe_unchecked;

use super::World;
use crate::colreg::{Encounter, Pose, assess_for_tracker};
use crate::vessel::sensor::Kinematics;

/// Who own ship (or a target) met.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OtherBody {
    /// A target ship: its index in [`World::targets`] and its id.
    Target {
        /// Index in [`World::targets`].
        index: usize,
        /// Scenario id.
        id: u32,
    },
    /// A static obstacle: its index in the scenario's `obstacles`.
    Obstacle {
        /// Index in the scenario's obstacles.
        index: usize,
    },
}

/// Own ship's hull overlaps another body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collision {
    /// With whom.
    pub other: OtherBody,
    /// Centre distance to the target, or own centre to the obstacle's outline (m).
    pub distance: f64,
}

/// Own ship came closer than `d_safe` without colliding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearMiss {
    /// With whom.
    pub other: OtherBody,
    /// Centre distance to the target, or own centre to the obstacle's outline (m).
    pub distance: f64,
    /// The eq. 4 threshold it fell below (m).
    pub d_safe: f64,
}

/// Two targets, or a target and an obstacle, overlap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrafficCollision {
    /// Index of the first target in [`World::targets`].
    pub target: usize,
    /// The other body (a target with a larger index, or an obstacle).
    pub other: OtherBody,
}

/// Own ship and one target at the end of a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairReport {
    /// Index of the target in [`World::targets`].
    pub index: usize,
    /// Its id.
    pub id: u32,
    /// Centre distance (m).
    pub range: f64,
    /// Time to the closest point of approach (s; negative when diverging).
    pub tcpa: f64,
    /// Distance at the closest point of approach from now on (m).
    pub dcpa: f64,
    /// Whether the risk gate holds now.
    pub risk: bool,
    /// The role held with hysteresis ([`EncounterTracker`](crate::colreg::EncounterTracker)), own ship's point of view.
    pub encounter: Encounter,
}

/// The events of one step, in buffers sized when the world was built.
#[derive(Debug, Clone, Default)]
pub struct StepEvents {
    step: u64,
    time: f64,
    collisions: Vec<Collision>,
    near_misses: Vec<NearMiss>,
    traffic_collisions: Vec<TrafficCollision>,
    traffic_collisions_dropped: usize,
    pairs: Vec<PairReport>,
    goal_distance: f64,
    goal_reached: bool,
    out_of_bounds: bool,
    time_limit: bool,
}

impl StepEvents {
    pub(super) fn with_capacity(n_targets: usize, n_obstacles: usize) -> Self {
        Self {
            collisions: Vec::with_capacity(n_targets + n_obstacles),
            near_misses: Vec::with_capacity(n_targets + n_obstacles),
            traffic_collisions: Vec::with_capacity(4 * n_targets + n_obstacles + 4),
            pairs: Vec::with_capacity(n_targets),
            ..Default::default()
        }
    }

    pub(super) fn clear(&mut self) {
        self.collisions.clear();
        self.near_misses.clear();
        self.traffic_collisions.clear();
        self.traffic_collisions_dropped = 0;
        self.pairs.clear();
    }

    /// Intervals done.
    pub fn step(&self) -> u64 {
        self.step
    }
    /// Simulated time at the end of the step (s).
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Own ship's collisions (at most one per body).
    pub fn collisions(&self) -> &[Collision] {
        &self.collisions
    }
    /// Own ship's near misses (bodies it collides with are not listed here).
    pub fn near_misses(&self) -> &[NearMiss] {
        &self.near_misses
    }
    /// Collisions among the traffic (not involving own ship).
    pub fn traffic_collisions(&self) -> &[TrafficCollision] {
        &self.traffic_collisions
    }
    /// Traffic collisions beyond the buffer's capacity, counted but not listed.
    pub fn traffic_collisions_dropped(&self) -> usize {
        self.traffic_collisions_dropped
    }
    /// One report per target, in target order.
    pub fn pairs(&self) -> &[PairReport] {
        &self.pairs
    }
    /// Own ship's centre distance to the goal (m).
    pub fn goal_distance(&self) -> f64 {
        self.goal_distance
    }
    /// Own ship is within the goal radius.
    pub fn goal_reached(&self) -> bool {
        self.goal_reached
    }
    /// Own ship is outside the bounds.
    pub fn out_of_bounds(&self) -> bool {
        self.out_of_bounds
    }
    /// The time limit is reached.
    pub fn time_limit(&self) -> bool {
        self.time_limit
    }
    /// Whether own ship collided with anything.
    pub fn collided(&self) -> bool {
        !self.collisions.is_empty()
    }
    /// Collision, goal or out of bounds: the episode ends on its own terms.
    pub fn terminated(&self) -> bool {
        self.collided() || self.goal_reached || self.out_of_bounds
    }
}

impl World {
    /// Events, encounter roles and contacts of the present state.
    pub(super) fn evaluate(&mut self, dt: f64) {
        std::mem::swap(&mut self.previous_pairs, &mut self.events.pairs);
        let Self {
            config,
            colreg,
            ships,
            obstacles,
            trackers,
            events,
            gaps,
            grid,
            absent,
            ..
        } = self;
        events.clear();
        events.step = self.step;
        events.time = self.step as f64 * self.dt;
        let own = &ships[0];
        let t_nm = config.near_miss_time;
        let own_pose = Pose {
            position: own.state.position,
            heading: own.state.heading,
            velocity: own.velocity,
        };
        for (i, target) in ships[1..].iter().enumerate() {
            if absent[i + 1] {
                // Gone: no encounter, no event, a pair that never closes.
                trackers[i] = crate::colreg::EncounterTracker::new();
                events.pairs.push(PairReport {
                    index: i,
                    id: target.id,
                    range: f64::INFINITY,
                    tcpa: f64::NEG_INFINITY,
                    dcpa: f64::INFINITY,
                    risk: false,
                    encounter: Encounter::None,
                });
                continue;
            }
            let other = OtherBody::Target {
                index: i,
                id: target.id,
            };
            let target_pose = Pose {
                position: target.state.position,
                heading: target.state.heading,
                velocity: target.velocity,
            };
            let role_held = trackers[i].role() != Encounter::None;
            let a = assess_for_tracker(&own_pose, &target_pose, colreg, role_held);
            // The assessment's range is this pair's centre distance: one root per pair.
            let distance = a.range;
            let v = own.velocity - target.velocity;
            let r_or = own.radius + target.radius;
            if distance < r_or {
                events.collisions.push(Collision { other, distance });
            } else {
                let a = config.near_miss_accel.unwrap_or(target.preset.accel_max);
                // Radii, accelerations and the time were validated with the scenario and config.
                let threshold = d_safe_unchecked(r_or, v.norm(), t_nm, a);
                if distance < threshold {
                    events.near_misses.push(NearMiss {
                        other,
                        distance,
                        d_safe: threshold,
                    });
                }
            }
            let encounter = trackers[i].update(&a, colreg, dt);
            events.pairs.push(PairReport {
                index: i,
                id: target.id,
                range: a.range,
                tcpa: a.cpa.tcpa,
                dcpa: a.cpa.dcpa,
                risk: a.risk,
                encounter,
            });
        }
        if !obstacles.is_empty() {
            let reach = d_safe_unchecked(own.radius, own.velocity.norm(), t_nm, 0.0);
            obstacles.gaps_below(own.state.position, reach, gaps);
            for &(index, gap) in gaps.iter() {
                let other = OtherBody::Obstacle { index };
                if gap < own.radius {
                    events.collisions.push(Collision {
                        other,
                        distance: gap,
                    });
                } else {
                    events.near_misses.push(NearMiss {
                        other,
                        distance: gap,
                        d_safe: reach,
                    });
                }
            }
        }
        // Traffic among itself: through the index, each pair once.
        let reach_all = 2.0 * self.max_radius;
        for i in 1..ships.len() {
            if absent[i] {
                continue;
            }
            let si = &ships[i];
            let pi = si.state.position;
            let push = |ev: &mut StepEvents, c: TrafficCollision| {
                if ev.traffic_collisions.len() < ev.traffic_collisions.capacity() {
                    ev.traffic_collisions.push(c);
                } else {
                    ev.traffic_collisions_dropped += 1;
                }
            };
            grid.for_each_candidate_from(i + 1, pi, reach_all, |j| {
                if absent[j] {
                    return;
                }
                let sj = &ships[j];
                // Squares: no root per pair (a few dozen pairs per step with 8 ships).
                let r = si.radius + sj.radius;
                if (sj.state.position - pi).norm_squared() < r * r {
                    push(
                        events,
                        TrafficCollision {
                            target: i - 1,
                            other: OtherBody::Target {
                                index: j - 1,
                                id: sj.id,
                            },
                        },
                    );
                }
            });
            if !obstacles.is_empty() {
                obstacles.gaps_below(pi, si.radius, gaps);
                for &(index, _) in gaps.iter() {
                    push(
                        events,
                        TrafficCollision {
                            target: i - 1,
                            other: OtherBody::Obstacle { index },
                        },
                    );
                }
            }
        }
        let own = &ships[0];
        events.goal_distance = (own.state.position - self.goal).norm();
        events.goal_reached = events.goal_distance <= self.goal_radius;
        events.out_of_bounds = self.bounds.is_some_and(|b| !b.contains(own.state.position));
        events.time_limit = self.step >= self.limit_steps;

        let absent = &self.absent[1..];
        let truth = self.ships[1..].iter().zip(absent).map(|(s, &gone)| {
            (!gone).then_some(Kinematics {
                position: s.state.position,
                velocity: s.velocity,
            })
        });
        let own_position = self.ships[0].state.position;
        match &mut self.tracker {
            None => self
                .sensor
                .observe_present(own_position, truth, &mut self.contacts),
            Some(tracker) => {
                self.sensor
                    .observe_present(own_position, truth, &mut self.detections);
                tracker.update(dt, &self.detections);
                self.contacts.clear();
                self.contacts.extend_from_slice(tracker.contacts());
            }
        }
    }
}
