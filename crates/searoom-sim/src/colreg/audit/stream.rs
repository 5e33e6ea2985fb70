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

use super::judge::Outcome;
use super::running::{Onset, Open};
use super::{AuditConfig, EndReason};
use crate::Vec2;
use crate::angle::{course_difference, relative_bearing, unit, wrap_pi};
use crate::colreg::{ColregConfig, classify_sector};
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
    /// A sample of a ship not in the record.
    pub const GAP: Self = Self {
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
    pub(super) moving: bool,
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

pub(super) fn at_risk(r: &Relative, d_pass: f64, horizon: f64) -> bool {
    r.moving && r.tcpa > 0.0 && r.tcpa <= horizon && r.dcpa <= d_pass
}

/// Own alteration at heading `h` from heading `h0`, starboard positive (degrees).
pub(super) fn alteration(h: f64, h0: f64) -> f64 {
    -wrap_pi(h - h0).to_degrees()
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
    EndedBefore,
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
                Step::EndedBefore => self.close(j, self.last_t, EndReason::TargetLost),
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
                return Step::EndedBefore;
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
