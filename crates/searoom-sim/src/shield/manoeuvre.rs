//! The COLREG manoeuvre setting: the shield's own view of each encounter (on the audit's
//! terms) and the rules that keep own ship's conduct in it compliant.
//!
//! The setting tracks its encounters itself rather than taking the environment's roles: onset,
//! role and end follow [`crate::colreg::audit`] (the passing distance and horizon scaled with
//! the ships' sizes and speeds, the role classified at onset and held until past and clear),
//! so that what the shield acts on is what the audit judges. Own course over ground stands for
//! own heading, the contact's course over ground for its heading.

use serde::{Deserialize, Serialize};

use searoom_geometry::{
    ConeKind, REL_SPEED_SQ_EPS, SafeVelocity, Vcs, Wedge, cpa_unchecked,
    safe_velocity_with_rules_untimed,
};

use super::{ContactDisc, OwnKinematics, Shield, StaticDisc};

use crate::Vec2;
use crate::angle::{course_difference, direction_angle, relative_bearing, wrap_pi};
use crate::colreg::audit::AuditConfig;
use crate::colreg::{ColregConfig, Encounter, classify_sector};
use crate::error::{Result, invalid, positive};

/// The COLREG manoeuvre setting ([`super::ShieldConfig::colreg_manoeuvre`]): the shield keeps
/// own ship inside what a seaman would call compliant, as the encounter audit
/// ([`crate::colreg::audit`]) judges it, while safety still comes first.
///
/// - Encounters: the setting's own, on the audit's terms (module docs), with the passing
///   distance `d_pass = max(pass_lengths * 2 r_max, pass_time * v_max)` (twice the larger
///   collision radius for the larger length) and onset at `dcpa <= d_pass`, as the audit's.
/// - Give-way (head-on, crossing give-way, overtaking): the contact's cone radius is at least
///   `pass_margin * d_pass`, and own course over ground must lie at least `alteration_deg` to
///   starboard of the course at onset (as far as one interval reaches: one early, readily
///   apparent alteration), held until that course would pass well clear and astern, or for
///   `hold_time`; then it may come back to that course, not to port of it, as far as the cone
///   allows. Once the encounter ends, the cone keeps the passing distance while the ships are
///   near, so that own ship does not cut back close ahead.
/// - Stand-on (crossing stand-on, overtaken): the Rule 17 hold lasts until the Rule 17 point,
///   the audit's: the contact's `tcpa` has fallen to `early_fraction` of its value at onset (or
///   to [`super::Rule17Config::tcpa`] if that is sooner) with risk remaining; while the risk
///   is gone the hold lasts to the pass. After the point, in a crossing, no turn to port.
///   While own ship stands on and gives way to no one, the selection aims at the course and
///   speed it had when that began, not at the command: where the hold cannot be kept, it
///   deviates the least that safety needs, and the command cannot turn it back before the pass.
/// - Near the scenario's bounds (within `pass_time` of travel), no velocity out of them.
/// - Every sensed contact is followed, beyond [`super::ShieldConfig::range`] too: a large
///   ship's encounters begin several ranges out, and their rules apply from there (only the
///   contacts in range get cones).
///
/// These are rules, not cones: when they leave nothing safe they fall back by group (the
/// heading rules alone, else the passing-side rules alone) and are reported as relaxed; no
/// cone is ever relaxed for them. Contacts are remembered by their place in the contact list,
/// which is stable with exact sensing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ManoeuvreConfig {
    /// Passing distance in lengths of the larger ship (the audit's default, 3).
    pub pass_lengths: f64,
    /// Passing distance in seconds of travel of the faster ship (the audit's default, 20 s).
    pub pass_time: f64,
    /// Give-way cone radius over the passing distance (default 1.25: a margin for the turn's
    /// transient).
    pub pass_margin: f64,
    /// The give-way alteration (degrees; default 30, above the audit's 20).
    pub alteration_deg: f64,
    /// Fraction of the onset TCPA at which the stand-on hold may end (default 0.5, the audit's).
    pub early_fraction: f64,
    /// How long the alteration is held at least before own ship may come back towards its
    /// original course while the cone still asks for more (s; default 600: in effect until the
    /// original course passes well clear, for the encounters of the families).
    pub hold_time: f64,
}

