//! One open encounter's running figures: what the checks need, updated sample by sample,
//! with their values at the least range so far (the pass, if no closer sample follows).

use super::AuditConfig;
use super::EndReason;
use super::judge::{GiveWayFigures, Outcome, StandOnFigures};
use super::stream::{Kinematics, Relative, SLACK, alteration, at_risk};
use crate::angle::{relative_bearing, unit};
use crate::colreg::Encounter;

/// What an encounter fixes at its onset.
#[derive(Debug, Clone, Copy)]
pub(super) struct Onset {
    pub(super) target: usize,
    pub(super) role: Encounter,
    pub(super) t: f64,
    pub(super) d_pass: f64,
    pub(super) horizon: f64,
    pub(super) relative: Relative,
    pub(super) bearing_deg: f64,
    pub(super) course_difference_deg: f64,
    pub(super) collision_distance: f64,
    /// When the unmanoeuvred TCPA has fallen to `early_fraction` of its onset value.
    pub(super) deadline_t: f64,
    pub(super) heading: f64,
    pub(super) speed: f64,
}

/// The give-way figures while they run.
#[derive(Debug, Clone, Copy)]
struct GiveWayRun {
    fig: GiveWayFigures,
    /// The next sample begins the manoeuvre unless a larger one follows (the previous one was
    /// at most a tenth of the substantial size).
    begin_next: bool,
    begin_t: f64,
}

/// The stand-on figures while they run.
#[derive(Debug, Clone, Copy)]
struct StandOnRun {
    fig: StandOnFigures,
    h_ref: f64,
    s_ref: f64,
    rebase: bool,
}

/// An open encounter's running figures.
#[derive(Debug, Clone, Copy)]
pub(super) struct Open {
    pub(super) onset: Onset,
    pub(super) clear_for: f64,
    min_range: f64,
    pass_t: f64,
    /// Target bearing at the least range so far.
    pass_bearing_deg: f64,
    give_way: GiveWayRun,
    /// `give_way` as it was at the least range so far.
    give_way_at_pass: GiveWayFigures,
    /// Rule 15: the largest distance ahead of the target, and astern (negative), at which own
    /// ship crossed her course line.
    ahead: Option<f64>,
    astern: Option<f64>,
    previous_frame: Option<(f64, f64)>,
    rule17: Option<(f64, f64)>,
    stand_on: StandOnRun,
    stand_on_at_pass: StandOnFigures,
    /// After the Rule 17 point: the largest port alteration from the heading there, and its
    /// value at the least range so far.
    port_after: f64,
    port_after_at_pass: Option<f64>,
}

impl Open {
    pub(super) fn new(onset: Onset) -> Self {
        let give_way = GiveWayRun {
            fig: GiveWayFigures::default(),
            begin_next: false,
            begin_t: onset.t,
        };
        let stand_on = StandOnRun {
            fig: StandOnFigures::default(),
            h_ref: onset.heading,
            s_ref: onset.speed,
            rebase: false,
        };
        Self {
            onset,
            clear_for: 0.0,
            min_range: f64::INFINITY,
            pass_t: onset.t,
            pass_bearing_deg: onset.bearing_deg,
            give_way,
            give_way_at_pass: give_way.fig,
            ahead: None,
            astern: None,
            previous_frame: None,
            rule17: None,
            stand_on,
            stand_on_at_pass: stand_on.fig,
            port_after: 0.0,
            port_after_at_pass: None,
        }
    }

    /// Takes sample `t` (inside the encounter) into the running figures.
    pub(super) fn take(
        &mut self,
        t: f64,
        own: &Kinematics,
        tgt: &Kinematics,
        r: &Relative,
        excused: bool,
        c: &AuditConfig,
    ) {
        let first = t == self.onset.t;
        let closer = r.range < self.min_range;
        let role = self.onset.role;
        if role.is_stand_on() {
            if self.rule17.is_none()
                && t >= self.onset.deadline_t
                && at_risk(r, self.onset.d_pass, self.onset.horizon)
            {
                self.rule17 = Some((t, own.heading));
            }
            // The course and speed kept until the Rule 17 point or the pass, whichever is
            // first (the onset sample always counts).
            if closer && !first {
                self.stand_on_at_pass = self.stand_on.fig;
            }
            if first || self.rule17.is_none() {
                self.stand_on.take(t, own, excused, c);
            }
            if closer && first {
                self.stand_on_at_pass = self.stand_on.fig;
            }
            if let Some((_, h17)) = self.rule17 {
                self.port_after = self.port_after.max(-alteration(own.heading, h17));
            }
        } else if role.is_give_way() {
            self.give_way.take(t, own, &self.onset, c);
            if role == Encounter::CrossingGiveWay {
                self.cross_line(own, tgt);
            }
        }
        if closer {
            self.min_range = r.range;
            self.pass_t = t;
            self.give_way_at_pass = self.give_way.fig;
            self.port_after_at_pass = self.rule17.map(|_| self.port_after);
            if role == Encounter::HeadOn {
                self.pass_bearing_deg = relative_bearing(own.p, own.heading, tgt.p).to_degrees();
            }
        }
    }

