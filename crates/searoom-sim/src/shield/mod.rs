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
//! ship moves at the executed velocity and the sensing is exact (with tracked sensing: to the
//! chance level of the `tracked` bound, when the track's errors are Gaussian with its
//! covariance), then the executed velocity
//! keeps the (inflated) discs apart for the horizon unless the step reports `infeasible`. In the
//! closed loop own ship needs part of the interval to reach the new velocity; the inflation
//! (`v_OR T` of eq. 4 is the relative travel in one action period) is what covers that transient.
//! On a `stand_on_held` step the stand-on contacts' cones reach only `rule17.tcpa` (see
//! [`Rule17Config`]). An infeasible step that leaves own ship at rest also reports the heading to
//! turn to in place ([`ShieldReport::rest_heading`]): a velocity of zero has none.
//!
//! The report's times to collision are measured against the *uninflated* VO of every contact
//! (within range or not) and every static disc, untruncated, so that runs with different
//! inflation rules, horizons or with the shield off compare on the same scale.
//!
//! After the first steps have sized its buffers, a shield allocates nothing.
//!
//! Here: the inputs and [`Shield`]; `config`, `cones` (cones and inflation), `select` (the
//! selection and its fall-backs), `report`, `manoeuvre` (the COLREG manoeuvre setting). Uses
//! `colreg`, `vessel` (in docs) and the shared files; never `world`, `env` or `batch`.

use searoom_geometry::{AdaptiveRadius, MAX_MAGNITUDE, SelectionScratch, VelocityObstacle, Wedge};

use crate::Vec2;
use crate::error::{Result, invalid, within};
use crate::vessel::track::TrackCovariance;

mod cones;
mod config;
mod manoeuvre;
mod report;
mod select;

pub use config::{Inflation, Rule17Config, SHIELD_MODES, ShieldConfig, ShieldMode};
pub use report::ShieldReport;

pub use manoeuvre::ManoeuvreConfig;
use manoeuvre::Remembered;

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
    /// The track's covariance ([`TrackCovariance::EXACT`] for an exact contact); only the
    /// `tracked` inflation reads it.
    pub covariance: TrackCovariance,
}

