//! The audit as a stream: one sample of every ship at a time in, each encounter's outcome out
//! when it ends. [`super::audit`] feeds a whole record through it and the environment's
//! `encounter` reward term feeds it every step, so a record and a live episode are judged by
//! the same code. Per pair it keeps a handful of running figures (and their values at the
//! least range so far, the pass if no closer sample follows), never the samples themselves:
//! memory does not grow with the record and a step allocates nothing.
//!
//! A sample's velocity over ground needs its neighbours (see [`Kinematics`]), so sample `k`
//! is judged once sample `k + 1` has come in, or at [`StreamAudit::finish`].

use searoom_geometry::{REL_SPEED_SQ_EPS, cpa_unchecked};

use super::judge::{GiveWayFigures, Outcome, StandOnFigures};
use super::{AuditConfig, EndReason};
use crate::Vec2;
use crate::angle::{course_difference, relative_bearing, unit, wrap_pi};
use crate::colreg::{ColregConfig, Encounter, classify_sector};
use crate::error::{Result, invalid, non_negative, positive};

/// Slack on every threshold, so that a value equal to a threshold meets it whatever the
/// rounding of the angles and ratios it comes from.
pub(super) const SLACK: f64 = 1e-9;

/// One ship's sample as recorded: position (m), heading (rad, ENU) and speed through the
/// water (m/s). A non-finite value makes it a gap (the ship is not in the record then).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShipSample {
    /// East position (m).
    pub x: f64,
    /// North position (m).
    pub y: f64,
    /// Heading (rad, ENU).
    pub heading: f64,
    /// Speed through the water (m/s).
    pub speed: f64,
}

impl ShipSample {
    const GAP: Self = Self {
        x: f64::NAN,
        y: f64::NAN,
        heading: f64::NAN,
        speed: f64::NAN,
    };

    fn present(&self) -> bool {
        self.x.is_finite()
            && self.y.is_finite()
            && self.heading.is_finite()
            && self.speed.is_finite()
    }

    fn position(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }
}

/// A ship's size, as the audit needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShipSize {
    /// Hull length (m).
    pub length: f64,
    /// Collision radius (m): collisions are centre distances below the sum of two radii.
    pub radius: f64,
}

/// One ship at one sample, made ready: position, velocity over ground, presence.
#[derive(Debug, Clone, Copy)]
pub(super) struct Kinematics {
    pub(super) p: Vec2,
    pub(super) v: Vec2,
    pub(super) heading: f64,
    pub(super) speed: f64,
}

/// A sample with its velocity through the water.
#[derive(Debug, Clone, Copy)]
struct Sampled {
    s: ShipSample,
    water: Vec2,
    present: bool,
}

impl Sampled {
    const GAP: Self = Self {
        s: ShipSample::GAP,
        water: Vec2::new(0.0, 0.0),
        present: false,
    };

    fn new(s: ShipSample, heading_unit: Vec2) -> Self {
        Self {
            s,
            water: heading_unit * s.speed,
            present: s.present(),
        }
    }
}

/// Over ground: the sample's own velocity through the water plus the drift (current, leeway)
/// that the positions show over the adjacent interval, the one before it where there is one.
/// A plain difference of positions would be the interval's mean, which lags a turn by half an
/// interval and can open an encounter that the ship's present motion does not have.
fn kinematics(
    before: Option<(f64, &Sampled)>,
    at: (f64, &Sampled),
    after: Option<(f64, &Sampled)>,
) -> Kinematics {
    let (_, s) = at;
    let drift = |(ta, a): (f64, &Sampled), (tb, b): (f64, &Sampled)| {
        (b.s.position() - a.s.position()) / (tb - ta) - (a.water + b.water) / 2.0
    };
    let near = before
        .filter(|(_, b)| b.present)
        .map(|b| drift(b, at))
        .or_else(|| after.filter(|(_, a)| a.present).map(|a| drift(at, a)));
    Kinematics {
        p: s.s.position(),
        v: s.water + near.unwrap_or_else(Vec2::zeros),
        heading: s.s.heading,
        speed: s.s.speed,
    }
}

