//! The shield's configuration: mode, inflation, range, horizon, COLREG constraints and the
//! Rule 17 stand-on hold.

use serde::{Deserialize, Serialize};

use searoom_geometry::ConeKind;

use super::ManoeuvreConfig;
use crate::bounds::{MAX_ACCEL, MAX_DURATION, MAX_FACTOR, MAX_INTERVAL, MAX_RANGE, MAX_SPEED};
use crate::error::{Result, invalid, positive_within, within};

/// Which cones the shield builds for moving contacts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShieldMode {
    /// No shield: the command passes through (the report is still filled in).
    Off,
    /// The velocity obstacle of eq. 1: contacts keep their velocity.
    Vo,
    /// The interactive VO of eq. 2: contacts take half the avoidance.
    Ivo,
    /// The hybrid of eq. 3 (default).
    #[default]
    Hivo,
}

/// Every shield mode by the name configurations and Python use for it (`ShieldConfig::mode`).
pub const SHIELD_MODES: &[(&str, ShieldMode)] = &[
    ("off", ShieldMode::Off),
    ("vo", ShieldMode::Vo),
    ("ivo", ShieldMode::Ivo),
    ("hivo", ShieldMode::Hivo),
];

impl ShieldMode {
    /// Every mode, in the order of [`SHIELD_MODES`].
    pub const ALL: [ShieldMode; 4] = [
        ShieldMode::Off,
        ShieldMode::Vo,
        ShieldMode::Ivo,
        ShieldMode::Hivo,
    ];

    /// The mode's name in configurations (its serde name).
    pub fn name(self) -> &'static str {
        match self {
            ShieldMode::Off => "off",
            ShieldMode::Vo => "vo",
            ShieldMode::Ivo => "ivo",
            ShieldMode::Hivo => "hivo",
        }
    }

    /// The cone kind of a shielding mode (`None` for `Off`).
    pub fn cone_kind(self) -> Option<ConeKind> {
        match self {
            ShieldMode::Off => None,
            ShieldMode::Vo => Some(ConeKind::Vo),
            ShieldMode::Ivo => Some(ConeKind::Ivo),
            ShieldMode::Hivo => Some(ConeKind::Hivo),
        }
    }
}

/// How the combined hull radius `r_OR` of each cone is inflated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Inflation {
    /// The bare combined radius.
    None,
    /// `d_safe` of eq. 4 with the current relative speed.
    DSafe,
    /// The adaptive radius of eqs. 6-7, between `r_OR` and `d_safe`.
    Adaptive,
    /// `d_safe` plus a confidence bound on the contact's track: the radius within which the
    /// contact's true position lies with probability [`ShieldConfig::tracked_confidence`] at
    /// the closest approach (present velocities, at most the horizon), from the track's
    /// position and velocity covariance grown to that time (see [`crate::vessel::track`]).
    /// An exact contact (zero covariance) gets `d_safe` exactly, so on exact sensing this is
    /// `d_safe`. The default, on the soak of docs/safety.md.
    #[default]
    Tracked,
}

/// Rule 17 for own ship as the stand-on vessel (crossing stand-on and being overtaken).
///
/// While some stand-on contact's `tcpa` (at the present velocities) exceeds [`Rule17Config::tcpa`],
/// the VCS is restricted to the velocity own ship had when the hold began, give or take the
/// tolerances (so course and speed do not creep by a tolerance per step), and that contact's
/// cone is truncated at `tcpa` seconds: only an immediate danger (a collision within that time
/// at a held velocity) counts, the give-way ship is trusted with the rest. When the restricted
/// set holds nothing safe (cones and rules), the hold is released for the step (Rule 17(b)).
/// Below the threshold own ship acts like a give-way ship would, without side rule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Rule17Config {
    /// Hold while the give-way ship's `tcpa` exceeds this (s, at most [`MAX_DURATION`]).
    /// Default 60: half the default
    /// horizon; the give-way ship has had the first half of the look-ahead to act (Rule 17(a)(ii)
    /// then lets own ship act), and the second half leaves own ship the time to avoid alone.
    pub tcpa: f64,
    /// Heading freedom about the present heading while holding (degrees, at most 180).
    /// Default 1: course
    /// keeping, well inside the 10 degrees a rule monitor (CommonOcean) tolerates.
    pub heading_tolerance_deg: f64,
    /// Speed freedom about the present speed while holding (m/s, at most [`MAX_SPEED`]).
    /// Default 0.1.
    pub speed_tolerance: f64,
}

impl Default for Rule17Config {
    fn default() -> Self {
        Self {
            tcpa: 60.0,
            heading_tolerance_deg: 1.0,
            speed_tolerance: 0.1,
        }
    }
}

