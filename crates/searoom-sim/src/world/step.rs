//! Advancing the world one decision interval (see the order in the module docs of `world`).

use super::{StepEvents, World};
use crate::Vec2;
use crate::angle::{unit, wrap_pi};
use crate::sea::spatial::LINEAR_MAX;
use crate::traffic::{Context, ShipView};
use crate::vessel::dynamics::execute_from;
use crate::vessel::reach::ReachableSet;
use crate::vessel::{Command, VesselPreset, VesselState};

/// Per ship: its heading and speed at the last refresh with what they give (reused while it
/// holds them: most targets, most steps), whether it is anchored and its command.
#[derive(Debug, Clone, Copy)]
pub(super) struct ShipStepCache {
    pub(super) heading: f64,
    pub(super) speed: f64,
    /// `unit(heading)`.
    pub(super) unit: Vec2,
    /// `unit(heading) * speed`.
    pub(super) velocity: Vec2,
    /// A target that stays where it is.
    pub(super) anchored: bool,
    /// A target's command for the coming interval (a fixed one is set once, at the start).
    pub(super) command: Command,
}

impl ShipStepCache {
    pub(super) const UNSET: Self = Self {
        heading: f64::NAN,
        speed: f64::NAN,
        unit: Vec2::new(f64::NAN, f64::NAN),
        velocity: Vec2::new(f64::NAN, f64::NAN),
        anchored: false,
        command: Command {
            speed: 0.0,
            heading: 0.0,
        },
    };

    fn update(&mut self, s: &VesselState) {
        if self.heading != s.heading {
            self.heading = s.heading;
            self.unit = unit(s.heading);
            self.speed = f64::NAN;
        }
        if self.speed != s.speed {
            self.speed = s.speed;
            // As `VesselState::velocity_through_water`.
            self.velocity = self.unit * s.speed;
        }
    }
}

/// Rounding-level agreement that counts as "already there" for [`advance_ship`].
const STEADY_TOL: f64 = 1e-12;

/// [`crate::advance`] (with `reach`, the ship's reachable set for `dt`, when known), with a
/// steady ship asked to hold (yaw rate, speed and heading already those of the command, to
/// rounding) moved along the straight line the dynamics integrate, in closed form: the result
/// agrees with `advance` to rounding and costs no integration. `cache` holds the ship's
/// [`VesselState::velocity_through_water`] and heading unit vector, kept from the last refresh.
fn advance_ship(
    preset: &VesselPreset,
    state: &VesselState,
    cache: &ShipStepCache,
    command: &Command,
    dt: f64,
    drift: Vec2,
    reach: Option<&ReachableSet>,
) -> VesselState {
    let steady = state.yaw_rate.abs() <= STEADY_TOL
        && (command.speed - state.speed).abs() <= STEADY_TOL * (1.0 + state.speed)
        && {
            let dh = command.heading - state.heading;
            dh.abs() <= STEADY_TOL || wrap_pi(dh).abs() <= STEADY_TOL
        }
        && state.speed >= preset.speed_min
        && state.speed <= preset.speed_max;
    if steady {
        let mut next = *state;
        next.position += (cache.velocity + drift) * dt;
        return next;
    }
    let reach = match reach {
        Some(r) => *r,
        None => match ReachableSet::new(preset, state, dt) {
            Ok(r) => r,
            Err(_) => return *state,
        },
    };
    // The kept unit is unit(heading) of this very state (refresh follows every change).
    let unit = (cache.heading == state.heading).then_some(cache.unit);
    execute_from(preset, state, unit, &reach.plan(command), drift)
}

impl World {
    pub(super) fn target_drift(&self) -> Vec2 {
        if self.config.targets_drift {
            self.disturbance.current()
        } else {
            Vec2::zeros()
        }
    }

    /// Velocities over ground for the coming interval, the views (for the targets that
    /// decide) and the index. A world whose traffic never decides builds no views, and one
    /// with few ships no positions (its index scans every ship): both would be written every
    /// step and read by nothing.
    pub(super) fn refresh(&mut self) {
        let own_drift = self.disturbance.drift();
        let target_drift = self.target_drift();
        let n_agents = self.n_agents;
        for (i, (ship, cache)) in self.ships.iter_mut().zip(&mut self.step_cache).enumerate() {
            cache.update(&ship.state);
            ship.velocity = if self.absent[i] {
                Vec2::zeros()
            } else if i < n_agents {
                cache.velocity + own_drift
            } else if cache.anchored {
                Vec2::zeros()
            } else {
                cache.velocity + target_drift
            };
        }
        self.views.clear();
        if !self.deciding.is_empty() {
            self.views.extend(self.ships.iter().map(|ship| ShipView {
                state: ship.state,
                velocity: ship.velocity,
                radius: ship.radius,
            }));
            for (view, &absent) in self.views.iter_mut().zip(&self.absent) {
                if absent {
                    super::multi::park(view);
                }
            }
        }
        self.positions.clear();
        if self.ships.len() > LINEAR_MAX {
            self.positions
                .extend(self.ships.iter().map(|s| s.state.position));
            self.grid.rebuild(&self.positions);
        } else {
            self.grid.rebuild_linear(self.ships.len());
        }
        self.own_reach = None;
    }

    /// Advances one decision interval with own ship following `command` (speed through the
    /// water and heading, clamped by the autopilot to what is reachable).
    pub fn step(&mut self, command: Command) -> &StepEvents {
        let own_drift = self.disturbance.drift();
        let target_drift = self.target_drift();
        let cx = Context {
            colreg: &self.colreg,
            traffic: &self.config.traffic,
            dt: self.dt,
        };
        let k = self.n_agents;
        for &t in &self.deciding {
            self.step_cache[t + k].command = self.traffic.decide(
                t,
                t + k,
                &self.views,
                &self.grid,
                &self.obstacles,
                target_drift,
                &cx,
            );
        }
        let dt = self.dt;
        let own = &mut self.ships[0];
        if !self.absent[0] {
            own.state = advance_ship(
                &own.preset,
                &own.state,
                &self.step_cache[0],
                &command,
                dt,
                own_drift,
                self.own_reach.as_ref(),
            );
        }
        let ships = self.ships[1..].iter_mut().zip(&self.step_cache[1..]);
        for (i, (ship, cache)) in ships.enumerate() {
            if cache.anchored || self.absent[i + 1] {
                continue;
            }
            // The other agents drift as own ship does, with their commands set beforehand.
            let drift = if i + 1 < k { own_drift } else { target_drift };
            ship.state = advance_ship(
                &ship.preset,
                &ship.state,
                cache,
                &cache.command,
                dt,
                drift,
                None,
            );
        }
        self.disturbance.advance(dt);
        self.step += 1;
        self.refresh();
        self.evaluate(dt);
        &self.events
    }

    /// [`World::step`] with own ship asked for a velocity over ground (m/s): the command that
    /// yields it under the present drift (a zero velocity through the water keeps the heading).
    pub fn step_velocity(&mut self, velocity: Vec2) -> &StepEvents {
        self.step_velocity_turning(velocity, None)
    }

    /// [`World::step_velocity`], turning to `rest_heading` (rad) when the velocity is at rest
    /// through the water ([`crate::ShieldReport::rest_heading`]); `None` keeps the heading.
    pub fn step_velocity_turning(
        &mut self,
        velocity: Vec2,
        rest_heading: Option<f64>,
    ) -> &StepEvents {
        let command = Command::from_velocity_over_ground(
            velocity,
            self.disturbance.drift(),
            rest_heading.unwrap_or(self.ships[0].state.heading),
        );
        self.step(command)
    }
}
