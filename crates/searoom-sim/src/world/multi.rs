//! What a multi-agent world adds to a world ([`crate::multi`] drives it): the learning ships
//! other than own ship advance by commands set from outside, an agent can leave, and a world
//! seen from one agent's point of view follows the states of the world that steps the truth.
//!
//! An agent that has left (at its goal, or after a collision that ends its episode) stops
//! where it is and disappears: it no longer moves, is no longer sensed, takes part in no
//! collision, near miss or encounter, and the traffic no longer sees it. Its pair report keeps
//! its index with an infinite range.

use super::World;
use crate::Vec2;
use crate::traffic::ShipView;
use crate::vessel::Command;

/// Where the traffic's view puts a ship that has left: beyond every query range (a finite
/// point, so that no arithmetic on it turns into NaN).
const PARKED: f64 = 1e15;

/// Moves a departed ship's view out of every neighbour query.
pub(super) fn park(view: &mut ShipView) {
    view.state.position = Vec2::new(PARKED, PARKED);
    view.velocity = Vec2::zeros();
}

impl World {
    /// Advances one interval with learning ship `i` following `commands[i]` (own ship first;
    /// `commands.len()` is [`World::n_agents`]). The commands of departed agents are ignored.
    pub fn step_agents(&mut self, commands: &[Command]) {
        debug_assert_eq!(commands.len(), self.n_agents);
        for (cache, command) in self.step_cache[1..self.n_agents]
            .iter_mut()
            .zip(&commands[1..])
        {
            cache.command = *command;
        }
        self.step(commands[0]);
    }

    /// The command that makes learning ship `agent` reach `velocity` over ground in the
    /// coming interval, turning at rest to `rest_heading` when given (as
    /// [`World::step_velocity_turning`] makes it for own ship).
    pub fn agent_command(
        &self,
        agent: usize,
        velocity: Vec2,
        rest_heading: Option<f64>,
    ) -> Command {
        Command::from_velocity_over_ground(
            velocity,
            self.disturbance.drift(),
            rest_heading.unwrap_or(self.ships[agent].state.heading),
        )
    }

    /// Whether learning ship `agent` ends its episode in the present state: at its goal, out
    /// of bounds, or (when `collisions_end`) overlapping a ship that is there or an obstacle.
    /// The same tests, on the same numbers, as the events of the world seen from that agent.
    pub fn agent_ends(
        &mut self,
        agent: usize,
        goal: Vec2,
        goal_radius: f64,
        collisions_end: bool,
    ) -> bool {
        let me = &self.ships[agent];
        let p = me.state.position;
        if (p - goal).norm() <= goal_radius || self.bounds.is_some_and(|b| !b.contains(p)) {
            return true;
        }
        if !collisions_end {
            return false;
        }
        let hit_ship = self.ships.iter().enumerate().any(|(m, other)| {
            m != agent
                && !self.absent[m]
                && (other.state.position - p).norm() < me.radius + other.radius
        });
        if hit_ship {
            return true;
        }
        if self.obstacles.is_empty() {
            return false;
        }
        self.obstacles.gaps_below(p, me.radius, &mut self.gaps);
        self.gaps.iter().any(|&(_, gap)| gap < me.radius)
    }

    /// Marks ship `ship` as gone (see the module docs); takes effect in the traffic's next
    /// decisions and in the next events.
    pub fn remove_ship(&mut self, ship: usize) {
        self.absent[ship] = true;
        self.ships[ship].velocity = Vec2::zeros();
        if let Some(view) = self.views.get_mut(ship) {
            park(view);
        }
    }

    /// Takes the next state from `truth`, the world that stepped it: ship `j` here is ship
    /// `order[j]` there, present unless it was absent there before the step or is in
    /// `leaving` (the agents whose episodes ended in that step, as indices there). Then the
    /// disturbances, the clock, the events, the encounter roles and the sensor advance as
    /// [`World::step`] advances them. Both worlds must come from one scenario and seed.
    pub fn follow(&mut self, truth: &World, order: &[usize], leaving: &[bool]) {
        for (j, &m) in order.iter().enumerate() {
            self.ships[j].state = truth.ships[m].state;
            self.absent[j] = truth.absent[m] || leaving.get(m).copied().unwrap_or(false);
        }
        let dt = self.dt;
        self.disturbance.advance(dt);
        self.step += 1;
        self.refresh();
        self.evaluate(dt);
    }
}
