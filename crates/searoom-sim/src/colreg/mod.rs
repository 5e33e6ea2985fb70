//! COLREG encounter classification per pair (own ship, target): head-on (Rule 14), crossing
//! give-way / stand-on (Rules 15-17), overtaking / being overtaken (Rule 13), or none.
//!
//! Geometry, from own ship's view (angles in degrees, clockwise, `[0, 360)`):
//! - `bearing`: the target's relative bearing from own bow;
//! - `course_difference`: the target's heading minus own heading (clockwise);
//! - the target's bearing of own ship then follows: `bearing_from_target = bearing + 180 -
//!   course_difference`.
//!
//! Sectors, checked in this order (`s` = stern sector start, 112.5; `w` = head-on half-width):
//! 1. `Overtaking`: own ship lies in the target's stern sector, `bearing_from_target in
//!    [s, 360 - s]` (Rule 13 applies notwithstanding the crossing rules; boundaries count as
//!    overtaking, Rule 13(c): in doubt, assume so).
//! 2. `Overtaken`: the target lies in own stern sector, `bearing in [s, 360 - s]`.
//! 3. `HeadOn`: each ship sees the other within `w` of its bow (`|bearing| <= w` and
//!    `|bearing_from_target| <= w`); the test is symmetric, so both ships agree, and it admits
//!    course differences within `2 w` of reciprocal. Boundaries count as head-on (Rule 14(c)).
//! 4. Crossing: `CrossingGiveWay` with the target on own starboard side (`bearing in (0, s)`),
//!    `CrossingStandOn` on the port side. Dead ahead (`bearing = 0`) gives way unless own ship
//!    is on the target's starboard side, in which case the target gives way.
//!
//! Risk of collision gates every role: `0 <= tcpa <= t_max` and `dcpa <= d_min`, from the
//! velocities over ground, with some relative motion. Headings (the bow) define the sectors.
//!
//! Two ships back to back, each in the other's stern sector, are `Overtaking` from both views;
//! under forward motion they are diverging, so the risk gate keeps them out.
//!
//! Hysteresis ([`EncounterTracker`]): a role is assigned when risk appears and then held,
//! whatever the geometry does, until the pair has been *clear* for `release_time` seconds in a
//! row, where clear means no risk and the encounter over: past CPA (`tcpa < 0`), CPA beyond
//! the horizon (`tcpa > t_max`) or farther apart than `release_range`. A give-way ship's
//! manoeuvre removes the risk while the ships still close, so its role stays until they have
//! passed.
//!
//! [`audit`] judges recorded encounters against the rules.
//!
//! Uses only the shared files: the rules know nothing of worlds, shields or scenarios.

pub mod audit;

use serde::{Deserialize, Serialize};

use searoom_geometry::{Cpa, REL_SPEED_SQ_EPS, cpa_unchecked};

use crate::Vec2;
use crate::angle::{course_difference, relative_bearing};
use crate::bounds::{MAX_DURATION, MAX_RANGE, MIN_TIME_SCALE};
use crate::error::{Result, invalid, non_negative, positive, within};

/// Encounter thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColregConfig {
    /// Head-on half-width `w` (degrees). Default 10: tools use 5 to 22.5; with the symmetric
    /// two-bearing test, 10 accepts every situation the common "bearing within 5, course within
    /// 5 of reciprocal" rule (TUD_RL, DNV trafficgen) calls head-on, while fine crossings
    /// beyond it stay crossings.
    pub head_on_half_width_deg: f64,
    /// Start of the stern sector `s` (degrees from the bow; 22.5 abaft the beam).
    pub stern_sector_deg: f64,
    /// Risk horizon: largest `tcpa` that counts (s, in `[MIN_TIME_SCALE, MAX_DURATION]`).
    pub t_max: f64,
    /// Risk distance: largest `dcpa` that counts (m, at most [`MAX_RANGE`]).
    pub d_min: f64,
    /// How long a pair must stay clear before its role is released (s, at most
    /// [`MAX_DURATION`]).
    pub release_time: f64,
    /// Range beyond which a risk-free pair counts as clear even while closing (m, at most
    /// [`MAX_RANGE`]).
    pub release_range: f64,
}

impl Default for ColregConfig {
    /// `t_max` 300 s and `d_min` 100 m follow the horizons and minimum CPA of public
    /// evaluators (see the project's COLREG notes); a role is released after 10 s clear, the
    /// range criterion at 1 km.
    fn default() -> Self {
        Self {
            head_on_half_width_deg: 10.0,
            stern_sector_deg: 112.5,
            t_max: 300.0,
            d_min: 100.0,
            release_time: 10.0,
            release_range: 1000.0,
        }
    }
}

