//! Target-ship behaviours: what each target commands its autopilot every decision interval.
//! Targets then move by the same vessel dynamics as own ship ([`crate::advance`]).
//!
//! - `constant_velocity` and `non_compliant: ignore`: hold the initial heading and speed.
//! - `waypoints`: line-of-sight guidance. The desired course over ground points from the ship's
//!   cross-track position `lookahead` metres down the leg, `chi = leg + atan(-e / lookahead)`
//!   (`e` the cross-track error, positive left of the leg), and the heading crabs against the
//!   drift so that the track over ground follows `chi`. The next waypoint is taken within the
//!   acceptance radius or once the ship is abeam of the leg's end; a cyclic route starts again,
//!   an open one ends holding its last course as its heading.
//! - `colreg`: follows its route (or initial course) through its own planner, the one own
//!   ship's `vo` policy uses: a [`crate::Shield`] in the COLREG manoeuvre setting
//!   ([`planner_config`]: the behaviour's cone kind, the passing-side rules, the setting's
//!   encounters, alteration, Rule 17 hold and pass distance), with the route velocity as the
//!   command, the target's own reachable set as the VCS, its nearest
//!   [`MAX_PLANNED_CONTACTS`] neighbours within [`TrafficConfig::awareness_range`] as contacts
//!   (own ship too) and its nearest [`MAX_PLANNED_STATICS`] static discs within
//!   [`TrafficConfig::static_horizon`] of travel. A target with no neighbour near risk, no
//!   static disc on its route and no encounter remembered keeps its route without a selection
//!   (see `planner`).
//! - `non_compliant: wrong_way`: the earlier rule-based avoidance with its side constraint
//!   mirrored, so that it turns to port when it should give way, and it never acts as the
//!   stand-on ship. Per neighbour it holds an [`EncounterTracker`] role from its own point of
//!   view (at most [`MAX_ENGAGED`] at once); for a role that must act it takes the nearest
//!   velocity, at the route speed, to the route velocity that lies outside (a) the
//!   neighbour's cone with radius [`TrafficConfig::pass_distance`], truncated at the encounter
//!   horizon, and (b), while the pair still closes, the side constraint: the quarter-plane of
//!   relative velocities that close while passing with the neighbour on the port side (the
//!   wrong one), as an untruncated cone of half-angle 45 degrees about `p` turned 45 degrees
//!   to starboard. The selection is the geometry crate's exact [`safe_velocity`] over a
//!   fixed-speed circle; a turn smaller than [`TrafficConfig::min_alteration_deg`] is enlarged
//!   to it when that is as clear, and once chosen it is held while it stays clear and the
//!   avoided ship is not yet past its closest approach.
//! - `anchored`: speed zero, does not move (the anchor holds it against the current).
//! - `rogue`: holds course and speed, then turns once onto a collision course with own ship
//!   ([`rogue`]).
//!
//! Neighbours are own ship and every other target, seen as they truly are (targets have no
//! sensor model); new neighbours are found through the world's spatial index within
//! [`TrafficConfig::awareness_range`].
//!
//! Uses `scenario` (the behaviour schema), `sea` (obstacles, the grid), `colreg`, `vessel` and
//! the shared files; `world` steps the traffic, nothing here uses `world`.

mod planner;
pub mod rogue;
mod route;

use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_4, PI};

use searoom_geometry::{
    ConeKind, SelectionScratch, Vcs, VelocityObstacle, cpa_unchecked, safe_velocity, ttc_unchecked,
};

use crate::Vec2;
use crate::angle::{unit, wrap_pi};
use crate::colreg::{Assessment, ColregConfig, Encounter, EncounterTracker, Pose, assess};
use crate::scenario::{Behaviour, NonCompliance};
use crate::sea::obstacles::{ObstacleDisc, Obstacles};
use crate::sea::spatial::HashGrid;
use crate::shield::ShieldConfig;
use crate::vessel::{Command, VesselPreset, VesselState};
pub use planner::planner_config;
pub use planner::{MAX_PLANNED_CONTACTS, MAX_PLANNED_STATICS};
use planner::{Planner, PlannerScratch, Situation};
use rogue::Rogue;
use route::{Route, crab, los_course, rotate};

