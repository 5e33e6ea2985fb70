//! One step's scoring: the unweighted reward terms and rule violations from the step's events,
//! with the per-episode COLREG memory the give-way and stand-on terms need, and the streaming
//! audit behind the `encounter` term (the terms and weights themselves are in
//! [`reward`](super::reward)).

use super::{Env, EnvError, FilterReport, VelocityFilter};
use crate::angle::wrap_pi;
use crate::colreg::Encounter;
use crate::colreg::audit::{ShipSample, StreamAudit};
use crate::env::reward::{RewardTerms, RuleViolations};

/// The per-episode bookkeeping of the COLREG terms.
#[derive(Debug, Clone, Default)]
pub(super) struct ColregMemory {
    /// Own heading when the present run of give-way roles began.
    pub(super) give_way_ref: Option<f64>,
    /// Own heading and speed when the present run of stand-on roles began.
    pub(super) stand_on_ref: Option<(f64, f64)>,
    /// Per target: Rule 17 has applied since its stand-on role began.
    pub(super) rule17: Vec<bool>,
    /// Per target: which side of the target's heading line own ship is on (`det`, > 0 port).
    pub(super) side: Vec<f64>,
}

impl<F: VelocityFilter> Env<F> {
    /// Which side of each target's heading line own ship is on now.
    pub(super) fn update_sides(&mut self) {
        let Some(world) = &self.world else { return };
        let p = world.own().state.position;
        for (i, (side, t)) in self.memory.side.iter_mut().zip(world.targets()).enumerate() {
            let u = world.heading_unit(i + 1);
            let d = p - t.state.position;
            *side = u.x * d.y - u.y * d.x;
        }
    }

    /// The step's unweighted reward terms and violations; the world's previous pairs and
    /// `self.memory.side` still hold the state at the start of the step.
    pub(super) fn score(
        &mut self,
        before: &crate::VesselState,
        goal_before: f64,
        report: &FilterReport,
    ) -> (RewardTerms, RuleViolations) {
        let Some(world) = &self.world else {
            return Default::default();
        };
        let cr = &self.config.colreg_rewards;
        let ev = world.events();
        let own = world.own();
        let after = own.state;
        let speed_max = own.preset.speed_max.max(1e-9);
        let mut t = RewardTerms {
            progress: (goal_before - ev.goal_distance()) / (speed_max * world.dt()),
            goal: if ev.goal_reached() { 1.0 } else { 0.0 },
            collision: if ev.collided() { -1.0 } else { 0.0 },
            out_of_bounds: if ev.out_of_bounds() { -1.0 } else { 0.0 },
            shield: -report.correction / speed_max,
            smoothness: -(report.commanded - self.prev_commanded).norm() / speed_max,
            ..Default::default()
        };
        t.near_miss = ev
            .near_misses()
            .iter()
            .map(|n| -((n.d_safe - n.distance) / n.d_safe.max(1e-9)).clamp(0.0, 1.0))
            .fold(0.0, f64::min);

        let mut v = RuleViolations::default();
        let clear = cr.clear_turn_deg.to_radians();
        let tol = cr.port_tolerance_deg.to_radians();
        let dh = wrap_pi(after.heading - before.heading);
        let port_excess = (dh - tol).max(0.0);
        let t_max = world.colreg().t_max;
        let act_tcpa = cr
            .stand_on_act_tcpa
            .unwrap_or(world.config().traffic.stand_on_act_tcpa);

        // Give-way and head-on roles held before CPA.
        let (mut head_on, mut crossing, mut tcpa_min) = (false, false, f64::INFINITY);
        let pairs_before = world.previous_pairs();
        for p in pairs_before {
            if p.tcpa > 0.0 {
                match p.encounter {
                    Encounter::HeadOn => head_on = true,
                    Encounter::CrossingGiveWay => crossing = true,
                    _ => continue,
                }
                tcpa_min = tcpa_min.min(p.tcpa);
            }
        }
        if head_on || crossing {
            let reference = *self.memory.give_way_ref.get_or_insert(before.heading);
            let a_before = -wrap_pi(before.heading - reference);
            let a_after = -wrap_pi(after.heading - reference);
            let early = (tcpa_min / (cr.early_fraction * t_max)).clamp(0.0, 1.0);
            t.give_way_starboard =
                early * (a_after.min(clear) - a_before.max(0.0)).max(0.0) / clear;
            t.give_way_port = -port_excess / clear;
            v.rule14 = head_on && port_excess > 0.0;
            v.rule16 = crossing && port_excess > 0.0;
        } else {
            self.memory.give_way_ref = None;
        }

        // Crossing ahead of a crossing give-way target: a change of side of its heading line
        // while ahead of it.
        let p_own = after.position;
        for (i, ((p, target), side_before)) in pairs_before
            .iter()
            .zip(world.targets())
            .zip(&self.memory.side)
            .enumerate()
        {
            if p.encounter != Encounter::CrossingGiveWay {
                continue;
            }
            // The world keeps unit(heading) of the state it stepped to.
            let u = world.heading_unit(i + 1);
            let d = p_own - target.state.position;
            let side_after = u.x * d.y - u.y * d.x;
            if (side_after > 0.0) != (*side_before > 0.0) && u.dot(&d) > 0.0 {
                t.crossing_ahead -= 1.0;
                v.rule15 = true;
            }
        }

        // Stand-on roles before Rule 17 applies.
        let mut standing = false;
        for (p, latched) in pairs_before.iter().zip(self.memory.rule17.iter_mut()) {
            if !p.encounter.is_stand_on() {
                *latched = false;
                continue;
            }
            if p.risk && p.tcpa <= act_tcpa {
                *latched = true;
            }
            standing |= !*latched && p.tcpa > 0.0;
        }
        if standing {
            let (h_ref, s_ref) = *self
                .memory
                .stand_on_ref
                .get_or_insert((before.heading, before.speed));
            let dev = wrap_pi(after.heading - h_ref).abs() / cr.keep_heading_deg.to_radians()
                + (after.speed - s_ref).abs() / (cr.keep_speed_fraction * speed_max);
            t.stand_on = 1.0 - dev.min(2.0);
            v.rule17 = dev > 1.0;
        } else {
            self.memory.stand_on_ref = None;
        }
        (t, v)
    }
}