impl Default for ManoeuvreConfig {
    fn default() -> Self {
        let audit = AuditConfig::default();
        Self {
            pass_lengths: audit.pass_lengths,
            pass_time: audit.pass_time,
            pass_margin: 1.25,
            alteration_deg: 30.0,
            early_fraction: audit.early_fraction,
            hold_time: 600.0,
        }
    }
}

impl ManoeuvreConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        let within = |x: f64, lo: f64, hi: f64| x >= lo && x <= hi;
        positive("shield.colreg_manoeuvre.pass_lengths", self.pass_lengths)?;
        if self.pass_lengths > 100.0 {
            return invalid(
                "shield.colreg_manoeuvre.pass_lengths",
                "must be at most 100",
            );
        }
        if !within(self.pass_time, 0.0, 3600.0) {
            return invalid(
                "shield.colreg_manoeuvre.pass_time",
                "must be in [0, 3600] s",
            );
        }
        if !within(self.pass_margin, 1.0, 10.0) {
            return invalid("shield.colreg_manoeuvre.pass_margin", "must be in [1, 10]");
        }
        if !within(self.alteration_deg, 0.0, 90.0) {
            return invalid(
                "shield.colreg_manoeuvre.alteration_deg",
                "must be in [0, 90]",
            );
        }
        if !(self.early_fraction > 0.0 && self.early_fraction < 1.0) {
            return invalid(
                "shield.colreg_manoeuvre.early_fraction",
                "must be in (0, 1)",
            );
        }
        if !within(self.hold_time, 0.0, 86_400.0) {
            return invalid(
                "shield.colreg_manoeuvre.hold_time",
                "must be in [0, 86400] s",
            );
        }
        Ok(())
    }

    /// The passing distance of own ship and a contact (collision radii, velocities over
    /// ground).
    pub fn passing_distance(
        &self,
        r_own: f64,
        r_contact: f64,
        v_own: Vec2,
        v_contact: Vec2,
    ) -> f64 {
        (self.pass_lengths * 2.0 * r_own.max(r_contact))
            .max(self.pass_time * v_own.norm().max(v_contact.norm()))
    }
}

/// While a finished give-way encounter's ships are within this many (margined) passing
/// distances, and for at most `RELEASED_PASS_TIME` seconds, its cone keeps the passing
/// distance.
const RELEASED_PASS_RANGE: f64 = 3.0;

/// How long a finished give-way encounter's cone keeps the passing distance at most (s): long
/// enough to rejoin a track well clear, short enough not to keep own ship off a ship that
/// stays near (one at anchor, or waiting in a passage).
const RELEASED_PASS_TIME: f64 = 60.0;

/// Contacts slower than this have no course to classify an encounter by (m/s).
const MOVING: f64 = 0.05;

/// What the setting remembers of a contact's encounter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Remembered {
    pub(super) role: Encounter,
    /// Own course over ground at onset (rad).
    pub(super) course: f64,
    /// The contact's `tcpa` at onset (s).
    pub(super) tcpa: f64,
    /// The range at onset (m).
    range: f64,
    /// The contact's velocity over ground at onset: a contact that gives way too may come
    /// back to it.
    contact_velocity: Vec2,
    /// How long the pair has been clear (s); once released, how long since.
    clear_for: f64,
    /// The encounter is over; kept only for the passing distance while near.
    pub(super) released: bool,
    /// Give-way: own course has reached the alteration.
    altered: bool,
    /// Give-way: how long since it did (s).
    held_for: f64,
    /// Give-way: own ship may come back to the course at onset, not beyond.
    pub(super) resumed: bool,
}

/// One contact's state as the setting sees it this step.
#[derive(Debug, Clone, Copy)]
pub(super) struct Tracked {
    /// The role in force (`None` when no encounter is).
    pub(super) role: Encounter,
    /// The cone radius the passing distance asks for (0 when none).
    pub(super) pass_radius: f64,
    /// Whether the pair is closing into risk now (the audit's test).
    pub(super) risk: bool,
}

