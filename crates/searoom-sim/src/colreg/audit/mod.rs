//! Encounter-by-encounter COLREG compliance audit (Rules 8 and 13-17) of recorded trajectories.
//!
//! The audit reads what a judge on either bridge could see: every ship's position, heading and
//! speed through the water, sampled over an episode. It finds each encounter of own ship with
//! each target, holds the role given at its onset, and judges own ship's conduct in it.
//! [`StreamAudit`] does so as the samples come, keeping running figures per pair and no
//! samples (the environment's `encounter` reward term uses it every step); [`audit`] feeds a
//! whole record through it. Here: the thresholds, the record and verdict types, and
//! [`audit`]; beside it `stream` (encounters found sample by sample), `running` (an open
//! encounter's figures) and `judge` (the checks and their words).
//!
//! # Encounters
//! - **Scales.** A pair's *passing distance* is
//!   `d_pass = max(pass_lengths * max(L_own, L_target), pass_time * max(|v_own|, |v_target|))`
//!   (centre to centre; speeds over ground), and its *horizon*
//!   `t_h = max(horizon_min, horizon_factor * d_pass / max(|v_own|, |v_target|))`. A 4 m USV at
//!   3 m/s gets 60 m and 200 s; a 150 m ship at 7.7 m/s 450 m and 580 s.
//! - **Onset**: the first sample at which the pair is closing into risk of collision:
//!   `0 < tcpa <= t_h` and `dcpa <= d_pass` (the unmanoeuvred CPA would not be well clear),
//!   from the velocities over ground (each sample's heading and speed through the water plus
//!   the drift the positions show over the adjacent interval). `d_pass` and `t_h`
//!   are fixed at onset for the rest of the encounter.
//! - **Role**: [`classify_sector`] at onset (Rule 13 stern sector, Rule 14 head-on half-width,
//!   Rule 15 otherwise), held until the end.
//! - **End**: the pair has been clear for `release_time` in a row (no risk, and past CPA, beyond
//!   the horizon or farther than `release_range_factor` times the range at onset), a
//!   collision, a target that leaves the record, or the end of the record. A later risk starts
//!   a new encounter.
//!
//! # Checks (own ship's conduct)
//! Alterations are own heading minus the heading at onset, starboard positive; speed ratios are
//! own speed through the water over the speed at onset. The *deadline* is the time at which the
//! unmanoeuvred TCPA has fallen to `early_fraction` of its value at onset:
//! `t_onset + (1 - early_fraction) tcpa_onset`. The *pass* is the sample of least range.
//! - Give-way (head-on, crossing give-way, overtaking):
//!   - `early` (Rule 16): the alteration reached `min_alteration_deg` (or the speed fell by
//!     `min_speed_cut`) by the deadline. Stricter than "begun by the deadline"; the begin time
//!     is reported too.
//!   - `substantial` (Rules 8, 16): such an alteration or speed cut happened before the pass.
//!   - `well_clear` (Rule 8; Rule 13 when overtaking): the least range is at least `d_pass`.
//!   - `starboard` (Rule 14): a starboard alteration of at least `min_alteration_deg`.
//!   - `no_port_turn` (Rule 14, head-on; Rule 15, crossing): no alteration to port beyond
//!     `port_tolerance_deg` before the pass.
//!   - `port_to_port` (Rule 14): the target is on own port side at the pass.
//!   - `astern` (Rule 15): own ship never crosses the stand-on ship's course line ahead of her.
//! - Stand-on (crossing stand-on, overtaken), Rule 17:
//!   - The *Rule 17 point* is the first sample at or after the deadline with risk remaining
//!     (present `dcpa <= d_pass`, closing): the give-way ship is evidently not acting.
//!   - `kept_course`, `kept_speed`: until the point (or the pass), heading within
//!     `stand_on_course_deg` and speed within `stand_on_speed` (a fraction) of their values at
//!     onset. Samples in which own ship gives way to another ship are excused, and the
//!     reference is taken again after them.
//!   - `no_port_turn_after_point` (crossing stand-on, Rule 17(c)): after the point, no
//!     alteration to port beyond `port_tolerance_deg` (the give-way ship is on the port side).
//! - `no_collision`: centre distance below the sum of the collision radii fails every rule of
//!   the encounter.
//!
//! # Defaults and their sources
//! Woerner et al., "Quantifying protocol evaluation for autonomous collision avoidance"
//! (Autonomous Robots 43, 2019) and "Collision avoidance road test for COLREGS-constrained
//! autonomous vehicles" (OCEANS 2016): per-encounter give-way and stand-on criteria from CPA,
//! alteration and timing, with thresholds per vessel class. TUM CommonOcean's rule monitor: a
//! manoeuvre counts at 20 degrees, a stand-on ship keeps its heading within 10 degrees. The
//! floors: an alteration of at least 20 degrees or a speed cut of at least half, begun before
//! the unmanoeuvred TCPA has halved; at most 10 degrees to port; stand-on within 10 degrees and
//! 20 %; a passing distance of at least one hull length and 10 s of own travel. The defaults
//! meet them and are stricter where noted (3 lengths and 20 s passing distance; the alteration
//! reached, not only begun, by the deadline).