    /// Rule 15: where own ship crosses the stand-on ship's course line, and how far ahead of
    /// her (interpolated between samples).
    fn cross_line(&mut self, own: &Kinematics, tgt: &Kinematics) {
        let d = own.p - tgt.p;
        let u = unit(tgt.heading);
        let frame = (u.dot(&d), u.x * d.y - u.y * d.x);
        if let Some((f0, l0)) = self.previous_frame.replace(frame) {
            let (f1, l1) = frame;
            if l0 == 0.0 || l0.signum() == l1.signum() && l1 != 0.0 {
                return;
            }
            let f = f0 + (f1 - f0) * (l0 / (l0 - l1));
            if f > 0.0 {
                self.ahead = Some(self.ahead.map_or(f, |a| a.max(f)));
            } else {
                self.astern = Some(self.astern.map_or(f, |a| a.max(f)));
            }
        }
    }

    pub(super) fn outcome(&self, end_t: f64, end: EndReason) -> Outcome {
        let rule17_before_pass = self.rule17.filter(|&(t17, _)| t17 <= self.pass_t);
        Outcome {
            onset: self.onset,
            end_t,
            end,
            min_range: self.min_range,
            pass_t: self.pass_t,
            pass_bearing_deg: self.pass_bearing_deg,
            give_way: self.give_way_at_pass,
            bow_crossing: (self.ahead, self.astern),
            rule17_t: self.rule17.map(|(t, _)| t),
            // Until the Rule 17 point when it comes first (the running figures stopped there),
            // else until the pass.
            stand_on: if rule17_before_pass.is_some() {
                self.stand_on.fig
            } else {
                self.stand_on_at_pass
            },
            port_after_rule17: rule17_before_pass.and(self.port_after_at_pass),
        }
    }
}

impl GiveWayRun {
    fn take(&mut self, t: f64, own: &Kinematics, onset: &Onset, c: &AuditConfig) {
        let a = alteration(own.heading, onset.heading);
        let f = &mut self.fig;
        f.max_starboard_deg = f.max_starboard_deg.max(a);
        f.max_port_deg = f.max_port_deg.max(-a);
        let s0 = onset.speed;
        if s0 > 0.0 {
            f.min_speed_ratio = f.min_speed_ratio.min(own.speed / s0);
        }
        if self.begin_next {
            self.begin_t = t;
            self.begin_next = false;
        }
        if f.action_t.is_some() {
            return;
        }
        // How far the manoeuvre has gone, 1 = substantial.
        let turn = a.abs() / c.min_alteration_deg;
        let cut = if s0 > 0.0 {
            (1.0 - own.speed / s0) / c.min_speed_cut
        } else {
            0.0
        };
        let size = turn.max(cut);
        if size >= 1.0 - SLACK {
            f.action_t = Some(t);
            f.action_begin_t = Some(self.begin_t);
        } else if size <= 0.1 {
            self.begin_next = true;
        }
    }
}

impl StandOnRun {
    fn take(&mut self, t: f64, own: &Kinematics, excused: bool, c: &AuditConfig) {
        let f = &mut self.fig;
        if excused {
            f.excused_samples += 1;
            self.rebase = true;
            return;
        }
        if self.rebase {
            (self.h_ref, self.s_ref, self.rebase) = (own.heading, own.speed, false);
        }
        let a = alteration(own.heading, self.h_ref).abs();
        let sd = (own.speed - self.s_ref).abs() / self.s_ref.max(0.1);
        if a > c.stand_on_course_deg + SLACK && f.course_t.is_none() {
            f.course_t = Some(t);
        }
        if sd > c.stand_on_speed + SLACK && f.speed_t.is_none() {
            f.speed_t = Some(t);
        }
        f.max_course_deviation_deg = f.max_course_deviation_deg.max(a);
        f.max_speed_deviation = f.max_speed_deviation.max(sd);
    }
}