/// A ship's sample as the audit records it.
pub(super) fn sample_of(ship: &crate::world::Ship) -> ShipSample {
    ShipSample {
        x: ship.state.position.x,
        y: ship.state.position.y,
        heading: ship.state.heading,
        speed: ship.state.speed,
    }
}

/// The `encounter` term of the encounters that just ended (see [`reward`]).
fn encounter_term(audit: &StreamAudit) -> f64 {
    audit
        .ended_rule_counts()
        .map(|(failed, binding)| {
            if failed == 0 {
                1.0
            } else {
                -(failed as f64) / binding.max(1) as f64
            }
        })
        .sum()
}

impl<F: VelocityFilter> Env<F> {
    /// Gives the audit the present state; the `encounter` term of what ended with it.
    pub(super) fn audit_sample(&mut self) -> Result<f64, EnvError> {
        let (Some(world), Some(audit)) = (&self.world, &mut self.audit) else {
            return Ok(0.0);
        };
        // A ship that has left a multi-agent world is a gap: its encounter ends there.
        let targets = (1..world.ships().len()).map(|i| {
            let s = if world.is_absent(i) {
                ShipSample::GAP
            } else {
                sample_of(&world.ships()[i])
            };
            (s, world.heading_unit(i))
        });
        audit
            .push_with_units(
                world.time(),
                (sample_of(world.own()), world.heading_unit(0)),
                targets,
            )
            .map_err(EnvError::Sim)?;
        Ok(encounter_term(audit))
    }

    /// Ends the audit's record with the episode; the `encounter` term of what it closed.
    pub(super) fn audit_finish(&mut self) -> f64 {
        self.audit.as_mut().map_or(0.0, |audit| {
            audit.finish();
            encounter_term(audit)
        })
    }
}