use serde::{Deserialize, Serialize};

use super::Encounter;
use crate::error::{Result, invalid, non_negative, positive};

mod judge;
mod running;
mod stream;

pub use stream::{ShipSample, ShipSize, StreamAudit};

/// The audit's thresholds (see the module docs for how each is used).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AuditConfig {
    /// Rule 14 head-on half-width (degrees), as in [`super::ColregConfig`].
    pub head_on_half_width_deg: f64,
    /// Rule 13 stern sector start (degrees from the bow).
    pub stern_sector_deg: f64,
    /// Passing distance in hull lengths of the larger ship.
    pub pass_lengths: f64,
    /// Passing distance in seconds of travel of the faster ship (s).
    pub pass_time: f64,
    /// Risk horizon in units of the time to cover `d_pass` at the faster ship's speed.
    pub horizon_factor: f64,
    /// Least risk horizon (s).
    pub horizon_min: f64,
    /// Fraction of the onset TCPA by which the give-way action must be substantial.
    pub early_fraction: f64,
    /// Least course alteration that is substantial and readily apparent (degrees).
    pub min_alteration_deg: f64,
    /// Least speed reduction that is substantial, as a fraction of the speed at onset.
    pub min_speed_cut: f64,
    /// Largest alteration to port tolerated where the rules ask for starboard (degrees).
    pub port_tolerance_deg: f64,
    /// Stand-on course tolerance (degrees).
    pub stand_on_course_deg: f64,
    /// Stand-on speed tolerance, as a fraction of the speed at onset.
    pub stand_on_speed: f64,
    /// How long a pair must be clear before its encounter ends (s).
    pub release_time: f64,
    /// Range, in ranges at onset, beyond which a risk-free pair is clear while still closing.
    pub release_range_factor: f64,
}

impl Default for AuditConfig {
    fn default() -> Self {
        Self {
            head_on_half_width_deg: 10.0,
            stern_sector_deg: 112.5,
            pass_lengths: 3.0,
            pass_time: 20.0,
            horizon_factor: 10.0,
            horizon_min: 60.0,
            early_fraction: 0.5,
            min_alteration_deg: 20.0,
            min_speed_cut: 0.5,
            port_tolerance_deg: 10.0,
            stand_on_course_deg: 10.0,
            stand_on_speed: 0.2,
            release_time: 10.0,
            release_range_factor: 2.0,
        }
    }
}