/// Into `out`: the ships other than `me` within `range` of it (in the grid's order).
fn neighbours(grid: &HashGrid, ships: &[ShipView], me: usize, range: f64, out: &mut Vec<usize>) {
    let pos = ships[me].state.position;
    out.clear();
    grid.for_each_candidate(pos, range, |j| {
        if j != me && (ships[j].state.position - pos).norm_squared() <= range * range {
            out.push(j);
        }
    });
}

/// Most neighbours one target holds an encounter role with at the same time.
pub const MAX_ENGAGED: usize = 8;

/// Most static-obstacle discs one target avoids at the same time (the nearest are kept).
pub const MAX_STATIC_CONES: usize = 16;

/// Traffic parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrafficConfig {
    /// Range within which targets look for new encounters (m). Default 1000 m, the range
    /// beyond which a risk-free pair counts as clear by the encounter defaults.
    pub awareness_range: f64,
    /// Rule 17 point at the latest: a stand-on `colreg` target holds course and speed until
    /// the give-way ship's `tcpa` has fallen to half its value at onset or to this, whichever
    /// comes first (s; the planner's `rule17.tcpa`). Default 60 s: late enough that the
    /// give-way ship has clearly not acted, early enough for a small craft to avoid.
    pub stand_on_act_tcpa: f64,
    /// Passing distance a `wrong_way` target keeps when it avoids (m, the cone radius; never
    /// less than the two collision radii). `None`: 1.2 times the encounter risk distance
    /// `d_min`. (A `colreg` target passes at its planner's passing distance.)
    pub pass_distance: Option<f64>,
    /// Default LOS lookahead in ship lengths.
    pub lookahead_lengths: f64,
    /// Waypoint acceptance radius in ship lengths (at least one interval's run).
    pub acceptance_lengths: f64,
    /// A colreg target avoids static obstacles its route velocity would hit within this (s);
    /// discs beyond this much travel are not its contacts.
    pub static_horizon: f64,
    /// Smallest course alteration of an avoiding target, when it is clear of every cone
    /// (degrees). Default 20: the size at which rule monitors count a manoeuvre as apparent.
    /// (`wrong_way` targets; a `colreg` target alters as its planner's manoeuvre setting says.)
    pub min_alteration_deg: f64,
}

impl Default for TrafficConfig {
    fn default() -> Self {
        Self {
            awareness_range: 1000.0,
            stand_on_act_tcpa: 60.0,
            pass_distance: None,
            lookahead_lengths: 4.0,
            acceptance_lengths: 2.0,
            static_horizon: 60.0,
            min_alteration_deg: 20.0,
        }
    }
}

/// A target's behaviour, without its parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BehaviourKind {
    /// Holds course and speed.
    ConstantVelocity,
    /// LOS waypoint following.
    Waypoints,
    /// COLREG-compliant avoidance.
    Colreg,
    /// Non-compliant: holds course and speed whatever happens.
    Ignore,
    /// Non-compliant: turns to port when it should give way.
    WrongWay,
    /// Stationary.
    Anchored,
    /// Turns onto a collision course with own ship at its moment.
    Rogue,
}

impl BehaviourKind {
    /// Snake-case name.
    pub fn name(self) -> &'static str {
        match self {
            BehaviourKind::ConstantVelocity => "constant_velocity",
            BehaviourKind::Waypoints => "waypoints",
            BehaviourKind::Colreg => "colreg",
            BehaviourKind::Ignore => "ignore",
            BehaviourKind::WrongWay => "wrong_way",
            BehaviourKind::Anchored => "anchored",
            BehaviourKind::Rogue => "rogue",
        }
    }
}

/// One held encounter of a target with a neighbour.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Engagement {
    /// The neighbour's ship index in the world (0 is own ship).
    pub other: usize,
    /// The role from the target's point of view.
    pub tracker: EncounterTracker,
    /// Whether the target is acting (give-way, or stand-on past the Rule 17 trigger).
    pub acting: bool,
}

