//! The cones of one step: a VO per contact in range and per static disc, truncated at the
//! horizon, with the inflated combined radius; only cones that may reach the VCS are built.

use searoom_geometry::{
    ConeKind, VelocityObstacle, Wedge, cpa_unchecked, d_safe_unchecked, ttc_unchecked,
};

use super::manoeuvre::{self, push_port_of, track};
use super::{ContactDisc, Inflation, OwnKinematics, Shield, StaticDisc};
use crate::Vec2;
use crate::angle::{direction_angle, wrap_pi};
use crate::colreg::Encounter;
use crate::error::Result;
use crate::vessel::track::TrackCovariance;

/// What [`Shield::build`] saw: the cones of one step, built or not, and whether own ship
/// stands on for any contact.
#[derive(Debug, Clone, Copy)]
pub(super) struct InRange {
    pub(super) cones: usize,
    pub(super) standing_on: bool,
    /// The manoeuvre setting's encounters hold a stand-on role and no give-way one: own ship
    /// keeps its course and speed (Rule 17(a)(i)) rather than follow the command.
    pub(super) keep_course: bool,
}

impl Shield {
    /// The inflated radius of a cone: combined radius `r0`, relative position `p`, present
    /// relative velocity `rel`, the obstacle's largest acceleration `a`, all finite and the
    /// radius and acceleration non-negative (as [`Shield::filter`] checks them).
    pub fn inflated_radius(&self, r0: f64, p: Vec2, rel: Vec2, a: f64) -> Result<f64> {
        self.inflated_radius_tracked(r0, p, rel, a, &TrackCovariance::EXACT)
            .map(|(r, _)| r)
    }

    /// [`Shield::inflated_radius`] for a contact with the track covariance `cov`, and the
    /// `tracked` bound it holds (m, 0 in the other modes): `k sigma(t)`, `sigma(t)` the
    /// track's position deviation per axis `t` seconds ahead, `t` the time to the closest
    /// approach at the present velocities within `[0, horizon]` (the time a collision on this
    /// pass would happen at) and at most `tracked_lookahead`, `k` [`ShieldConfig::tracked_factor`](super::ShieldConfig::tracked_factor).
    pub fn inflated_radius_tracked(
        &self,
        r0: f64,
        p: Vec2,
        rel: Vec2,
        a: f64,
        cov: &TrackCovariance,
    ) -> Result<(f64, f64)> {
        let t = self.config.action_period;
        // `t` and `a` were validated with the config, `r0` and `rel` with the filter's inputs.
        let r = match self.config.inflation {
            Inflation::Tracked => {
                let ds = d_safe_unchecked(r0, rel.norm(), t, a);
                if cov.is_exact() {
                    return Ok((ds, 0.0));
                }
                let tcpa = cpa_unchecked(p, rel).tcpa;
                let ahead = if tcpa.is_finite() {
                    tcpa.clamp(0.0, self.config.horizon.min(self.config.tracked_lookahead))
                } else {
                    0.0
                };
                let bound = self.tracked_factor * cov.position_sigma_at(ahead);
                return Ok((ds + bound, bound));
            }
            Inflation::None => r0,
            Inflation::DSafe => d_safe_unchecked(r0, rel.norm(), t, a),
            Inflation::Adaptive => {
                let ds = d_safe_unchecked(r0, rel.norm(), t, a);
                let d_c = p.norm() - r0;
                let t_c = ttc_unchecked(p, rel, r0);
                self.adaptive.radius(r0, ds, d_c, t_c, t)?
            }
        };
        Ok((r, 0.0))
    }