impl AuditConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        let c = self;
        if !(c.head_on_half_width_deg >= 0.0 && c.head_on_half_width_deg < 90.0) {
            return invalid("audit.head_on_half_width_deg", "must be in [0, 90)");
        }
        if !(c.stern_sector_deg > 90.0 && c.stern_sector_deg < 180.0) {
            return invalid("audit.stern_sector_deg", "must be between 90 and 180");
        }
        positive("audit.pass_lengths", c.pass_lengths)?;
        non_negative("audit.pass_time", c.pass_time)?;
        positive("audit.horizon_factor", c.horizon_factor)?;
        positive("audit.horizon_min", c.horizon_min)?;
        if !(c.early_fraction > 0.0 && c.early_fraction < 1.0) {
            return invalid("audit.early_fraction", "must be in (0, 1)");
        }
        if !(c.min_alteration_deg > 0.0 && c.min_alteration_deg < 180.0) {
            return invalid("audit.min_alteration_deg", "must be in (0, 180)");
        }
        if !(c.min_speed_cut > 0.0 && c.min_speed_cut <= 1.0) {
            return invalid("audit.min_speed_cut", "must be in (0, 1]");
        }
        if !(c.port_tolerance_deg >= 0.0 && c.port_tolerance_deg < 180.0) {
            return invalid("audit.port_tolerance_deg", "must be in [0, 180)");
        }
        if !(c.stand_on_course_deg >= 0.0 && c.stand_on_course_deg < 180.0) {
            return invalid("audit.stand_on_course_deg", "must be in [0, 180)");
        }
        non_negative("audit.stand_on_speed", c.stand_on_speed)?;
        non_negative("audit.release_time", c.release_time)?;
        if !(c.release_range_factor >= 1.0 && c.release_range_factor.is_finite()) {
            return invalid("audit.release_range_factor", "must be finite and >= 1");
        }
        Ok(())
    }

    /// The passing distance of ships of lengths `l1`, `l2` at speeds `s1`, `s2` (m).
    pub fn passing_distance(&self, l1: f64, l2: f64, s1: f64, s2: f64) -> f64 {
        (self.pass_lengths * l1.max(l2)).max(self.pass_time * s1.max(s2))
    }

    /// The risk horizon for a passing distance `d_pass` and the faster speed `speed` (s).
    pub fn horizon(&self, d_pass: f64, speed: f64) -> f64 {
        if speed > 0.0 {
            self.horizon_min.max(self.horizon_factor * d_pass / speed)
        } else {
            self.horizon_min
        }
    }
}

/// One ship's record: samples at the times given to [`audit`]. A sample with a non-finite
/// position or heading is a gap (the ship is not in the record then).
#[derive(Debug, Clone, Copy)]
pub struct Track<'a> {
    /// Hull length (m).
    pub length: f64,
    /// Collision radius (m): collisions are centre distances below the sum of two radii.
    pub radius: f64,
    /// East positions (m).
    pub x: &'a [f64],
    /// North positions (m).
    pub y: &'a [f64],
    /// Headings (rad, ENU).
    pub heading: &'a [f64],
    /// Speeds through the water (m/s).
    pub speed: &'a [f64],
}

/// Why an encounter ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// Past CPA with opening range, clear for the release time.
    Passed,
    /// Clear of risk for the release time without passing (beyond the horizon or far apart).
    Clear,
    /// The ships collided.
    Collision,
    /// The target left the record.
    TargetLost,
    /// The record ended first.
    RecordEnd,
}

/// A rule's verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Every check of the rule passed.
    Pass,
    /// At least one check of the rule failed.
    Fail,
    /// The rule does not bind own ship in this encounter.
    NotApplicable,
}

/// One criterion of own ship's conduct.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    /// The criterion (see the module docs).
    pub name: &'static str,
    /// The rules it belongs to.
    pub rules: &'static [&'static str],
    /// Whether own ship met it.
    pub passed: bool,
    /// Why, in words, with the figures.
    pub reason: String,
}

/// A rule's verdict with the reasons of its failed checks.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RuleVerdict {
    /// `rule8`, `rule13`, ... `rule17`.
    pub rule: &'static str,
    /// Pass, fail or not applicable.
    pub verdict: Verdict,
    /// The failed checks' reasons.
    pub reasons: Vec<String>,
}

/// The figures behind the verdicts (times in s from the record's start, distances in m,
/// angles in degrees). `None` where a figure does not exist.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Figures {
    /// TCPA and DCPA at onset.
    pub tcpa_onset: f64,
    /// DCPA at onset.
    pub dcpa_onset: f64,
    /// Range at onset.
    pub range_onset: f64,
    /// Target's relative bearing at onset (clockwise from own bow).
    pub bearing_onset_deg: f64,
    /// Target's heading minus own heading at onset (clockwise).
    pub course_difference_onset_deg: f64,
    /// The pair's passing distance.
    pub passing_distance: f64,
    /// The pair's risk horizon.
    pub horizon: f64,
    /// Sum of the collision radii.
    pub collision_distance: f64,
    /// When the unmanoeuvred TCPA has fallen to `early_fraction` of its onset value.
    pub deadline_t: f64,
    /// Least range over the encounter, and when.
    pub min_range: f64,
    /// Time of the least range (the pass).
    pub pass_t: f64,
    /// Largest starboard alteration before the pass.
    pub max_starboard_deg: f64,
    /// Largest port alteration before the pass.
    pub max_port_deg: f64,
    /// Least speed ratio before the pass.
    pub min_speed_ratio: f64,
    /// When the alteration (or speed cut) first reached its substantial size.
    pub action_t: Option<f64>,
    /// When that manoeuvre began (the deviation last at a tenth of the substantial size).
    pub action_begin_t: Option<f64>,
    /// Own ship's distance ahead of the target where it crossed her course line (ahead > 0).
    pub bow_crossing_range: Option<f64>,
    /// The Rule 17 point.
    pub rule17_t: Option<f64>,
    /// Stand-on: the largest course deviation before the point (excused samples aside).
    pub max_course_deviation_deg: Option<f64>,
    /// Stand-on: the largest speed deviation before the point, as a fraction.
    pub max_speed_deviation: Option<f64>,
    /// Stand-on: the largest port alteration after the point.
    pub port_after_rule17_deg: Option<f64>,
    /// Stand-on: samples before the point excused because own ship gave way to another ship.
    pub excused_samples: usize,
}

