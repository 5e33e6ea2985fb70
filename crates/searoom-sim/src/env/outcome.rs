//! What one step reports: its events in brief, the reward terms, the cost and the filter's
//! report.

use super::FilterReport;
use crate::env::reward::{RewardTerms, RuleViolations};
use crate::world::{PairReport, World};

/// The events of a step, summarised.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventSummary {
    /// Own ship collided with anything.
    pub collision: bool,
    /// Bodies own ship overlaps.
    pub collisions: usize,
    /// Own ship came within `d_safe` of something without colliding.
    pub near_miss: bool,
    /// Bodies it came that close to.
    pub near_misses: usize,
    /// The goal is reached.
    pub goal_reached: bool,
    /// Own ship is outside the bounds.
    pub out_of_bounds: bool,
    /// The time limit is reached.
    pub time_limit: bool,
    /// Distance to the goal (m).
    pub goal_distance: f64,
    /// Intervals done.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Smallest surface gap to any target ship at the end of the step: centre distance minus
    /// both collision radii (m; negative on overlap, +inf without targets).
    pub min_clearance: f64,
    /// Smallest DCPA over the targets still approaching (tcpa > 0; m, +inf when none).
    pub min_dcpa: f64,
}

pub(super) fn min_clearance(world: &World) -> f64 {
    let own = world.own();
    // The pairs' ranges are the centre distances of this state, one per target in order.
    world
        .targets()
        .iter()
        .zip(world.events().pairs())
        .map(|(t, p)| p.range - t.radius - own.radius)
        .fold(f64::INFINITY, f64::min)
}

pub(super) fn min_dcpa(pairs: &[PairReport]) -> f64 {
    pairs
        .iter()
        .filter(|p| p.tcpa > 0.0)
        .map(|p| p.dcpa)
        .fold(f64::INFINITY, f64::min)
}

/// The result of one step (no heap data: returned by value).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// `sum(terms)`.
    pub reward: f64,
    /// The episode ended on its own terms.
    pub terminated: bool,
    /// The time limit cut the episode (and it did not terminate).
    pub truncated: bool,
    /// 1 on a collision, a near miss or a rule violation, else 0.
    pub cost: f64,
    /// Weighted reward terms (they sum to `reward`).
    pub terms: RewardTerms,
    /// Unweighted reward terms.
    pub raw_terms: RewardTerms,
    /// Rules broken this step.
    pub violations: RuleViolations,
    /// The filter's report.
    pub filter: FilterReport,
    /// The step's events.
    pub events: EventSummary,
}
