//! The selection: [`Shield::filter`] picks the admissible velocity nearest the command
//! outside every cone (rules and the stand-on hold after safety), with its fall-backs.

use searoom_geometry::{SafeVelocity, Vcs, safe_velocity_with_rules_untimed};

use super::{
    ContactDisc, OwnKinematics, Shield, ShieldReport, StaticDisc, check_inputs, inputs_valid,
};
use crate::Vec2;
use crate::angle::{direction_angle, unit, wrap_pi};
use crate::colreg::Encounter;
use crate::error::{Result, invalid};
use crate::vessel::REST_SPEED;

impl Shield {
    /// The selection among this step's cones and rules in `vcs` (the shield reports its own
    /// times to collision, so the untimed one).
    pub(super) fn select_in(
        &mut self,
        commanded: Vec2,
        vcs: &Vcs,
    ) -> searoom_geometry::Result<SafeVelocity> {
        safe_velocity_with_rules_untimed(
            commanded,
            vcs,
            &self.obstacles,
            &self.rules,
            &mut self.scratch,
        )
    }

    /// Filters one command (velocity over ground) for one step.
    ///
    /// `vcs` is own ship's VCS over ground; `roles` holds the encounter role per contact (from
    /// an [`crate::EncounterTracker`]), or is empty when no roles are known. Contacts and statics
    /// may already overlap own ship: the cone is then the half-plane of closing velocities.
    pub fn filter(
        &mut self,
        commanded: Vec2,
        own: &OwnKinematics,
        vcs: &Vcs,
        contacts: &[ContactDisc],
        statics: &[StaticDisc],
        roles: &[Option<Encounter>],
    ) -> Result<ShieldReport> {
        if !roles.is_empty() && roles.len() != contacts.len() {
            return invalid("roles", "must hold one role per contact, or none");
        }
        if !inputs_valid(commanded, own, contacts, statics) {
            check_inputs(commanded, own, contacts, statics)?;
        }
        let min_ttc_before = if self.report_times {
            self.hull_min_ttc(commanded, own, contacts, statics)
        } else {
            f64::INFINITY
        };
        self.inflations.clear();
        self.obstacles.clear();
        self.held.clear();
        self.stand_on.clear();
        self.rules.clear();

        let Some(kind) = self.config.mode.cone_kind() else {
            return Ok(ShieldReport {
                intervened: false,
                commanded,
                executed: commanded,
                correction: 0.0,
                infeasible: false,
                rules_relaxed: false,
                stand_on_held: false,
                min_ttc_before,
                min_ttc_after: min_ttc_before,
                cones: 0,
                rules: 0,
                max_inflation: 0.0,
                rest_heading: None,
            });
        };

        let cfg = self.config;
        let v_r = own.velocity_over_ground;
        self.new_step = true;
        self.reach_sector = (!vcs.is_full_circle())
            .then(|| (vcs.heading() - vcs.half_width(), 2.0 * vcs.half_width()));
        let in_range = self.build(
            kind,
            own,
            contacts,
            statics,
            roles,
            Some(vcs.bounding_disc()),
        )?;

        // Standing on in the manoeuvre setting's encounters and giving way in none: the
        // selection aims at the course and speed own ship had when that began, not at the
        // command, so that a released hold (Rule 17(b)) or a cone's push costs the least
        // deviation and the command cannot turn own ship back before the pass.
        let target = if in_range.keep_course {
            *self.keep_reference.get_or_insert(v_r)
        } else {
            self.keep_reference = None;
            commanded
        };
        let mut stand_on_held = false;
        let mut out: Option<SafeVelocity> = None;
        let hold = if !in_range.standing_on {
            self.hold_reference = None;
            None
        } else {
            let reference = *self.hold_reference.get_or_insert(v_r);
            self.hold_set(vcs, reference)
        };
        if let Some(hold) = hold {
            self.held.extend_from_slice(&self.obstacles);
            let short = cfg.horizon.min(self.hold_horizon);
            for &i in &self.stand_on {
                self.held[i] = self.held[i].with_horizon(short)?;
            }
            let o = safe_velocity_with_rules_untimed(
                target,
                &hold,
                &self.held,
                &self.rules,
                &mut self.scratch,
            )?;
            if !o.infeasible && !o.rules_relaxed {
                stand_on_held = true;
                out = Some(o);
            }
        }
        if !stand_on_held {
            // Released (Rule 17(b)) or no longer standing on: a later hold starts afresh.
            self.hold_reference = None;
        }
        let mut out = match out {
            Some(o) => o,
            None => self.select_in(target, vcs)?,
        };
        if cfg.colreg && cfg.colreg_manoeuvre.is_some() {
            let step = (kind, own, contacts, statics, roles);
            out = self.manoeuvre_fallbacks(out, target, vcs, step)?;
        }
        if out.infeasible && self.obstacles.len() < in_range.cones {
            // The fallback ranks velocities by their TTC against every cone, beyond its
            // horizon too: it needs the cones left out.
            self.build(kind, own, contacts, statics, roles, None)?;
            out = self.select_in(target, vcs)?;
        }
        let executed = out.velocity;
        let (intervened, correction) = if target == commanded {
            (out.intervened, out.correction)
        } else {
            (executed != commanded, (executed - commanded).norm())
        };
        Ok(ShieldReport {
            intervened,
            commanded,
            executed,
            correction,
            infeasible: out.infeasible,
            rules_relaxed: out.rules_relaxed,
            stand_on_held,
            min_ttc_before,
            min_ttc_after: if executed == commanded || !self.report_times {
                min_ttc_before
            } else {
                self.hull_min_ttc(executed, own, contacts, statics)
            },
            cones: in_range.cones,
            rules: self.rules.len(),
            max_inflation: self.inflations.iter().copied().fold(0.0, f64::max),
            rest_heading: (out.infeasible && (executed - vcs.center()).norm() <= REST_SPEED)
                .then(|| self.escape_heading(vcs))
                .flatten(),
        })
    }