/// The pair's relative state at one sample.
#[derive(Debug, Clone, Copy)]
pub(super) struct Relative {
    pub(super) range: f64,
    pub(super) tcpa: f64,
    pub(super) dcpa: f64,
    moving: bool,
}

fn relative(own: &Kinematics, tgt: &Kinematics) -> Relative {
    let p = tgt.p - own.p;
    let v = own.v - tgt.v;
    let cpa = cpa_unchecked(p, v);
    Relative {
        range: p.norm(),
        tcpa: cpa.tcpa,
        dcpa: cpa.dcpa,
        moving: v.norm_squared() > REL_SPEED_SQ_EPS,
    }
}

fn at_risk(r: &Relative, d_pass: f64, horizon: f64) -> bool {
    r.moving && r.tcpa > 0.0 && r.tcpa <= horizon && r.dcpa <= d_pass
}

/// Own alteration at heading `h` from heading `h0`, starboard positive (degrees).
pub(super) fn alteration(h: f64, h0: f64) -> f64 {
    -wrap_pi(h - h0).to_degrees()
}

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
    heading: f64,
    speed: f64,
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
struct Open {
    onset: Onset,
    clear_for: f64,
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
    fn new(onset: Onset) -> Self {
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
    fn take(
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

    fn outcome(&self, end_t: f64, end: EndReason) -> Outcome {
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

/// One (own ship, target) pair: the open encounter, if any.
#[derive(Debug, Clone, Copy, Default)]
struct Pair {
    open: Option<Open>,
}

/// Where a sample stands in a pair's encounter.
#[derive(Debug, Clone, Copy)]
enum Step {
    /// No encounter at this sample.
    Idle,
    /// The encounter (perhaps begun now) goes on through this sample.
    Within,
    /// The encounter ends with this sample (which belongs to it).
    EndsWith(EndReason),
    /// The encounter ended with the previous sample.
    EndedBefore(f64),
}

/// Own ship's encounters with every target, judged as the samples come.
#[derive(Debug, Clone)]
pub struct StreamAudit {
    config: AuditConfig,
    colreg: ColregConfig,
    own: ShipSize,
    targets: Vec<ShipSize>,
    /// Samples `k - 1`, `k` (the next judged) and `k + 1` (the newest): times and ships, own
    /// ship first.
    times: [f64; 3],
    samples: [Vec<Sampled>; 3],
    /// Samples pushed since the record began.
    pushed: usize,
    kinematics: Vec<Kinematics>,
    pairs: Vec<Pair>,
    steps: Vec<Step>,
    /// Each pair's relative state at the sample judged, where [`StreamAudit::detect`] worked
    /// it out.
    relatives: Vec<Relative>,
    /// The time of the sample judged last.
    last_t: f64,
    ended: Vec<Outcome>,
}

impl StreamAudit {
    /// An audit of own ship (`own`) against targets of sizes `targets`.
    pub fn new(config: &AuditConfig, own: ShipSize, targets: &[ShipSize]) -> Result<Self> {
        config.validate()?;
        check_size("own", &own)?;
        for t in targets {
            check_size("targets", t)?;
        }
        let n = targets.len();
        let still = Kinematics {
            p: Vec2::zeros(),
            v: Vec2::zeros(),
            heading: 0.0,
            speed: 0.0,
        };
        let gaps = || vec![Sampled::GAP; n + 1];
        Ok(Self {
            config: *config,
            colreg: ColregConfig {
                head_on_half_width_deg: config.head_on_half_width_deg,
                stern_sector_deg: config.stern_sector_deg,
                ..ColregConfig::default()
            },
            own,
            targets: targets.to_vec(),
            times: [f64::NAN; 3],
            samples: [gaps(), gaps(), gaps()],
            pushed: 0,
            kinematics: vec![still; n + 1],
            pairs: vec![Pair::default(); n],
            steps: vec![Step::Idle; n],
            relatives: vec![
                Relative {
                    range: 0.0,
                    tcpa: 0.0,
                    dcpa: 0.0,
                    moving: false,
                };
                n
            ],
            last_t: f64::NAN,
            // Every pair ends at most one encounter per sample.
            ended: Vec::with_capacity(n),
        })
    }

    /// Starts a new record with the same ships.
    pub fn clear(&mut self) {
        self.pushed = 0;
        self.times = [f64::NAN; 3];
        self.pairs.fill(Pair::default());
        self.ended.clear();
    }

    /// The audit's thresholds.
    pub fn config(&self) -> &AuditConfig {
        &self.config
    }

    /// The encounters that ended with the last [`StreamAudit::push`] or
    /// [`StreamAudit::finish`], in target order.
    pub(super) fn ended(&self) -> &[Outcome] {
        &self.ended
    }

    /// For each encounter that ended with the last push or finish: the number of rules it
    /// failed and the number that bind own ship in it.
    pub fn ended_rule_counts(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.ended.iter().map(|o| o.rule_counts(&self.config))
    }

    /// Takes the sample at time `t` (strictly after the last): own ship and one per target.
    /// Judges the sample before it, now that its neighbours are known.
    pub fn push(&mut self, t: f64, own: &ShipSample, targets: &[ShipSample]) -> Result<()> {
        if targets.len() != self.targets.len() {
            return invalid("targets", "needs one sample per target");
        }
        let with_unit = |s: &ShipSample| (*s, unit(s.heading));
        self.push_with_units(t, with_unit(own), targets.iter().map(with_unit))
    }

    /// [`StreamAudit::push`] with each ship's `unit(heading)` already at hand (the world
    /// keeps it), as many targets as the audit has.
    pub(crate) fn push_with_units(
        &mut self,
        t: f64,
        own: (ShipSample, Vec2),
        targets: impl Iterator<Item = (ShipSample, Vec2)>,
    ) -> Result<()> {
        if !t.is_finite() || (self.pushed > 0 && t <= self.times[1]) {
            return invalid("t", "must be finite and strictly increasing");
        }
        self.ended.clear();
        self.times[2] = t;
        let newest = &mut self.samples[2];
        newest[0] = Sampled::new(own.0, own.1);
        for (slot, (s, u)) in newest[1..].iter_mut().zip(targets) {
            *slot = Sampled::new(s, u);
        }
        if self.pushed >= 1 {
            self.judge(false);
        }
        self.times.rotate_left(1);
        self.samples.rotate_left(1);
        self.pushed += 1;
        Ok(())
    }

    /// Ends the record: judges its last sample and closes every open encounter. The next
    /// push begins a new record.
    pub fn finish(&mut self) {
        self.ended.clear();
        if self.pushed >= 1 {
            self.judge(true);
        }
        self.pushed = 0;
        self.pairs.fill(Pair::default());
    }

    /// Judges sample `k` (`samples[1]`), with `k - 1` in `samples[0]` when the record has it
    /// and `k + 1` in `samples[2]` unless `last`.
    fn judge(&mut self, last: bool) {
        let t = self.times[1];
        let c = self.config;
        let has_before = self.pushed >= 2;
        for i in 0..self.kinematics.len() {
            let before = has_before.then(|| (self.times[0], &self.samples[0][i]));
            let after = (!last).then(|| (self.times[2], &self.samples[2][i]));
            self.kinematics[i] = kinematics(before, (t, &self.samples[1][i]), after);
        }
        let own_present = self.samples[1][0].present;
        let own = self.kinematics[0];
        for j in 0..self.pairs.len() {
            let present = own_present && self.samples[1][j + 1].present;
            self.steps[j] = self.detect(j, t, present);
        }
        let giving_way = |pair: &Pair, step: &Step| {
            matches!(step, Step::Within | Step::EndsWith(_))
                && pair.open.is_some_and(|e| e.onset.role.is_give_way())
        };
        let n_giving_way = self
            .pairs
            .iter()
            .zip(&self.steps)
            .filter(|(p, s)| giving_way(p, s))
            .count();
        for j in 0..self.pairs.len() {
            if !matches!(self.steps[j], Step::Within | Step::EndsWith(_)) {
                continue;
            }
            // Samples in which own ship gives way to another target.
            let excused = n_giving_way > usize::from(giving_way(&self.pairs[j], &self.steps[j]));
            let tgt = self.kinematics[j + 1];
            let r = self.relatives[j];
            if let Some(open) = &mut self.pairs[j].open {
                open.take(t, &own, &tgt, &r, excused, &c);
            }
        }
        for j in 0..self.pairs.len() {
            match self.steps[j] {
                Step::EndsWith(end) => self.close(j, t, end),
                Step::EndedBefore(t_end) => self.close(j, t_end, EndReason::TargetLost),
                Step::Within if last => self.close(j, t, EndReason::RecordEnd),
                _ => {}
            }
        }
        self.last_t = t;
    }

    /// Where sample `t` stands in pair `j`'s encounter; opens one at its onset.
    fn detect(&mut self, j: usize, t: f64, present: bool) -> Step {
        let c = &self.config;
        let own = &self.kinematics[0];
        let tgt = &self.kinematics[j + 1];
        if let Some(open) = &mut self.pairs[j].open {
            if !present {
                return Step::EndedBefore(self.last_t);
            }
            let r = relative(own, tgt);
            self.relatives[j] = r;
            let s = &open.onset;
            if r.range < s.collision_distance {
                return Step::EndsWith(EndReason::Collision);
            }
            let risk = at_risk(&r, s.d_pass, s.horizon);
            let over = r.tcpa <= 0.0
                || r.tcpa > s.horizon
                || r.range > c.release_range_factor * s.relative.range;
            if !risk && over {
                open.clear_for += t - self.last_t;
                if open.clear_for >= c.release_time {
                    return Step::EndsWith(if r.tcpa <= 0.0 {
                        EndReason::Passed
                    } else {
                        EndReason::Clear
                    });
                }
            } else {
                open.clear_for = 0.0;
            }
            return Step::Within;
        }
        if !present {
            return Step::Idle;
        }
        let collision_distance = self.own.radius + self.targets[j].radius;
        // Opening (or still) and apart: neither risk (it needs tcpa > 0) nor a collision.
        let p = tgt.p - own.p;
        if p.dot(&(own.v - tgt.v)) <= 0.0 && p.norm() >= collision_distance {
            return Step::Idle;
        }
        let r = relative(own, tgt);
        self.relatives[j] = r;
        let (s_own, s_tgt) = (own.v.norm(), tgt.v.norm());
        let d_pass = c.passing_distance(self.own.length, self.targets[j].length, s_own, s_tgt);
        let horizon = c.horizon(d_pass, s_own.max(s_tgt));
        let collided = r.range < collision_distance;
        if !(at_risk(&r, d_pass, horizon) || collided) {
            return Step::Idle;
        }
        let bearing_deg = relative_bearing(own.p, own.heading, tgt.p).to_degrees();
        let course_difference_deg = course_difference(own.heading, tgt.heading).to_degrees();
        let onset = Onset {
            target: j,
            role: classify_sector(bearing_deg, course_difference_deg, &self.colreg),
            t,
            d_pass,
            horizon,
            relative: r,
            bearing_deg,
            course_difference_deg,
            collision_distance,
            deadline_t: t + (1.0 - c.early_fraction) * r.tcpa,
            heading: own.heading,
            speed: own.speed,
        };
        self.pairs[j].open = Some(Open::new(onset));
        if collided {
            Step::EndsWith(EndReason::Collision)
        } else {
            Step::Within
        }
    }

    fn close(&mut self, j: usize, end_t: f64, end: EndReason) {
        if let Some(open) = self.pairs[j].open.take() {
            self.ended.push(open.outcome(end_t, end));
        }
    }
}

fn check_size(field: &'static str, s: &ShipSize) -> Result<()> {
    positive(field, s.length)?;
    non_negative(field, s.radius)
}