/// Updates the memory of the contact at relative position `p` (velocities over ground `v_own`,
/// `v_c`; collision radii `r_own`, `r_c`); `dt` is the time since the last update, or 0 for a
/// repeated update within one step.
#[allow(clippy::too_many_arguments)] // one contact's kinematics
pub(super) fn track(
    slot: &mut Option<Remembered>,
    m: &ManoeuvreConfig,
    p: Vec2,
    v_own: Vec2,
    v_c: Vec2,
    r_own: f64,
    r_c: f64,
    dt: f64,
) -> Result<Tracked> {
    let audit = AuditConfig {
        pass_lengths: m.pass_lengths,
        pass_time: m.pass_time,
        ..AuditConfig::default()
    };
    let d_pass = m.passing_distance(r_own, r_c, v_own, v_c);
    let horizon = audit.horizon(d_pass, v_own.norm().max(v_c.norm()));
    let w = v_own - v_c;
    let cpa = cpa_unchecked(p, w);
    let moving = w.norm_squared() > REL_SPEED_SQ_EPS;
    let onset_distance = m.pass_margin * d_pass;
    let risk = moving && cpa.tcpa > 0.0 && cpa.tcpa <= horizon && cpa.dcpa <= d_pass;
    let range = p.norm();

    if slot.is_some_and(|s| s.released) && risk {
        *slot = None;
    }
    if slot.is_none() && risk && v_c.norm() > MOVING {
        let own_course = direction_angle(v_own);
        let bearing = relative_bearing(Vec2::zeros(), own_course, p).to_degrees();
        let cd = course_difference(own_course, direction_angle(v_c)).to_degrees();
        let sectors = ColregConfig {
            head_on_half_width_deg: audit.head_on_half_width_deg,
            stern_sector_deg: audit.stern_sector_deg,
            ..ColregConfig::default()
        };
        *slot = Some(Remembered {
            role: classify_sector(bearing, cd, &sectors),
            course: own_course,
            tcpa: cpa.tcpa,
            range,
            contact_velocity: v_c,
            clear_for: 0.0,
            released: false,
            altered: false,
            held_for: 0.0,
            resumed: false,
        });
    }
    let Some(s) = slot.as_mut() else {
        return Ok(Tracked {
            role: Encounter::None,
            pass_radius: 0.0,
            risk,
        });
    };
    let near = range <= RELEASED_PASS_RANGE * onset_distance;
    if s.released {
        s.clear_for += dt;
        let keep = s.role.is_give_way() && near && s.clear_for <= RELEASED_PASS_TIME;
        let pass_radius = if keep { onset_distance } else { 0.0 };
        if !keep {
            *slot = None;
        }
        return Ok(Tracked {
            role: Encounter::None,
            pass_radius,
            risk,
        });
    }
    let over =
        cpa.tcpa <= 0.0 || cpa.tcpa > horizon || range > audit.release_range_factor * s.range;
    if !risk && over {
        s.clear_for += dt;
        if s.clear_for >= audit.release_time {
            s.released = true;
            s.clear_for = 0.0; // from now on: how long since the release
        }
    } else {
        s.clear_for = 0.0;
    }
    if s.role.is_give_way() {
        let turned = -wrap_pi(direction_angle(v_own) - s.course);
        // A degree short counts: the selection puts the course on the rule's edge.
        s.altered |= turned >= (m.alteration_deg - 1.0).to_radians();
        if s.altered {
            s.held_for += dt;
        }
        if s.altered && !s.resumed {
            let back = Vec2::new(s.course.cos(), s.course.sin()) * v_own.norm();
            // Coming back is clear if it is against the contact as it moves now and as it
            // moved at onset, to which a contact that has altered too may come back.
            let clear_of = |v: Vec2| -> Result<bool> {
                let again = cpa_unchecked(p, back - v);
                Ok((again.tcpa <= 0.0 || again.dcpa >= onset_distance)
                    && !Wedge::colreg(p, v)?.contains(back))
            };
            s.resumed =
                s.held_for >= m.hold_time || clear_of(v_c)? && clear_of(s.contact_velocity)?;
        }
    }
    Ok(Tracked {
        role: s.role,
        pass_radius: if s.role.is_give_way() {
            onset_distance
        } else {
            0.0
        },
        risk,
    })
}