/// A target's behaviour state.
#[derive(Debug, Clone)]
pub struct Agent {
    kind: BehaviourKind,
    speed: f64,
    course: f64,
    route: Option<Route>,
    cone: ConeKind,
    horizon: f64,
    engaged: [Engagement; MAX_ENGAGED],
    n_engaged: usize,
    /// Heading of the avoidance manoeuvre under way.
    avoiding: Option<f64>,
    /// A `colreg` target's planner (boxed: the other behaviours have none).
    planner: Option<Box<Planner>>,
    /// A rogue's moment and turn.
    rogue: Option<Rogue>,
}

impl Agent {
    /// The behaviour.
    pub fn kind(&self) -> BehaviourKind {
        self.kind
    }

    /// The encounters held now by a `wrong_way` target (a `colreg` one's are its planner's,
    /// [`Agent::encounters`]).
    pub fn engagements(&self) -> &[Engagement] {
        &self.engaged[..self.n_engaged]
    }

    /// The encounters the target holds now, as (ship index, role from its point of view).
    pub fn encounters(&self) -> impl Iterator<Item = (usize, Encounter)> + '_ {
        let planned = self.planner.iter().flat_map(|p| p.encounters());
        let engaged = self
            .engagements()
            .iter()
            .map(|e| (e.other, e.tracker.role()));
        planned.chain(engaged)
    }

    /// Index of the next waypoint, for route followers.
    pub fn next_waypoint(&self) -> Option<usize> {
        self.route.filter(|r| !r.done).map(|r| r.next)
    }

    /// Whether an open route has been completed.
    pub fn route_done(&self) -> bool {
        self.route.is_some_and(|r| r.done)
    }
}

/// What a decision sees of one ship.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShipView {
    /// True state.
    pub state: VesselState,
    /// Velocity over ground (m/s).
    pub velocity: Vec2,
    /// Collision radius (m).
    pub radius: f64,
}

impl ShipView {
    fn pose(&self) -> Pose {
        Pose {
            position: self.state.position,
            heading: self.state.heading,
            velocity: self.velocity,
        }
    }
}

/// The behaviours of all targets and their shared buffers.
#[derive(Debug, Clone)]
pub struct Traffic {
    agents: Vec<Agent>,
    waypoints: Vec<Vec2>,
    scratch: SelectionScratch,
    cones: Vec<VelocityObstacle>,
    candidates: Vec<usize>,
    static_near: Vec<ObstacleDisc>,
    planner_scratch: PlannerScratch,
}

/// Everything a decision depends on besides the ships.
#[derive(Debug, Clone, Copy)]
pub struct Context<'a> {
    /// Encounter thresholds.
    pub colreg: &'a ColregConfig,
    /// Traffic parameters.
    pub traffic: &'a TrafficConfig,
    /// Decision interval (s).
    pub dt: f64,
}

