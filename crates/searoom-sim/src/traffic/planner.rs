//! The `colreg` behaviour's decision: the route velocity through a shield in the COLREG
//! manoeuvre setting, the same planner as own ship's `vo` policy (the goal command through the
//! `colreg` preset: HIVO-family cones, passing-side rules and the manoeuvre setting), with the
//! target's own cone kind, its neighbours for contacts and its own reachable set.
//!
//! Cost: a target whose neighbours are all clear of risk, whose route runs into no static
//! disc within [`super::TrafficConfig::static_horizon`] and whose shield remembers no encounter
//! would have its route velocity passed through unchanged, so it is given it without building
//! a cone; only targets in an encounter run the selection.

use searoom_geometry::{ConeKind, Vcs, cpa_unchecked, d_safe_unchecked, ttc_unchecked};

use super::ShipView;
use crate::Vec2;
use crate::angle::{unit, wrap_pi};
use crate::colreg::audit::AuditConfig;
use crate::sea::obstacles::ObstacleDisc;
use crate::shield::{
    ContactDisc, ManoeuvreConfig, OwnKinematics, Rule17Config, Shield, ShieldConfig, ShieldMode,
    StaticDisc,
};
use crate::vessel::reach::ReachableSet;
use crate::vessel::track::TrackCovariance;
use crate::vessel::{Command, VesselPreset};

/// The shield a `colreg` target plans with: cone kind `cone`, horizon `horizon` (s), the
/// Rule 17 point at `stand_on_tcpa` at the latest, decisions every `dt` (s), the manoeuvre
/// setting on with its defaults; everything else is the shield's default.
pub fn planner_config(cone: ConeKind, horizon: f64, stand_on_tcpa: f64, dt: f64) -> ShieldConfig {
    ShieldConfig {
        mode: match cone {
            ConeKind::Vo => ShieldMode::Vo,
            ConeKind::Ivo => ShieldMode::Ivo,
            ConeKind::Hivo => ShieldMode::Hivo,
        },
        horizon,
        action_period: dt,
        colreg: true,
        rule17: Rule17Config {
            tcpa: stand_on_tcpa,
            ..Rule17Config::default()
        },
        colreg_manoeuvre: Some(ManoeuvreConfig::default()),
        ..ShieldConfig::default()
    }
}

/// Most neighbours a planner takes as contacts (the nearest), so that its cost and buffers are
/// bounded however dense the traffic.
pub const MAX_PLANNED_CONTACTS: usize = 8;

/// Most static discs a planner takes (the nearest).
pub const MAX_PLANNED_STATICS: usize = 16;

/// A target's planner: its shield (with the encounters it remembers).
#[derive(Debug, Clone)]
pub struct Planner {
    shield: Shield,
    preset: VesselPreset,
}

/// Buffers the planners share (one decision at a time).
#[derive(Debug, Clone, Default)]
pub struct PlannerScratch {
    contacts: Vec<ContactDisc>,
    ids: Vec<usize>,
    statics: Vec<StaticDisc>,
}

impl PlannerScratch {
    /// Buffers for up to `n_ships` contacts and `n_discs` static discs.
    pub fn with_capacity(n_ships: usize, n_discs: usize) -> Self {
        Self {
            contacts: Vec::with_capacity(n_ships),
            ids: Vec::with_capacity(n_ships),
            statics: Vec::with_capacity(n_discs),
        }
    }
}

/// One decision's inputs besides the planner.
pub struct Situation<'a> {
    /// The deciding ship's index in `ships`.
    pub me: usize,
    /// Every ship, own ship first.
    pub ships: &'a [ShipView],
    /// Ship indices within the awareness range, ascending, without `me`; at most
    /// [`MAX_PLANNED_CONTACTS`].
    pub candidates: &'a [usize],
    /// Static discs near the ship; at most [`MAX_PLANNED_STATICS`].
    pub statics: &'a [ObstacleDisc],
    /// The route's heading and speed through the water.
    pub reference: Command,
    /// Drift acting on the ship (m/s).
    pub drift: Vec2,
    /// Decision interval (s).
    pub dt: f64,
    /// Static discs count when the route velocity meets them within this (s).
    pub static_horizon: f64,
}

