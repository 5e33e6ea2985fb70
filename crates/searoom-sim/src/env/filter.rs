//! The velocity-filter seam: what a filter (the shield, or none) is given each step and what
//! it reports.

use searoom_geometry::{Vcs, VelocityObstacle};

use crate::Vec2;
use crate::colreg::Encounter;
use crate::error::SimError;
use crate::shield::{OwnKinematics, Shield};
use crate::world::World;

/// The filter sees contacts and static discs in the shield's own types.
pub use crate::shield::{ContactDisc, StaticDisc};

/// What a velocity filter is given each step (everything over ground).
#[derive(Debug, Clone, Copy)]
pub struct FilterInput<'a> {
    /// The velocity the action commands (inside `vcs`).
    pub commanded: Vec2,
    /// Own position (m).
    pub position: Vec2,
    /// Own present velocity over ground (m/s).
    pub velocity: Vec2,
    /// Own collision radius (m).
    pub radius: f64,
    /// Own VCS for the coming interval, over ground.
    pub vcs: &'a Vcs,
    /// Every sensed contact.
    pub contacts: &'a [ContactDisc],
    /// Own ship's held encounter role per contact.
    pub roles: &'a [Option<Encounter>],
    /// Static shield discs within the sensing range.
    pub statics: &'a [StaticDisc],
    /// The world, for anything else a filter needs.
    pub world: &'a World,
}

/// What a velocity filter did in one step: the shield's report (the unshielded filter fills
/// it too, so shielded and unshielded runs report on one scale).
pub use crate::shield::ShieldReport as FilterReport;

/// Turns the commanded velocity into the executed one: the shield's place in the step.
pub trait VelocityFilter {
    /// Called by [`Env::reset`](super::Env::reset) before the first step of an episode.
    fn reset(&mut self) {}

    /// Filters one step's command. Must not allocate once warmed up.
    fn filter(&mut self, input: &FilterInput<'_>) -> Result<FilterReport, SimError>;
}

/// Minimum TTC of `u` against the plain, untruncated VO of every contact and static disc.
pub fn min_ttc_unshielded(u: Vec2, input: &FilterInput<'_>) -> Result<f64, SimError> {
    let mut t = f64::INFINITY;
    for c in input.contacts {
        let vo = VelocityObstacle::vo(
            c.position - input.position,
            c.velocity,
            input.radius + c.radius,
            f64::INFINITY,
        )?;
        t = t.min(vo.time_to_collision(u));
    }
    for s in input.statics {
        let vo = VelocityObstacle::vo(
            s.center - input.position,
            Vec2::zeros(),
            input.radius + s.radius,
            f64::INFINITY,
        )?;
        t = t.min(vo.time_to_collision(u));
    }
    Ok(t)
}

/// No shield: the command is executed as it is; the TTCs are still reported.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Unshielded;

impl VelocityFilter for Unshielded {
    fn filter(&mut self, input: &FilterInput<'_>) -> Result<FilterReport, SimError> {
        let ttc = min_ttc_unshielded(input.commanded, input)?;
        Ok(FilterReport {
            intervened: false,
            commanded: input.commanded,
            executed: input.commanded,
            correction: 0.0,
            infeasible: false,
            rules_relaxed: false,
            stand_on_held: false,
            min_ttc_before: ttc,
            min_ttc_after: ttc,
            cones: 0,
            rules: 0,
            max_inflation: 0.0,
            rest_heading: None,
        })
    }
}

/// The VO safety shield in the environment's step (mode `off` passes the command through).
impl VelocityFilter for Shield {
    fn reset(&mut self) {
        Shield::reset(self);
    }

    fn filter(&mut self, input: &FilterInput<'_>) -> Result<FilterReport, SimError> {
        self.set_bounds(input.world.bounds().map(|b| (b.min, b.max)));
        if self.config().path_margin {
            let margin = input.world.own_reach()?.path_deviation_bound();
            self.set_path_margin(margin)?;
        }
        let own = OwnKinematics {
            position: input.position,
            velocity_over_ground: input.velocity,
            radius: input.radius,
        };
        Shield::filter(
            self,
            input.commanded,
            &own,
            input.vcs,
            input.contacts,
            input.statics,
            input.roles,
        )
    }
}