impl ColregConfig {
    /// Encounter thresholds at the scale of large ships: a 30-minute risk horizon, half a
    /// nautical mile minimum CPA, roles released after a minute clear or beyond 5 NM.
    pub fn large_ship() -> Self {
        const NM: f64 = 1852.0;
        Self {
            t_max: 1800.0,
            d_min: 0.5 * NM,
            release_time: 60.0,
            release_range: 5.0 * NM,
            ..Self::default()
        }
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        non_negative("colreg.head_on_half_width_deg", self.head_on_half_width_deg)?;
        positive("colreg.stern_sector_deg", self.stern_sector_deg)?;
        if !(self.stern_sector_deg > 90.0 && self.stern_sector_deg < 180.0) {
            return invalid("colreg.stern_sector_deg", "must be between 90 and 180");
        }
        if self.head_on_half_width_deg >= 90.0 {
            return invalid("colreg.head_on_half_width_deg", "must be below 90");
        }
        within(
            "colreg.t_max",
            self.t_max,
            MIN_TIME_SCALE,
            MAX_DURATION,
            "must be in [1e-3, 1e6] s",
        )?;
        within(
            "colreg.d_min",
            self.d_min,
            0.0,
            MAX_RANGE,
            "must be finite, >= 0 and at most 1e8 m",
        )?;
        within(
            "colreg.release_time",
            self.release_time,
            0.0,
            MAX_DURATION,
            "must be finite, >= 0 and at most 1e6 s",
        )?;
        within(
            "colreg.release_range",
            self.release_range,
            0.0,
            MAX_RANGE,
            "must be finite, >= 0 and at most 1e8 m",
        )
    }
}

/// The encounter type, from own ship's point of view.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Encounter {
    /// No risk of collision.
    #[default]
    None,
    /// Rule 14: both alter to starboard.
    HeadOn,
    /// Rule 15/16: the target is on own starboard side; own ship keeps out of the way.
    CrossingGiveWay,
    /// Rule 15/17: the target is on own port side; own ship keeps course and speed.
    CrossingStandOn,
    /// Rule 13: own ship is overtaking and keeps out of the way.
    Overtaking,
    /// Rule 13/17: own ship is being overtaken and stands on.
    Overtaken,
}

impl Encounter {
    /// Every variant, `None` first.
    pub const ALL: [Encounter; 6] = [
        Encounter::None,
        Encounter::HeadOn,
        Encounter::CrossingGiveWay,
        Encounter::CrossingStandOn,
        Encounter::Overtaking,
        Encounter::Overtaken,
    ];

    /// Snake-case name, as serialised.
    pub fn name(self) -> &'static str {
        match self {
            Encounter::None => "none",
            Encounter::HeadOn => "head_on",
            Encounter::CrossingGiveWay => "crossing_give_way",
            Encounter::CrossingStandOn => "crossing_stand_on",
            Encounter::Overtaking => "overtaking",
            Encounter::Overtaken => "overtaken",
        }
    }

    /// Whether own ship must act (head-on counts: both ships alter).
    pub fn is_give_way(self) -> bool {
        matches!(
            self,
            Encounter::HeadOn | Encounter::CrossingGiveWay | Encounter::Overtaking
        )
    }

    /// Whether own ship keeps course and speed (Rule 17).
    pub fn is_stand_on(self) -> bool {
        matches!(self, Encounter::CrossingStandOn | Encounter::Overtaken)
    }
}

/// What the classifier needs of a ship: position, heading (the bow) and velocity over ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position (m).
    pub position: Vec2,
    /// Heading (rad, ENU).
    pub heading: f64,
    /// Velocity over ground (m/s).
    pub velocity: Vec2,
}

fn wrap360(a: f64) -> f64 {
    // One shift within a turn of the range (the same result as the remainder, which is a slow
    // software routine).
    let w = if (0.0..360.0).contains(&a) {
        return a;
    } else if (-360.0..0.0).contains(&a) {
        a + 360.0
    } else if (360.0..720.0).contains(&a) {
        a - 360.0
    } else {
        a.rem_euclid(360.0)
    };
    if w >= 360.0 { 0.0 } else { w }
}

fn wrap180(a: f64) -> f64 {
    let w = wrap360(a);
    if w >= 180.0 { w - 360.0 } else { w }
}

/// The target's bearing of own ship (degrees, clockwise from the target's bow).
pub fn bearing_from_target_deg(bearing_deg: f64, course_difference_deg: f64) -> f64 {
    wrap360(bearing_deg + 180.0 - course_difference_deg)
}

/// The sector classification alone, without the risk gate (degrees, see the module docs).
pub fn classify_sector(
    bearing_deg: f64,
    course_difference_deg: f64,
    config: &ColregConfig,
) -> Encounter {
    let beta = wrap360(bearing_deg);
    let beta_t = bearing_from_target_deg(beta, course_difference_deg);
    let s = config.stern_sector_deg;
    let w = config.head_on_half_width_deg;
    let stern = |b: f64| b >= s && b <= 360.0 - s;
    let bow = |b: f64| wrap180(b).abs() <= w;
    if stern(beta_t) {
        Encounter::Overtaking
    } else if stern(beta) {
        Encounter::Overtaken
    } else if bow(beta) && bow(beta_t) {
        Encounter::HeadOn
    } else if beta == 0.0 {
        // Dead ahead: whoever has the other on its starboard side gives way.
        if beta_t > 0.0 && beta_t < 180.0 {
            Encounter::CrossingStandOn
        } else {
            Encounter::CrossingGiveWay
        }
    } else if beta < s {
        Encounter::CrossingGiveWay
    } else {
        Encounter::CrossingStandOn
    }
}