/// Forbids every own velocity whose direction lies to port of `course` (up to 170 degrees to
/// port; what lies beyond is astern and out of reach), as two overlapping wedges at the origin
/// whose inner edges each lie inside the other, so that no inner edge is left allowed.
pub(super) fn push_port_of(rules: &mut Vec<Wedge>, course: f64) -> Result<()> {
    let unit = |a: f64| Vec2::new(a.cos(), a.sin());
    rules.push(Wedge::colreg(unit(course), Vec2::zeros())?);
    rules.push(Wedge::colreg(
        unit(course + 80f64.to_radians()),
        Vec2::zeros(),
    )?);
    Ok(())
}

/// Near an edge of the area (south-west `lo`, north-east `hi`) within `near` of `q`, forbids
/// the velocities out of it, into `rules`.
pub(super) fn push_bounds(
    rules: &mut Vec<Wedge>,
    q: Vec2,
    (lo, hi): ([f64; 2], [f64; 2]),
    near: f64,
) -> Result<()> {
    use std::f64::consts::{FRAC_PI_2, PI};
    // Each edge's gap and outward normal (west, east, south, north).
    let edges = [
        (q.x - lo[0], PI),
        (hi[0] - q.x, 0.0),
        (q.y - lo[1], -FRAC_PI_2),
        (hi[1] - q.y, FRAC_PI_2),
    ];
    for (gap, outward) in edges {
        if gap <= near {
            push_port_of(rules, outward - 85f64.to_radians())?;
        }
    }
    Ok(())
}

/// The least distance from `q` to an edge of the area (south-west `lo`, north-east `hi`).
pub(super) fn edge_gap(q: Vec2, (lo, hi): ([f64; 2], [f64; 2])) -> f64 {
    (q.x - lo[0])
        .min(hi[0] - q.x)
        .min(q.y - lo[1])
        .min(hi[1] - q.y)
}

/// One step's inputs to [`Shield::build`].
pub(super) type StepInputs<'a> = (
    ConeKind,
    &'a OwnKinematics,
    &'a [ContactDisc],
    &'a [StaticDisc],
    &'a [Option<Encounter>],
);

impl Shield {
    /// The setting's fall-backs after the selection `out`: the passing distance is a
    /// preference, not safety, so before the rules are given up the step is tried against the
    /// cones at their safety inflation alone; rather than give up every rule, the heading
    /// rules alone are kept, else the passing-side rules alone.
    pub(super) fn manoeuvre_fallbacks(
        &mut self,
        mut out: SafeVelocity,
        commanded: Vec2,
        vcs: &Vcs,
        (kind, own, contacts, statics, roles): StepInputs<'_>,
    ) -> Result<SafeVelocity> {
        let reach = Some(vcs.bounding_disc());
        if out.rules_relaxed || out.infeasible {
            self.pass_inflation = false;
            self.build(kind, own, contacts, statics, roles, reach)?;
            self.pass_inflation = true;
            let retry = self.select_in(commanded, vcs)?;
            // Safety first, then the rules, then the passing distance.
            if !retry.infeasible && (out.infeasible || !retry.rules_relaxed) {
                out = retry;
            } else {
                self.build(kind, own, contacts, statics, roles, reach)?;
            }
        }
        if out.rules_relaxed && !out.infeasible {
            let n = self.side_rules;
            for part in [n..self.rules.len(), 0..n] {
                if part.is_empty() {
                    continue;
                }
                let o = safe_velocity_with_rules_untimed(
                    commanded,
                    vcs,
                    &self.obstacles,
                    &self.rules[part],
                    &mut self.scratch,
                )?;
                if !o.infeasible && !o.rules_relaxed {
                    return Ok(SafeVelocity {
                        rules_relaxed: true,
                        ..o
                    });
                }
            }
        }
        Ok(out)
    }
}