    /// The heading to turn to at rest after an infeasible step: of 72 headings about the
    /// circle, the one whose velocity at the VCS's top speed has the largest minimum TTC
    /// against every cone (ties, such as several safe ones: the smallest turn from the VCS's
    /// middle heading); `None` when the VCS reaches no speed. At rest the one-step VCS is a
    /// narrow sector about the heading, and a velocity of zero carries none: without a turn,
    /// a ship stopped facing a ship bearing down on it stays stopped, each step's fallback
    /// ranking zero best, until it is struck. Turning in place changes no velocity of this
    /// step, so it costs the step nothing, and it opens the velocities of the next.
    pub fn escape_heading(&self, vcs: &Vcs) -> Option<f64> {
        const HEADINGS: usize = 72;
        let (_, top) = vcs.speed_range();
        if top <= 0.0 {
            return None;
        }
        let mut best = (f64::NEG_INFINITY, f64::INFINITY, vcs.heading());
        for j in 0..HEADINGS {
            let turn = wrap_pi(std::f64::consts::TAU * j as f64 / HEADINGS as f64);
            let heading = vcs.heading() + turn;
            let u = vcs.center() + unit(heading) * top;
            let ttc = self
                .obstacles
                .iter()
                .map(|c| c.time_to_collision(u))
                .fold(f64::INFINITY, f64::min);
            if ttc > best.0 || (ttc == best.0 && turn.abs() < best.1) {
                best = (ttc, turn.abs(), heading);
            }
        }
        Some(wrap_pi(best.2))
    }

    /// The VCS restricted to the hold's reference velocity give or take the Rule 17 tolerances,
    /// or `None` when that leaves nothing admissible (e.g. a ship already turning hard).
    pub(super) fn hold_set(&self, vcs: &Vcs, current: Vec2) -> Option<Vcs> {
        let tol = self.config.rule17;
        let w = current - vcs.center();
        let s0 = w.norm();
        let (lo, hi) = vcs.speed_range();
        let (slo, shi) = (
            lo.max(s0 - tol.speed_tolerance),
            hi.min(s0 + tol.speed_tolerance),
        );
        if slo > shi {
            return None;
        }
        if s0 <= 1e-9 {
            // No heading to hold at rest: keep the speed only.
            return Vcs::new(vcs.center(), vcs.heading(), vcs.half_width(), slo, shi).ok();
        }
        let dh = tol.heading_tolerance_deg.to_radians();
        let off = wrap_pi(direction_angle(w) - vcs.heading());
        let (mut a, mut b) = (off - dh, off + dh);
        if !vcs.is_full_circle() {
            let hw = vcs.half_width();
            (a, b) = (a.max(-hw), b.min(hw));
        }
        // The present heading is reachable; allow it a rounding-sized miss.
        if a > b + 1e-9 {
            return None;
        }
        let b = b.max(a);
        Vcs::new(
            vcs.center(),
            vcs.heading() + 0.5 * (a + b),
            0.5 * (b - a),
            slo,
            shi,
        )
        .ok()
    }
}
