//! The velocity-obstacle safety shield: whatever the policy commands, the executed velocity is
//! the admissible velocity nearest the command outside every sensed obstacle's cone (and, with
//! COLREG constraints on, on the right side of every give-way encounter).
//!
//! Each decision step ([`Shield::filter`]):
//! 1. a cone per contact within [`ShieldConfig::range`] (moving, in the configured
//!    [`ShieldMode`]) and per static disc (always the plain VO: a buoy does not take half the
//!    avoidance, so an IVO against it would let own ship run in), truncated at
//!    [`ShieldConfig::horizon`], with the combined hull radius inflated by [`Inflation`];
//! 2. with [`ShieldConfig::colreg`], per contact's role: head-on, give-way crossing and
//!    overtaking add the passing-side [`Wedge`] (no passing starboard to starboard, no crossing
//!    ahead); stand-on roles hold course and speed under [`Rule17Config`]; being overtaken adds
//!    no side rule;
//! 3. the geometry crate's exact selection, [`searoom_geometry::safe_velocity_with_rules`]
//!    (untimed: the report's times come from the hulls): safety first, then the rules, then
//!    the stand-on hold.
//!
//! A cone that cannot reach the VCS ([`VelocityObstacle::may_reach`]) forbids nothing the
//! selection could pick, so it is not built; only an infeasible step, whose fallback ranks
//! velocities by their TTC against every cone, builds them all and selects again.
//!
//! Frame: everything is over ground. The VCS passed in is shifted by the drift (current plus
//! leeway, see [`crate::vessel::reach::vcs`]), own and contact velocities are over ground, and so is the
//! executed velocity; turn it into an autopilot command with
//! [`crate::Command::from_velocity_over_ground`].
//!
//! Guarantee (with its assumptions): if every contact keeps a constant velocity over ground,
//! the mode is `vo` (an IVO or HIVO velocity is safe only if the other ship reciprocates), own
//! ship moves at the executed velocity and the sensing is exact, then the executed velocity
//! keeps the (inflated) discs apart for the horizon unless the step reports `infeasible`. In the
//! closed loop own ship needs part of the interval to reach the new velocity; the inflation
//! (`v_OR T` of eq. 4 is the relative travel in one action period) is what covers that transient.
//!
//! The report's times to collision are measured against the *uninflated* VO of every contact
//! (within range or not) and every static disc, untruncated, so that runs with different
//! inflation rules, horizons or with the shield off compare on the same scale.
//!
//! After the first steps have sized its buffers, a shield allocates nothing.

use serde::{Deserialize, Serialize};

use searoom_geometry::{
    AdaptiveRadius, ConeKind, MAX_MAGNITUDE, REL_SPEED_SQ_EPS, SafeVelocity, SelectionScratch, Vcs,
    VelocityObstacle, Wedge, cpa_unchecked, d_safe_unchecked, safe_velocity_with_rules_untimed,
    ttc_unchecked,
};

use crate::Vec2;
use crate::angle::{direction_angle, wrap_pi};
use crate::bounds::{MAX_ACCEL, MAX_DURATION, MAX_FACTOR, MAX_INTERVAL, MAX_RANGE, MAX_SPEED};
use crate::colreg::Encounter;
use crate::error::{Result, invalid, positive_within, within};

mod manoeuvre;

pub use manoeuvre::ManoeuvreConfig;
use manoeuvre::{Remembered, push_port_of, track};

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
    /// `d_safe` of eq. 4 with the current relative speed (default).
    #[default]
    DSafe,
    /// The adaptive radius of eqs. 6-7, between `r_OR` and `d_safe`.
    Adaptive,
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
    /// Radius inflation (default `d_safe`: the full margin of eq. 4).
    pub inflation: Inflation,
    /// Action period `T` of eqs. 4 and 7 (s, at most [`MAX_INTERVAL`]). Default 1, the scenarios' decision interval: the
    /// margin then covers one interval of relative travel, the time own ship needs to reach a
    /// new velocity while the cones assume it at once.
    pub action_period: f64,
    /// Largest acceleration of a contact `a_O_max` of eq. 4 (m/s^2, at most [`MAX_ACCEL`]).
    /// Default 0.5, a small
    /// outboard craft's (merchant ships manage 0.02-0.03); static discs use 0.
    pub obstacle_accel_max: f64,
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
            inflation: Inflation::DSafe,
            action_period: 1.0,
            obstacle_accel_max: 0.5,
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

/// Own ship as the shield sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OwnKinematics {
    /// Position (m).
    pub position: Vec2,
    /// Present velocity over ground (m/s).
    pub velocity_over_ground: Vec2,
    /// Collision radius (m).
    pub radius: f64,
}