impl Traffic {
    /// Behaviour states for targets with the given presets, initial states and behaviours,
    /// among `obstacles`. An error names the planner setting that is out of range (the
    /// scenario's `dt` or a target's `horizon`), rather than leave that target without its
    /// planner.
    pub fn new(
        targets: &[(VesselPreset, VesselState, &Behaviour)],
        obstacles: &Obstacles,
        colreg: &ColregConfig,
        config: &TrafficConfig,
        dt: f64,
    ) -> crate::Result<Self> {
        let mut waypoints = Vec::new();
        let mut agents = Vec::with_capacity(targets.len());
        let mut avoids_static = false;
        for (preset, state, behaviour) in targets {
            let length = preset.length;
            let mut route = |pts: &[[f64; 2]], speed: f64, lookahead: Option<f64>, cyclic| {
                if pts.is_empty() {
                    return None;
                }
                let first = waypoints.len();
                waypoints.extend(pts.iter().map(|p| Vec2::new(p[0], p[1])));
                Some(Route {
                    first,
                    len: pts.len(),
                    next: 0,
                    prev: state.position,
                    cyclic,
                    lookahead: lookahead.unwrap_or(config.lookahead_lengths * length),
                    acceptance: (config.acceptance_lengths * length).max(speed * dt),
                    done: false,
                })
            };
            let mut agent = Agent {
                kind: BehaviourKind::ConstantVelocity,
                speed: state.speed,
                course: state.heading,
                route: None,
                cone: ConeKind::Vo,
                horizon: colreg.t_max,
                engaged: [Engagement::default(); MAX_ENGAGED],
                n_engaged: 0,
                avoiding: None,
                planner: None,
                rogue: None,
            };
            match behaviour {
                Behaviour::ConstantVelocity => {}
                Behaviour::Waypoints {
                    waypoints: pts,
                    speed,
                    lookahead,
                    cyclic,
                } => {
                    agent.kind = BehaviourKind::Waypoints;
                    agent.speed = speed.unwrap_or(state.speed);
                    agent.route = route(pts, agent.speed, *lookahead, *cyclic);
                }
                Behaviour::Colreg {
                    cone,
                    horizon,
                    waypoints: pts,
                } => {
                    agent.kind = BehaviourKind::Colreg;
                    agent.cone = (*cone).into();
                    agent.horizon = horizon.unwrap_or(colreg.t_max);
                    agent.route = route(pts, agent.speed, None, false);
                    let shield = planner_config(
                        agent.cone,
                        horizon.unwrap_or(ShieldConfig::default().horizon),
                        config.stand_on_act_tcpa,
                        dt,
                    );
                    agent.planner = Some(Box::new(Planner::new(shield, *preset)?));
                    avoids_static = true;
                }
                Behaviour::NonCompliant { mode } => {
                    agent.kind = match mode {
                        NonCompliance::Ignore => BehaviourKind::Ignore,
                        NonCompliance::WrongWay => BehaviourKind::WrongWay,
                    };
                }
                Behaviour::Anchored => {
                    agent.kind = BehaviourKind::Anchored;
                    agent.speed = 0.0;
                }
                Behaviour::Rogue { turn_at } => {
                    agent.kind = BehaviourKind::Rogue;
                    agent.rogue = Some(Rogue::new(*turn_at));
                }
            }
            agents.push(agent);
        }
        // Only ships that avoid run selections: constant-velocity traffic needs no buffers.
        let avoiding = agents
            .iter()
            .any(|a| matches!(a.kind, BehaviourKind::Colreg | BehaviourKind::WrongWay));
        let n_cones = if avoiding {
            2 * MAX_ENGAGED + MAX_STATIC_CONES
        } else {
            0
        };
        Ok(Self {
            agents,
            waypoints,
            scratch: if avoiding {
                SelectionScratch::with_capacity(n_cones)
            } else {
                SelectionScratch::new()
            },
            cones: Vec::with_capacity(n_cones),
            candidates: Vec::with_capacity(targets.len() + 1),
            static_near: Vec::with_capacity(if avoids_static {
                obstacles.shield_disc_count()
            } else {
                0
            }),
            planner_scratch: if avoids_static {
                PlannerScratch::with_capacity(MAX_PLANNED_CONTACTS, MAX_PLANNED_STATICS)
            } else {
                PlannerScratch::default()
            },
        })
    }

    /// The behaviour states, in target order.
    pub fn agents(&self) -> &[Agent] {
        &self.agents
    }

    /// Route waypoints of target `t` (empty without a route).
    pub fn route(&self, t: usize) -> &[Vec2] {
        match self.agents[t].route {
            Some(r) => &self.waypoints[r.first..r.first + r.len],
            None => &[],
        }
    }

    /// Whether target `t` stays where it is.
    pub fn is_anchored(&self, t: usize) -> bool {
        self.agents[t].kind == BehaviourKind::Anchored
    }

    /// The command target `t` holds for the whole episode, when it never decides anything
    /// (constant velocity or ignoring everyone, without a route): [`Traffic::decide`] would
    /// return it every step.
    pub fn fixed_command(&self, t: usize) -> Option<Command> {
        let a = &self.agents[t];
        let holds = matches!(
            a.kind,
            BehaviourKind::ConstantVelocity | BehaviourKind::Ignore
        ) && a.route.is_none();
        holds.then_some(Command {
            speed: a.speed,
            heading: a.course,
        })
    }