/// One encounter's verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EncounterVerdict {
    /// Index of the target in the `targets` given to [`audit`].
    pub target: usize,
    /// The role of own ship, fixed at onset.
    #[serde(rename = "type")]
    pub encounter: Encounter,
    /// Onset time (s).
    pub onset_t: f64,
    /// End time (s).
    pub end_t: f64,
    /// Why it ended.
    pub end_reason: EndReason,
    /// Whether no rule failed.
    pub compliant: bool,
    /// Every check made, passed or not.
    pub checks: Vec<Check>,
    /// Every rule of 8, 13, 14, 15, 16, 17 with its verdict.
    pub rules: Vec<RuleVerdict>,
    /// The figures behind them.
    pub figures: Figures,
}

/// The rules the audit judges, in report order.
pub const RULES: [&str; 6] = ["rule8", "rule13", "rule14", "rule15", "rule16", "rule17"];

/// The rules that bind own ship in an encounter of type `e`.
pub fn applicable_rules(e: Encounter) -> &'static [&'static str] {
    match e {
        Encounter::HeadOn => &["rule8", "rule14", "rule16"],
        Encounter::CrossingGiveWay => &["rule8", "rule15", "rule16"],
        Encounter::Overtaking => &["rule8", "rule13", "rule16"],
        Encounter::CrossingStandOn | Encounter::Overtaken => &["rule17"],
        Encounter::None => &[],
    }
}

/// Audits own ship's encounters with every target. `t` are the sample times (s, increasing);
/// each track has one sample per time. Returns the encounters ordered by onset, then target.
pub fn audit(
    t: &[f64],
    own: &Track<'_>,
    targets: &[Track<'_>],
    config: &AuditConfig,
) -> Result<Vec<EncounterVerdict>> {
    config.validate()?;
    if t.is_empty() {
        return invalid("t", "needs at least one sample");
    }
    if !t.iter().all(|x| x.is_finite()) || t.windows(2).any(|w| w[1] <= w[0]) {
        return invalid("t", "must be finite and strictly increasing");
    }
    let size = |track: &Track<'_>, field: &'static str| {
        let n = t.len();
        if track.x.len() != n
            || track.y.len() != n
            || track.heading.len() != n
            || track.speed.len() != n
        {
            return invalid(field, "x, y, heading and speed need one sample per time");
        }
        positive(field, track.length)?;
        non_negative(field, track.radius)?;
        Ok(ShipSize {
            length: track.length,
            radius: track.radius,
        })
    };
    let own_size = size(own, "own")?;
    let sizes = targets
        .iter()
        .map(|tr| size(tr, "targets"))
        .collect::<Result<Vec<_>>>()?;
    let mut stream = StreamAudit::new(config, own_size, &sizes)?;
    let sample = |tr: &Track<'_>, k: usize| ShipSample {
        x: tr.x[k],
        y: tr.y[k],
        heading: tr.heading[k],
        speed: tr.speed[k],
    };
    let mut row = vec![sample(own, 0); targets.len()];
    let mut out = Vec::new();
    for (k, &tk) in t.iter().enumerate() {
        for (r, tr) in row.iter_mut().zip(targets) {
            *r = sample(tr, k);
        }
        stream.push(tk, &sample(own, k), &row)?;
        out.extend(stream.ended().iter().map(|o| o.verdict(config)));
    }
    stream.finish();
    out.extend(stream.ended().iter().map(|o| o.verdict(config)));
    out.sort_by(|a, b| {
        a.onset_t
            .total_cmp(&b.onset_t)
            .then(a.target.cmp(&b.target))
    });
    Ok(out)
}