/// A sensed moving contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactDisc {
    /// Position (m).
    pub position: Vec2,
    /// Velocity over ground (m/s).
    pub velocity: Vec2,
    /// Collision radius (m).
    pub radius: f64,
}

/// A static obstacle disc (buoy, pile, a piece of a coastline chain).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticDisc {
    /// Centre (m).
    pub center: Vec2,
    /// Radius (m).
    pub radius: f64,
}

/// What the shield did in one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShieldReport {
    /// Whether the executed velocity differs from the command.
    pub intervened: bool,
    /// The commanded velocity over ground (m/s).
    pub commanded: Vec2,
    /// The executed velocity over ground (m/s).
    pub executed: Vec2,
    /// `|executed - commanded|` (m/s).
    pub correction: f64,
    /// No admissible velocity was outside every cone; `executed` maximises the minimum TTC.
    pub infeasible: bool,
    /// The COLREG constraints left nothing safe and were dropped for this step.
    pub rules_relaxed: bool,
    /// Own ship held course and speed as a stand-on vessel this step.
    pub stand_on_held: bool,
    /// Minimum TTC of the command against the uninflated, untruncated VO of every contact and
    /// static disc (s, `inf` when none).
    pub min_ttc_before: f64,
    /// The same for the executed velocity (s).
    pub min_ttc_after: f64,
    /// Number of cones: one per contact in range and per static disc (those that cannot reach
    /// the VCS count too, though the shield does not build them).
    pub cones: usize,
    /// Number of COLREG passing-side constraints applied.
    pub rules: usize,
}

/// What [`Shield::build`] saw: the cones of one step, built or not, and whether own ship
/// stands on for any contact.
#[derive(Debug, Clone, Copy)]
struct InRange {
    cones: usize,
    standing_on: bool,
}

/// The shield with its preallocated buffers.
#[derive(Debug, Clone)]
pub struct Shield {
    config: ShieldConfig,
    adaptive: AdaptiveRadius,
    obstacles: Vec<VelocityObstacle>,
    /// The cones with the stand-on contacts' cones truncated at the Rule 17 threshold.
    held: Vec<VelocityObstacle>,
    /// Indices into `obstacles` of the contacts own ship stands on for.
    stand_on: Vec<usize>,
    rules: Vec<Wedge>,
    /// The manoeuvre setting's heading rules of this step (appended to `rules` by `build`).
    heading_rules: Vec<Wedge>,
    /// How many of `rules` are passing-side rules (the rest are heading rules).
    side_rules: usize,
    /// Whether the next `build` is this step's first (which advances the hold timers).
    new_step: bool,
    /// The scenario's bounds (south-west and north-east corners), for the manoeuvre setting.
    bounds: Option<([f64; 2], [f64; 2])>,
    scratch: SelectionScratch,
    /// Velocity over ground at the start of the current stand-on hold (kept across steps so
    /// that the tolerances do not let the course creep step by step).
    hold_reference: Option<Vec2>,
    /// Per contact (by place in the list): its encounter as the manoeuvre setting saw it begin.
    remembered: Vec<Option<Remembered>>,
    /// The hold's look-ahead for the stand-on contacts this step (s).
    hold_horizon: f64,
    /// This step's VCS heading sector as (starboard edge, width) (rad), when not a full circle.
    reach_sector: Option<(f64, f64)>,
    /// Whether give-way cones take the passing distance (off for the retry without it).
    pass_inflation: bool,
}

/// Time until the hull discs penetrate, for reports: `0` when they already overlap, `inf` for a
/// missing or grazing relative motion (closest approach within the selection's tolerance of
/// `1e-9 (1 + |p|)` of `r`: a velocity the selection put on a leg only touches).
fn hull_ttc(p: Vec2, w: Vec2, r: f64) -> f64 {
    let d2 = p.norm_squared();
    if d2 <= r * r {
        return 0.0;
    }
    let (a, b) = (w.norm_squared(), p.dot(&w));
    let graze = (r - 1e-9 * (1.0 + d2.sqrt())).max(0.0);
    if a <= REL_SPEED_SQ_EPS || b <= 0.0 || d2 - b * b / a >= graze * graze {
        return f64::INFINITY;
    }
    ttc_unchecked(p, w, r)
}