/// Shield settings. Every field has a default, so `{}` is the default shield.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShieldConfig {
    /// Cone form for moving contacts (default `hivo`).
    pub mode: ShieldMode,
    /// Time horizon of the cones (s, at most [`MAX_DURATION`], or `inf`). Default 120: a small craft at 3 m/s against ships of up to
    /// 8-9 m/s looks some 1.4 km ahead, beyond the 1.1 km stage range of public evaluators.
    pub horizon: f64,
    /// Radius inflation (default `tracked`: the full margin of eq. 4, `d_safe`, plus each
    /// track's confidence bound; `d_safe` itself on exact contacts).
    pub inflation: Inflation,
    /// Action period `T` of eqs. 4 and 7 (s, at most [`MAX_INTERVAL`]). Default 1, the scenarios' decision interval: the
    /// margin then covers one interval of relative travel, the time own ship needs to reach a
    /// new velocity while the cones assume it at once.
    pub action_period: f64,
    /// Largest acceleration of a contact `a_O_max` of eq. 4 (m/s^2, at most [`MAX_ACCEL`]).
    /// Default 0.5, a small
    /// outboard craft's (merchant ships manage 0.02-0.03); static discs use 0.
    pub obstacle_accel_max: f64,
    /// Chance level of the `tracked` inflation's bound (in (0, 1); default 0.99): the
    /// contact's true position lies within the bound with this probability when its track's
    /// errors are Gaussian with the track's covariance.
    pub tracked_confidence: f64,
    /// Longest look-ahead of the `tracked` bound (s, at most [`MAX_DURATION`], or `inf`: the
    /// horizon): the bound is the track's spread at the closest approach, but at most this far
    /// ahead. The shield decides again every step on refined tracks, so the spread that counts
    /// is the one own ship could not react to.
    pub tracked_lookahead: f64,
    /// Whether each cone's radius also takes the distance own ship's path can stray over the
    /// interval from the straight line at the executed velocity, the turn and speed change
    /// under way included ([`crate::vessel::reach::ReachableSet::path_deviation_bound`], set
    /// by the environment each step with [`super::Shield::set_path_margin`]). Default false.
    pub path_margin: bool,
    /// Distance factor `k_df` of eq. 7 (adaptive inflation; at most [`MAX_FACTOR`]; default 1).
    pub adaptive_k_df: f64,
    /// Time factor `k_tf` of eq. 7 (adaptive inflation; at most [`MAX_FACTOR`]; default 1).
    pub adaptive_k_tf: f64,
    /// Whether COLREG constraints apply (default true).
    pub colreg: bool,
    /// Contacts whose centre is farther than this are ignored (m, at most [`MAX_RANGE`];
    /// `None`: none ignored).
    /// Default 3000: at a closing speed of 25 m/s (two fast craft) nothing beyond it reaches own
    /// ship within the default horizon.
    pub range: Option<f64>,
    /// Own ship as the stand-on vessel.
    pub rule17: Rule17Config,
    /// The COLREG manoeuvre setting (default `None`: off; `{}` turns it on with defaults).
    pub colreg_manoeuvre: Option<ManoeuvreConfig>,
}

impl Default for ShieldConfig {
    fn default() -> Self {
        Self {
            mode: ShieldMode::Hivo,
            horizon: 120.0,
            inflation: Inflation::Tracked,
            action_period: 1.0,
            obstacle_accel_max: 0.5,
            tracked_confidence: 0.99,
            tracked_lookahead: 10.0,
            path_margin: false,
            adaptive_k_df: 1.0,
            adaptive_k_tf: 1.0,
            colreg: true,
            range: Some(3000.0),
            rule17: Rule17Config::default(),
            colreg_manoeuvre: None,
        }
    }
}

impl ShieldConfig {
    /// The factor `k` of the `tracked` bound: for an isotropic Gaussian position error of
    /// standard deviation `sigma` per axis the distance is Rayleigh-distributed, and lies
    /// within `k sigma` with probability `c` for `k = sqrt(-2 ln(1 - c))` (3.03 at 99 %).
    pub fn tracked_factor(&self) -> f64 {
        (-2.0 * (1.0 - self.tracked_confidence).ln()).sqrt()
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        if !(self.horizon > 0.0 && self.horizon <= MAX_DURATION || self.horizon == f64::INFINITY) {
            return invalid(
                "shield.horizon",
                "must be > 0 and at most 1e6 s, or inf (untruncated cones)",
            );
        }
        positive_within(
            "shield.action_period",
            self.action_period,
            MAX_INTERVAL,
            "must be finite, > 0 and at most 3600 s",
        )?;
        within(
            "shield.obstacle_accel_max",
            self.obstacle_accel_max,
            0.0,
            MAX_ACCEL,
            "must be finite, >= 0 and at most 100 m/s^2",
        )?;
        let c = self.tracked_confidence;
        if c.is_nan() || c <= 0.0 || c >= 1.0 {
            return invalid(
                "shield.tracked_confidence",
                "must be a probability strictly between 0 and 1",
            );
        }
        let l = self.tracked_lookahead;
        if !(l == f64::INFINITY || (0.0..=MAX_DURATION).contains(&l)) {
            return invalid(
                "shield.tracked_lookahead",
                "must be >= 0 and at most 1e6 s, or inf (the horizon)",
            );
        }
        const FACTOR: &str = "must be finite, > 0 and at most 1e6";
        positive_within(
            "shield.adaptive_k_df",
            self.adaptive_k_df,
            MAX_FACTOR,
            FACTOR,
        )?;
        positive_within(
            "shield.adaptive_k_tf",
            self.adaptive_k_tf,
            MAX_FACTOR,
            FACTOR,
        )?;
        if let Some(r) = self.range {
            positive_within(
                "shield.range",
                r,
                MAX_RANGE,
                "must be finite, > 0 and at most 1e8 m",
            )?;
        }
        within(
            "shield.rule17.tcpa",
            self.rule17.tcpa,
            0.0,
            MAX_DURATION,
            "must be finite, >= 0 and at most 1e6 s",
        )?;
        within(
            "shield.rule17.heading_tolerance_deg",
            self.rule17.heading_tolerance_deg,
            0.0,
            180.0,
            "must be in [0, 180] degrees",
        )?;
        within(
            "shield.rule17.speed_tolerance",
            self.rule17.speed_tolerance,
            0.0,
            MAX_SPEED,
            "must be finite, >= 0 and at most 100 m/s",
        )?;
        if let Some(m) = self.colreg_manoeuvre {
            m.validate()?;
        }
        Ok(())
    }
}