/// One pair's geometry and risk at an instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assessment {
    /// Target's relative bearing from own bow (degrees, clockwise, `[0, 360)`).
    pub bearing_deg: f64,
    /// Target's heading minus own heading (degrees, clockwise, `[0, 360)`).
    pub course_difference_deg: f64,
    /// Range (m).
    pub range: f64,
    /// Closest point of approach from the velocities over ground.
    pub cpa: Cpa,
    /// Whether the risk gate holds.
    pub risk: bool,
    /// The sector classification, whatever the risk.
    pub sector: Encounter,
}

impl Assessment {
    /// The gated classification: the sector if there is risk, else `None`.
    pub fn encounter(&self) -> Encounter {
        if self.risk {
            self.sector
        } else {
            Encounter::None
        }
    }
}

/// Assesses the pair (own ship, target) at this instant.
pub fn assess(own: &Pose, target: &Pose, config: &ColregConfig) -> Assessment {
    let (p, cpa, risk) = risk_gate(own, target, config);
    let bearing_deg = relative_bearing(own.position, own.heading, target.position).to_degrees();
    let course_difference_deg = course_difference(own.heading, target.heading).to_degrees();
    Assessment {
        bearing_deg,
        course_difference_deg,
        range: p.norm(),
        cpa,
        risk,
        sector: classify_sector(bearing_deg, course_difference_deg, config),
    }
}

/// The relative position, the CPA and whether the risk gate holds.
fn risk_gate(own: &Pose, target: &Pose, config: &ColregConfig) -> (Vec2, Cpa, bool) {
    let p = target.position - own.position;
    let v = own.velocity - target.velocity;
    let cpa = cpa_unchecked(p, v);
    let moving = v.norm_squared() > REL_SPEED_SQ_EPS;
    let risk = moving && cpa.tcpa >= 0.0 && cpa.tcpa <= config.t_max && cpa.dcpa <= config.d_min;
    (p, cpa, risk)
}

/// [`assess`] as an [`EncounterTracker`] needs it: the bearing, course difference and sector
/// (an arctangent) are worked out only when there is risk and `role_held` is false, the one
/// case the tracker reads them; otherwise they are NaN, NaN and [`Encounter::None`].
pub fn assess_for_tracker(
    own: &Pose,
    target: &Pose,
    config: &ColregConfig,
    role_held: bool,
) -> Assessment {
    let (p, cpa, risk) = risk_gate(own, target, config);
    if risk && !role_held {
        return assess(own, target, config);
    }
    Assessment {
        bearing_deg: f64::NAN,
        course_difference_deg: f64::NAN,
        range: p.norm(),
        cpa,
        risk,
        sector: Encounter::None,
    }
}

/// The gated classification of this instant, without hysteresis.
pub fn classify(own: &Pose, target: &Pose, config: &ColregConfig) -> Encounter {
    assess(own, target, config).encounter()
}

/// The role held for one pair across steps (see the module docs for the rule).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EncounterTracker {
    role: Encounter,
    clear_for: f64,
}

impl EncounterTracker {
    /// A tracker holding no role.
    pub fn new() -> Self {
        Self::default()
    }

    /// The role held now.
    pub fn role(&self) -> Encounter {
        self.role
    }

    /// How long the pair has been clear while holding a role (s).
    pub fn clear_for(&self) -> f64 {
        self.clear_for
    }

    /// Forgets the role.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Updates with this step's assessment, `dt` seconds after the previous one; returns the
    /// role held now.
    pub fn update(&mut self, a: &Assessment, config: &ColregConfig, dt: f64) -> Encounter {
        if self.role == Encounter::None {
            if a.risk {
                self.role = a.sector;
                self.clear_for = 0.0;
            }
            return self.role;
        }
        let over = a.cpa.tcpa < 0.0 || a.cpa.tcpa > config.t_max || a.range > config.release_range;
        let clear = !a.risk && over;
        if clear {
            self.clear_for += dt.max(0.0);
            if self.clear_for >= config.release_time {
                self.reset();
            }
        } else {
            self.clear_for = 0.0;
        }
        self.role
    }

    /// [`EncounterTracker::update`] from the two poses.
    pub fn observe(
        &mut self,
        own: &Pose,
        target: &Pose,
        config: &ColregConfig,
        dt: f64,
    ) -> Encounter {
        self.update(&assess(own, target, config), config, dt)
    }
}