/// Whether every input of a filter is valid, in one pass without a `Result` per value (the
/// common case: a world's state): a sum of magnitudes within the geometry crate's bound means
/// every term is within it.
fn inputs_valid(
    commanded: Vec2,
    own: &OwnKinematics,
    contacts: &[ContactDisc],
    statics: &[StaticDisc],
) -> bool {
    let l1 = |v: Vec2| v.x.abs() + v.y.abs();
    let mut sum = l1(commanded) + l1(own.position) + l1(own.velocity_over_ground);
    let mut radii_ok = own.radius >= 0.0;
    for c in contacts {
        sum += l1(c.position) + l1(c.velocity) + c.radius;
        radii_ok &= c.radius >= 0.0;
    }
    for s in statics {
        sum += l1(s.center) + s.radius;
        radii_ok &= s.radius >= 0.0;
    }
    sum <= MAX_MAGNITUDE && radii_ok
}

/// The filter's inputs checked one by one: the error names the first bad one (`Ok` when all
/// are valid and only their sum overflowed).
fn check_inputs(
    commanded: Vec2,
    own: &OwnKinematics,
    contacts: &[ContactDisc],
    statics: &[StaticDisc],
) -> Result<()> {
    finite("commanded", commanded)?;
    finite("own.position", own.position)?;
    finite("own.velocity_over_ground", own.velocity_over_ground)?;
    radius("own.radius", own.radius)?;
    for c in contacts {
        finite("contacts.position", c.position)?;
        finite("contacts.velocity", c.velocity)?;
        radius("contacts.radius", c.radius)?;
    }
    for s in statics {
        finite("statics.center", s.center)?;
        radius("statics.radius", s.radius)?;
    }
    Ok(())
}

fn radius(field: &'static str, r: f64) -> Result<()> {
    within(
        field,
        r,
        0.0,
        MAX_MAGNITUDE,
        "must be finite, >= 0 and at most 1e12 m",
    )
}

fn finite(field: &'static str, v: Vec2) -> Result<()> {
    if v.x.abs() <= MAX_MAGNITUDE && v.y.abs() <= MAX_MAGNITUDE {
        Ok(())
    } else {
        invalid(field, "must be finite and within 1e12 in magnitude")
    }
}

impl Shield {
    /// A shield with validated settings.
    pub fn new(config: ShieldConfig) -> Result<Self> {
        Self::with_capacity(config, 0)
    }