impl Planner {
    /// A planner with settings `config`; an error names the setting that is out of range.
    pub fn new(config: ShieldConfig, preset: VesselPreset) -> crate::Result<Self> {
        let mut shield = Shield::with_capacity(config, MAX_PLANNED_CONTACTS + MAX_PLANNED_STATICS)?;
        shield.set_report_times(false);
        Ok(Self { shield, preset })
    }

    /// The encounters the planner holds: (ship index, role), not yet released.
    pub fn encounters(&self) -> impl Iterator<Item = (usize, crate::colreg::Encounter)> + '_ {
        self.shield.identified_encounters()
    }

    /// The command for the coming interval.
    pub fn decide(&mut self, s: &Situation<'_>, scratch: &mut PlannerScratch) -> Command {
        let my = s.ships[s.me];
        let pos = my.state.position;
        let v_ref = unit(s.reference.heading) * s.reference.speed + s.drift;
        let cfg = *self.shield.config();
        let m = cfg.colreg_manoeuvre.unwrap_or_default();
        let audit = AuditConfig {
            pass_lengths: m.pass_lengths,
            pass_time: m.pass_time,
            ..AuditConfig::default()
        };
        // Would any neighbour engage the setting or reach into a cone, at the present velocity
        // or at the route's?
        let engages = |v: Vec2, c: &ShipView| {
            let p = c.state.position - pos;
            let d_pass = m.passing_distance(my.radius, c.radius, v, c.velocity);
            let horizon = audit
                .horizon(d_pass, v.norm().max(c.velocity.norm()))
                .max(cfg.horizon);
            let w = v - c.velocity;
            let reach = (m.pass_margin * d_pass).max(d_safe_unchecked(
                my.radius + c.radius,
                w.norm(),
                cfg.action_period,
                cfg.obstacle_accel_max,
            ));
            let cpa = cpa_unchecked(p, w);
            cpa.dcpa <= reach && cpa.tcpa <= horizon && (cpa.tcpa > 0.0 || p.norm() <= reach)
        };
        let quiet = !self.shield.remembers_encounters()
            && s.candidates.iter().all(|&j| {
                let c = &s.ships[j];
                !engages(my.velocity, c) && !engages(v_ref, c)
            })
            && s.statics.iter().all(|d| {
                let p = d.disc.center - pos;
                ttc_unchecked(p, v_ref, my.radius + d.disc.radius) > s.static_horizon
            });
        if quiet {
            return s.reference;
        }

        let PlannerScratch {
            contacts,
            ids,
            statics,
        } = scratch;
        contacts.clear();
        ids.clear();
        for &j in s.candidates {
            let c = &s.ships[j];
            contacts.push(ContactDisc {
                position: c.state.position,
                velocity: c.velocity,
                radius: c.radius,
                // Targets see each other as they truly are.
                covariance: TrackCovariance::EXACT,
            });
            ids.push(j);
        }
        statics.clear();
        statics.extend(s.statics.iter().map(|d| StaticDisc {
            center: d.disc.center,
            radius: d.disc.radius,
        }));
        let Ok(reach) = ReachableSet::new(&self.preset, &my.state, s.dt) else {
            return s.reference;
        };
        let Ok(vcs) = reach.vcs(s.drift) else {
            return s.reference;
        };
        let commanded = nearest_in(&vcs, &reach, s.reference, s.drift);
        let own = OwnKinematics {
            position: pos,
            velocity_over_ground: my.velocity,
            radius: my.radius,
        };
        match self
            .shield
            .filter_identified(ids, commanded, &own, &vcs, contacts, statics, &[])
        {
            // Not intervened: the route command itself, so that the autopilot eases into it
            // rather than chase the edge of one interval's reach.
            Ok(r) if !r.intervened => s.reference,
            Ok(r) => Command::from_velocity_over_ground(r.executed, s.drift, s.reference.heading),
            Err(_) => s.reference,
        }
    }
}

/// The route command as a velocity over ground inside the VCS: its heading and speed each
/// brought into what one interval reaches.
fn nearest_in(vcs: &Vcs, reach: &ReachableSet, reference: Command, drift: Vec2) -> Vec2 {
    let (lo, hi) = reach.speed_range();
    let speed = reference.speed.clamp(lo, hi);
    let half = vcs.half_width();
    let off = wrap_pi(reference.heading - vcs.heading());
    let heading = vcs.heading() + off.clamp(-half, half);
    drift + unit(heading) * speed
}