/// A static obstacle disc (buoy, pile, a piece of a coastline chain).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticDisc {
    /// Centre (m).
    pub center: Vec2,
    /// Radius (m).
    pub radius: f64,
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
    /// The velocity a stand-on ship keeps while giving way to no one (manoeuvre setting).
    keep_reference: Option<Vec2>,
    /// Per contact (by place in the list): its encounter as the manoeuvre setting saw it begin.
    remembered: Vec<Option<Remembered>>,
    /// With [`Shield::filter_identified`]: the contact id of each entry of `remembered`
    /// (ascending), and a spare buffer for realigning them to a new contact list.
    remembered_ids: Vec<usize>,
    spare: Vec<(usize, Option<Remembered>)>,
    /// Whether the report measures its times to collision (off for traffic, which reads
    /// only the executed velocity).
    report_times: bool,
    /// The hold's look-ahead for the stand-on contacts this step (s).
    hold_horizon: f64,
    /// This step's VCS heading sector as (starboard edge, width) (rad), when not a full circle.
    reach_sector: Option<(f64, f64)>,
    /// Whether give-way cones take the passing distance (off for the retry without it).
    pass_inflation: bool,
    /// Per contact of the last step: the `tracked` bound added to its cone's radius (m).
    inflations: Vec<f64>,
    /// [`ShieldConfig::tracked_factor`], worked out once.
    tracked_factor: f64,
    /// This step's path margin ([`ShieldConfig::path_margin`], m; 0 when off).
    path_margin: f64,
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
            keep_reference: None,
            remembered: Vec::with_capacity(n_obstacles),
            remembered_ids: Vec::with_capacity(n_obstacles),
            spare: Vec::with_capacity(n_obstacles),
            report_times: true,
            hold_horizon: f64::INFINITY,
            reach_sector: None,
            pass_inflation: true,
            inflations: Vec::with_capacity(n_obstacles),
            tracked_factor: config.tracked_factor(),
            path_margin: 0.0,
        })
    }

    /// The area own ship must stay in (south-west and north-east corners); with the manoeuvre
    /// setting, near an edge velocities out of it are ruled out like a wrong passing side.
    pub fn set_bounds(&mut self, bounds: Option<([f64; 2], [f64; 2])>) {
        self.bounds = bounds;
    }

    /// The distance own ship's path may stray this interval from the straight line at the
    /// executed velocity (m, finite and `>= 0`), added to every cone's radius when
    /// [`ShieldConfig::path_margin`] is on (ignored otherwise).
    pub fn set_path_margin(&mut self, margin: f64) -> Result<()> {
        within(
            "path_margin",
            margin,
            0.0,
            MAX_MAGNITUDE,
            "must be finite, >= 0 and at most 1e12 m",
        )?;
        self.path_margin = if self.config.path_margin { margin } else { 0.0 };
        Ok(())
    }

    /// Forgets the stand-on hold and the encounters in progress; call at the start of an
    /// episode.
    pub fn reset(&mut self) {
        self.hold_reference = None;
        self.keep_reference = None;
        self.remembered.clear();
        self.remembered_ids.clear();
    }

    /// Whether the report's times to collision are measured (default true); without them
    /// both read infinity.
    pub fn set_report_times(&mut self, on: bool) {
        self.report_times = on;
    }

    /// Whether anything of an encounter is remembered: a manoeuvre setting's encounter (in
    /// progress or just released), a stand-on hold or a course kept. A shield that remembers
    /// nothing and sees no contact at risk would pass the command through.
    pub fn remembers_encounters(&self) -> bool {
        self.hold_reference.is_some()
            || self.keep_reference.is_some()
            || self.remembered.iter().any(Option::is_some)
    }

    /// With [`Shield::filter_identified`]: the encounters the manoeuvre setting holds, as
    /// (contact id, role), not yet released.
    pub fn identified_encounters(
        &self,
    ) -> impl Iterator<Item = (usize, crate::colreg::Encounter)> + '_ {
        self.remembered_ids
            .iter()
            .zip(&self.remembered)
            .filter_map(|(&id, m)| m.filter(|m| !m.released).map(|m| (id, m.role)))
    }

    /// [`Shield::filter`] for a contact list that changes from step to step: `ids` (one per
    /// contact, strictly ascending) say which contact is which, so that each keeps its
    /// remembered encounter while others come and go (one that leaves the list is forgotten).
    #[allow(clippy::too_many_arguments)] // filter's inputs plus the ids
    pub fn filter_identified(
        &mut self,
        ids: &[usize],
        commanded: Vec2,
        own: &OwnKinematics,
        vcs: &searoom_geometry::Vcs,
        contacts: &[ContactDisc],
        statics: &[StaticDisc],
        roles: &[Option<crate::colreg::Encounter>],
    ) -> Result<ShieldReport> {
        if ids.len() != contacts.len() {
            return invalid("ids", "must hold one id per contact");
        }
        if ids.windows(2).any(|w| w[0] >= w[1]) {
            return invalid("ids", "must be strictly ascending");
        }
        self.align_memory(ids);
        self.filter(commanded, own, vcs, contacts, statics, roles)
    }

    /// Puts the remembered encounters in the order of `ids` (ascending), by a merge of the
    /// two ascending lists; no allocation once the buffers have grown.
    fn align_memory(&mut self, ids: &[usize]) {
        self.remembered.resize(self.remembered_ids.len(), None);
        self.spare.clear();
        self.spare.extend(
            self.remembered_ids
                .iter()
                .copied()
                .zip(self.remembered.iter().copied()),
        );
        self.remembered.clear();
        self.remembered_ids.clear();
        let mut old = self.spare.iter().peekable();
        for &id in ids {
            while old.next_if(|(o, _)| *o < id).is_some() {}
            let kept = old.next_if(|(o, _)| *o == id).and_then(|(_, m)| *m);
            self.remembered.push(kept);
            self.remembered_ids.push(id);
        }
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

    /// Per contact of the last step, in input order: the confidence bound the `tracked`
    /// inflation added to its cone's radius on top of `d_safe` (m; 0 in the other modes, for
    /// exact contacts and beyond the range).
    pub fn inflations(&self) -> &[f64] {
        &self.inflations
    }
}