    /// A shield whose buffers already hold `n_obstacles` cones (contacts plus statics).
    pub fn with_capacity(config: ShieldConfig, n_obstacles: usize) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            config,
            adaptive: AdaptiveRadius::new(config.adaptive_k_df, config.adaptive_k_tf)?,
            obstacles: Vec::with_capacity(n_obstacles),
            held: Vec::with_capacity(n_obstacles),
            stand_on: Vec::with_capacity(n_obstacles),
            rules: Vec::with_capacity(n_obstacles),
            heading_rules: Vec::with_capacity(2 * n_obstacles),
            side_rules: 0,
            new_step: true,
            bounds: None,
            scratch: SelectionScratch::with_capacity(n_obstacles),
            hold_reference: None,
            remembered: Vec::with_capacity(n_obstacles),
            hold_horizon: f64::INFINITY,
            reach_sector: None,
            pass_inflation: true,
        })
    }

    /// The area own ship must stay in (south-west and north-east corners); with the manoeuvre
    /// setting, near an edge velocities out of it are ruled out like a wrong passing side.
    pub fn set_bounds(&mut self, bounds: Option<([f64; 2], [f64; 2])>) {
        self.bounds = bounds;
    }

    /// Forgets the stand-on hold and the encounters in progress; call at the start of an
    /// episode.
    pub fn reset(&mut self) {
        self.hold_reference = None;
        self.remembered.clear();
    }

    /// The settings.
    pub fn config(&self) -> &ShieldConfig {
        &self.config
    }

    /// Total capacity of the buffers (elements); constant once the largest input has been seen.
    pub fn capacity(&self) -> usize {
        self.obstacles.capacity()
            + self.held.capacity()
            + self.stand_on.capacity()
            + self.rules.capacity()
            + self.scratch.capacity()
    }

    /// The cones the last step built (empty with the shield off): every cone that can reach
    /// the VCS, and after an infeasible step every cone.
    pub fn cones(&self) -> &[VelocityObstacle] {
        &self.obstacles
    }

    /// The COLREG constraints of the last step.
    pub fn rules(&self) -> &[Wedge] {
        &self.rules
    }

    /// The inflated radius of a cone: combined radius `r0`, relative position `p`, present
    /// relative velocity `rel`, the obstacle's largest acceleration `a`, all finite and the
    /// radius and acceleration non-negative (as [`Shield::filter`] checks them).
    pub fn inflated_radius(&self, r0: f64, p: Vec2, rel: Vec2, a: f64) -> Result<f64> {
        let t = self.config.action_period;
        // `t` and `a` were validated with the config, `r0` and `rel` with the filter's inputs.
        Ok(match self.config.inflation {
            Inflation::None => r0,
            Inflation::DSafe => d_safe_unchecked(r0, rel.norm(), t, a),
            Inflation::Adaptive => {
                let ds = d_safe_unchecked(r0, rel.norm(), t, a);
                let d_c = p.norm() - r0;
                let t_c = ttc_unchecked(p, rel, r0);
                self.adaptive.radius(r0, ds, d_c, t_c, t)?
            }
        })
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
        let min_ttc_before = self.hull_min_ttc(commanded, own, contacts, statics);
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
                commanded,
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
            None => safe_velocity_with_rules_untimed(
                commanded,
                vcs,
                &self.obstacles,
                &self.rules,
                &mut self.scratch,
            )?,
        };
        if cfg.colreg && cfg.colreg_manoeuvre.is_some() {
            let step = (kind, own, contacts, statics, roles);
            out = self.manoeuvre_fallbacks(out, commanded, vcs, step)?;
        }
        if out.infeasible && self.obstacles.len() < in_range.cones {
            // The fallback ranks velocities by their TTC against every cone, beyond its
            // horizon too: it needs the cones left out.
            self.build(kind, own, contacts, statics, roles, None)?;
            out = safe_velocity_with_rules_untimed(
                commanded,
                vcs,
                &self.obstacles,
                &self.rules,
                &mut self.scratch,
            )?;
        }
        let executed = out.velocity;
        Ok(ShieldReport {
            intervened: out.intervened,
            commanded,
            executed,
            correction: out.correction,
            infeasible: out.infeasible,
            rules_relaxed: out.rules_relaxed,
            stand_on_held,
            min_ttc_before,
            min_ttc_after: if executed == commanded {
                min_ttc_before
            } else {
                self.hull_min_ttc(executed, own, contacts, statics)
            },
            cones: in_range.cones,
            rules: self.rules.len(),
        })
    }

    /// Builds the cones (and the rules and stand-on indices) of one step. With `reach` (the
    /// VCS's bounding disc), a cone that cannot reach it is counted but not built
    /// ([`VelocityObstacle::may_reach`]): the selection would drop it, and most cones are such
    /// (far contacts, whose cones are narrow and whose horizon keeps the forbidden speeds
    /// high), while building one is most of the shield's cost per contact.
    fn build(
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
        };
        let manoeuvre = cfg.colreg_manoeuvre.filter(|_| cfg.colreg);
        if manoeuvre.is_some() && self.remembered.len() < contacts.len() {
            self.remembered.resize(contacts.len(), None);
        }
        self.hold_horizon = cfg.rule17.tcpa;
        for (i, c) in contacts.iter().enumerate() {
            let p = c.position - own.position;
            if p.norm_squared() > range_sq {
                continue;
            }
            in_range.cones += 1;
            let rel = v_r - c.velocity;
            let mut r =
                self.inflated_radius(own.radius + c.radius, p, rel, cfg.obstacle_accel_max)?;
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
            let built = may_reach(kind, p, c.velocity, r);
            if built {
                push(&mut self.obstacles, kind, p, c.velocity, r)?;
            }
            if !cfg.colreg {
                continue;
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
            if role.is_stand_on() && tcpa > hold_until {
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
            let r = self.inflated_radius(own.radius + s.radius, p, v_r, 0.0)?;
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
        }
        // The passing-side rules first, then the manoeuvre's heading rules.
        self.side_rules = self.rules.len();
        self.rules.extend_from_slice(&self.heading_rules);
        self.new_step = false;
        Ok(in_range)
    }

    /// The VCS restricted to the hold's reference velocity give or take the Rule 17 tolerances,
    /// or `None` when that leaves nothing admissible (e.g. a ship already turning hard).
    fn hold_set(&self, vcs: &Vcs, current: Vec2) -> Option<Vcs> {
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

    fn hull_min_ttc(
        &self,
        u: Vec2,
        own: &OwnKinematics,
        contacts: &[ContactDisc],
        statics: &[StaticDisc],
    ) -> f64 {
        let moving = contacts.iter().map(|c| {
            hull_ttc(
                c.position - own.position,
                u - c.velocity,
                own.radius + c.radius,
            )
        });
        let fixed = statics
            .iter()
            .map(|s| hull_ttc(s.center - own.position, u, own.radius + s.radius));
        moving.chain(fixed).fold(f64::INFINITY, f64::min)
    }
}