    /// Builds the cones (and the rules and stand-on indices) of one step. With `reach` (the
    /// VCS's bounding disc), a cone that cannot reach it is counted but not built
    /// ([`VelocityObstacle::may_reach`]): the selection would drop it, and most cones are such
    /// (far contacts, whose cones are narrow and whose horizon keeps the forbidden speeds
    /// high), while building one is most of the shield's cost per contact.
    pub(super) fn build(
        &mut self,
        kind: ConeKind,
        own: &OwnKinematics,
        contacts: &[ContactDisc],
        statics: &[StaticDisc],
        roles: &[Option<Encounter>],
        reach: Option<(Vec2, f64)>,
    ) -> Result<InRange> {
        self.obstacles.clear();
        self.stand_on.clear();
        self.rules.clear();
        self.heading_rules.clear();
        let cfg = self.config;
        let v_r = own.velocity_over_ground;
        let range_sq = cfg.range.map_or(f64::INFINITY, |r| r * r);
        // Unchecked: `filter` checked the contacts and own state, and the config its horizon;
        // a radius that is not finite goes to the constructor, which reports it.
        let may_reach = |kind, p, v_o, r: f64| match reach {
            None => true,
            Some((c, rad)) => {
                !r.is_finite()
                    || VelocityObstacle::may_reach_unchecked(
                        kind,
                        p,
                        v_r,
                        v_o,
                        r,
                        cfg.horizon,
                        c,
                        rad,
                    )
            }
        };
        // Unchecked too but for the radius, whose report is the constructor's.
        let push = |out: &mut Vec<VelocityObstacle>, kind, p, v_o, r: f64| {
            if r.is_finite() {
                VelocityObstacle::push_unchecked(out, kind, p, v_r, v_o, r, cfg.horizon);
                Ok(())
            } else {
                VelocityObstacle::push_new(out, kind, p, v_r, v_o, r, cfg.horizon)
            }
        };
        let mut in_range = InRange {
            cones: 0,
            standing_on: false,
            keep_course: false,
        };
        let mut giving_way = false;
        let manoeuvre = cfg.colreg_manoeuvre.filter(|_| cfg.colreg);
        if manoeuvre.is_some() && self.remembered.len() < contacts.len() {
            self.remembered.resize(contacts.len(), None);
        }
        self.hold_horizon = cfg.rule17.tcpa;
        self.inflations.clear();
        self.inflations.resize(contacts.len(), 0.0);
        for (i, c) in contacts.iter().enumerate() {
            let p = c.position - own.position;
            // Beyond the cones' range the manoeuvre setting still follows the contact: its
            // encounters begin where the audit's do, which for large ships is several ranges
            // out, and their rules (no cone) apply from then on.
            let in_reach = p.norm_squared() <= range_sq;
            if !in_reach && manoeuvre.is_none() {
                continue;
            }
            let rel = v_r - c.velocity;
            let mut r = if in_reach {
                in_range.cones += 1;
                let (r, bound) = self.inflated_radius_tracked(
                    own.radius + c.radius,
                    p,
                    rel,
                    cfg.obstacle_accel_max,
                    &c.covariance,
                )?;
                self.inflations[i] = bound;
                if self.path_margin > 0.0 {
                    r + self.path_margin
                } else {
                    r
                }
            } else {
                0.0
            };
            let mut role = roles.get(i).copied().flatten().unwrap_or_default();
            let mut remembered = None;
            let mut risk = true;
            if let Some(m) = manoeuvre {
                // The setting acts on its own encounters, on the audit's terms.
                let dt = if self.new_step {
                    cfg.action_period
                } else {
                    0.0
                };
                let slot = &mut self.remembered[i];
                let tracked = track(slot, &m, p, v_r, c.velocity, own.radius, c.radius, dt)?;
                role = tracked.role;
                risk = tracked.risk;
                remembered = slot.filter(|s| !s.released);
                if self.pass_inflation {
                    r = r.max(tracked.pass_radius);
                }
            }
            let built = in_reach && may_reach(kind, p, c.velocity, r);
            if built {
                push(&mut self.obstacles, kind, p, c.velocity, r)?;
            }
            if !cfg.colreg {
                continue;
            }
            if remembered.is_some() {
                giving_way |= role.is_give_way();
                in_range.keep_course |= role == Encounter::CrossingStandOn;
            }
            let tcpa = cpa_unchecked(p, rel).tcpa;
            let hold_until = match (manoeuvre, remembered) {
                // Without risk the give-way ship is acting: stand on to the pass.
                (Some(_), Some(_)) if !risk => 0.0,
                (Some(m), Some(s)) if role.is_stand_on() => {
                    cfg.rule17.tcpa.min(m.early_fraction * s.tcpa)
                }
                _ => cfg.rule17.tcpa,
            };
            if role.is_give_way() {
                self.rules.push(Wedge::colreg(p, c.velocity)?);
                if let (Some(m), Some(s)) = (manoeuvre, remembered) {
                    let mut course = if s.resumed {
                        s.course
                    } else {
                        s.course - m.alteration_deg.to_radians()
                    };
                    // Beyond this interval's reach the rule would leave nothing and be
                    // relaxed: ask for the starboard edge of the reach instead.
                    if let Some((edge, width)) = self.reach_sector
                        && wrap_pi(course - edge) < 0.0
                    {
                        course = edge + (1e-6f64).min(0.5 * width);
                    }
                    push_port_of(&mut self.heading_rules, course)?;
                }
            } else if role == Encounter::CrossingStandOn
                && manoeuvre.is_some()
                && tcpa > 0.0
                && tcpa <= hold_until
            {
                // After the Rule 17 point: no alteration to port (Rule 17(c)).
                push_port_of(&mut self.heading_rules, direction_angle(v_r))?;
            }
            if in_reach && role.is_stand_on() && tcpa > hold_until {
                self.hold_horizon = self.hold_horizon.min(hold_until);
                // A cone left out stays out at the hold's shorter horizon.
                in_range.standing_on = true;
                if built {
                    self.stand_on.push(self.obstacles.len() - 1);
                }
            }
        }
        for s in statics {
            let p = s.center - own.position;
            in_range.cones += 1;
            let mut r = self.inflated_radius(own.radius + s.radius, p, v_r, 0.0)?;
            if self.path_margin > 0.0 {
                r += self.path_margin;
            }
            if may_reach(ConeKind::Vo, p, Vec2::zeros(), r) {
                push(&mut self.obstacles, ConeKind::Vo, p, Vec2::zeros(), r)?;
            }
        }
        if let (Some(m), Some(area)) = (manoeuvre, self.bounds) {
            // Within `pass_time` of travel (or the passing distance of a hull) of an edge: in
            // both rule groups, so that neither partial relaxation drops it.
            let near = (m.pass_time * v_r.norm()).max(m.pass_lengths * 2.0 * own.radius);
            manoeuvre::push_bounds(&mut self.rules, own.position, area, near)?;
            manoeuvre::push_bounds(&mut self.heading_rules, own.position, area, near)?;
            // Where the bounds rule acts, a stand-on ship short of sea room follows the
            // command again rather than keep on along or towards the edge.
            if manoeuvre::edge_gap(own.position, area) <= near {
                in_range.keep_course = false;
            }
        }
        in_range.keep_course &= !giving_way;
        // The passing-side rules first, then the manoeuvre's heading rules.
        self.side_rules = self.rules.len();
        self.rules.extend_from_slice(&self.heading_rules);
        self.new_step = false;
        Ok(in_range)
    }
}
