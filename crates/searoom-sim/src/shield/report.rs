//! What a shield step reports, with the hull-based times to collision the report compares on.

use searoom_geometry::{REL_SPEED_SQ_EPS, ttc_unchecked};

use super::{ContactDisc, OwnKinematics, Shield, StaticDisc};
use crate::Vec2;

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
    /// The largest confidence bound the `tracked` inflation added to a cone this step (m; 0
    /// in the other modes and for exact contacts; per contact in [`Shield::inflations`]).
    pub max_inflation: f64,
    /// With an infeasible step whose executed velocity is at rest through the water: the
    /// heading (rad, ENU) to turn to in place, the direction in which the VCS's top speed
    /// has the largest minimum TTC against every cone ([`Shield::escape_heading`]); `None`
    /// otherwise (a velocity at rest has no heading, and the present one is kept).
    pub rest_heading: Option<f64>,
}

/// Time until the hull discs penetrate, for reports: `0` when they already overlap, `inf` for a
/// missing or grazing relative motion (closest approach within the selection's tolerance of
/// `1e-9 (1 + |p|)` of `r`: a velocity the selection put on a leg only touches).
pub(super) fn hull_ttc(p: Vec2, w: Vec2, r: f64) -> f64 {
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

impl Shield {
    pub(super) fn hull_min_ttc(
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