    /// Target `t`'s command for the coming interval. `me` is its ship index in `ships` (own
    /// ship is index 0), `grid` indexes every ship's position, `drift` acts on it.
    #[allow(clippy::too_many_arguments)]
    pub fn decide(
        &mut self,
        t: usize,
        me: usize,
        ships: &[ShipView],
        grid: &HashGrid,
        obstacles: &Obstacles,
        drift: Vec2,
        cx: &Context<'_>,
    ) -> Command {
        let Self {
            agents,
            waypoints,
            scratch,
            cones,
            candidates,
            static_near,
            planner_scratch,
        } = self;
        let agent = &mut agents[t];
        let my = ships[me];
        let pos = my.state.position;
        // On a route the course is over ground and the heading crabs against the drift;
        // otherwise the ship holds its heading and drifts with the water.
        let mut heading = agent.course;
        if let Some(route) = agent.route.as_mut()
            && let Some(c) = los_course(route, pos, waypoints)
        {
            agent.course = c;
            heading = crab(c, drift, agent.speed);
        }
        let reference = Command {
            speed: agent.speed,
            heading,
        };
        match agent.kind {
            BehaviourKind::Anchored => {
                return Command {
                    speed: 0.0,
                    heading: my.state.heading,
                };
            }
            BehaviourKind::Colreg | BehaviourKind::WrongWay => {}
            BehaviourKind::Rogue => {
                return agent.rogue.as_mut().map_or(reference, |r| {
                    r.decide(&my, &ships[0], agent.speed, drift, reference, cx.dt)
                });
            }
            _ => return reference,
        }
        if let Some(planner) = agent.planner.as_deref_mut() {
            neighbours(grid, ships, me, cx.traffic.awareness_range, candidates);
            let range_sq = |j: &usize| (ships[*j].state.position - pos).norm_squared();
            if candidates.len() > MAX_PLANNED_CONTACTS {
                candidates.select_nth_unstable_by(MAX_PLANNED_CONTACTS, |a, b| {
                    range_sq(a).total_cmp(&range_sq(b)).then(a.cmp(b))
                });
                candidates.truncate(MAX_PLANNED_CONTACTS);
            }
            candidates.sort_unstable();
            let h = cx.traffic.static_horizon;
            if obstacles.is_empty() {
                static_near.clear();
            } else {
                obstacles.shield_discs_within(pos, agent.speed * h + 2.0 * my.radius, static_near);
                if static_near.len() > MAX_PLANNED_STATICS {
                    let gap = |d: &ObstacleDisc| (d.disc.center - pos).norm() - d.disc.radius;
                    static_near.select_nth_unstable_by(MAX_PLANNED_STATICS, |a, b| {
                        gap(a).total_cmp(&gap(b))
                    });
                    static_near.truncate(MAX_PLANNED_STATICS);
                }
            }
            let situation = Situation {
                me,
                ships,
                candidates,
                statics: static_near,
                reference,
                drift,
                dt: cx.dt,
                static_horizon: h,
            };
            return planner.decide(&situation, planner_scratch);
        }

        // Roles: update the held ones, release the finished, take up new risks.
        let me_pose = my.pose();
        let mut assessed: [Option<Assessment>; MAX_ENGAGED] = [None; MAX_ENGAGED];
        let mut k = 0;
        while k < agent.n_engaged {
            let e = &mut agent.engaged[k];
            let a = assess(&me_pose, &ships[e.other].pose(), cx.colreg);
            if e.tracker.update(&a, cx.colreg, cx.dt) == Encounter::None {
                agent.n_engaged -= 1;
                agent.engaged[k] = agent.engaged[agent.n_engaged];
                assessed[k] = assessed[agent.n_engaged];
                continue;
            }
            assessed[k] = Some(a);
            k += 1;
        }
        neighbours(grid, ships, me, cx.traffic.awareness_range, candidates);
        candidates.sort_unstable();
        for &j in candidates.iter() {
            if agent.n_engaged == MAX_ENGAGED {
                break;
            }
            if agent.engagements().iter().any(|e| e.other == j) {
                continue;
            }
            // The risk gate alone first: most neighbours pass clear and need no bearings.
            let cpa = cpa_unchecked(
                ships[j].state.position - pos,
                my.velocity - ships[j].velocity,
            );
            if !(cpa.tcpa >= 0.0 && cpa.tcpa <= cx.colreg.t_max && cpa.dcpa <= cx.colreg.d_min) {
                continue;
            }
            let a = assess(&me_pose, &ships[j].pose(), cx.colreg);
            if a.risk {
                let mut tracker = EncounterTracker::new();
                tracker.update(&a, cx.colreg, cx.dt);
                agent.engaged[agent.n_engaged] = Engagement {
                    other: j,
                    tracker,
                    acting: false,
                };
                assessed[agent.n_engaged] = Some(a);
                agent.n_engaged += 1;
            }
        }

        // Cones of the encounters that call for action.
        let side = if agent.kind == BehaviourKind::WrongWay {
            -1.0
        } else {
            1.0
        };
        let pass = cx.traffic.pass_distance.unwrap_or(1.2 * cx.colreg.d_min);
        cones.clear();
        let mut closing = false;
        for (e, a) in agent.engaged[..agent.n_engaged].iter_mut().zip(&assessed) {
            let role = e.tracker.role();
            let act = if role.is_give_way() {
                true
            } else if role.is_stand_on() && agent.kind == BehaviourKind::Colreg {
                e.acting || a.is_some_and(|a| a.risk && a.cpa.tcpa <= cx.traffic.stand_on_act_tcpa)
            } else {
                false
            };
            e.acting = act;
            if !act {
                continue;
            }
            closing |= a.is_some_and(|a| a.cpa.tcpa > 0.0);
            let other = ships[e.other];
            let p = other.state.position - pos;
            let r = pass.max(my.radius + other.radius);
            // Only in a head-on encounter is the other ship expected to share the avoidance;
            // otherwise it stands on (or has failed to give way), so the full VO applies.
            let kind = if role == Encounter::HeadOn {
                agent.cone
            } else {
                ConeKind::Vo
            };
            if let Ok(c) =
                VelocityObstacle::new(kind, p, my.velocity, other.velocity, r, agent.horizon)
            {
                cones.push(c);
            }
            // The side constraint only binds while the pair still closes.
            let n = p.norm();
            if n > 0.0 && a.is_some_and(|a| a.cpa.tcpa > 0.0) {
                let axis = rotate(p / n, side * FRAC_PI_4);
                if let Ok(c) =
                    VelocityObstacle::vo(axis, other.velocity, FRAC_1_SQRT_2, f64::INFINITY)
                {
                    cones.push(c);
                }
            }
        }
        let v_ref = unit(heading) * agent.speed + drift;
        if agent.kind == BehaviourKind::Colreg && !obstacles.is_empty() {
            let h = cx.traffic.static_horizon;
            obstacles.shield_discs_within(pos, agent.speed * h + my.radius, static_near);
            let mut added = 0;
            for d in static_near.iter() {
                let p = d.disc.center - pos;
                let r = my.radius + d.disc.radius + my.radius;
                if added < MAX_STATIC_CONES && ttc_unchecked(p, v_ref, r) <= h {
                    if let Ok(c) = VelocityObstacle::vo(p, Vec2::zeros(), r, h) {
                        cones.push(c);
                        added += 1;
                    }
                }
            }
        }
        let free = |u: Vec2| !cones.iter().any(|c| c.contains(u));
        let ref_free = free(v_ref);
        // Hold a manoeuvre once chosen while it stays clear and the ship it avoids is not yet
        // past (Rule 8(d)), so the turn is one clear alteration rather than a creep along the
        // cone's leg or a premature return.
        if let Some(h) = agent.avoiding
            && (closing || !ref_free)
            && free(unit(h) * agent.speed + drift)
        {
            return Command {
                speed: agent.speed,
                heading: h,
            };
        }
        if ref_free {
            agent.avoiding = None;
            return reference;
        }
        let Ok(vcs) = Vcs::new(drift, my.state.heading, PI, agent.speed, agent.speed) else {
            return reference;
        };
        match safe_velocity(v_ref, &vcs, cones, scratch) {
            Ok(s) => {
                let mut c = Command::from_velocity_over_ground(s.velocity, drift, heading);
                // Rule 8(b): an alteration large enough to be readily apparent, when that is
                // just as clear of every cone.
                let min = cx.traffic.min_alteration_deg.to_radians();
                let turn = -side * wrap_pi(c.heading - heading);
                if turn >= 0.0 && turn < min {
                    let h = heading - side * min;
                    if free(unit(h) * agent.speed + drift) {
                        c.heading = h;
                    }
                }
                agent.avoiding = Some(c.heading);
                c
            }
            Err(_) => reference,
        }
    }
}
