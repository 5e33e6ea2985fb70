//! What a vessel is: its preset (size and manoeuvring parameters), its state, and the command
//! its autopilot takes.
//!
//! Beside it: [`dynamics`] (the plants and the autopilot), [`reach`] (what one decision interval
//! can reach: the plan and the VCS), [`sensor`] (what own ship perceives of other ships) and
//! [`track`] (the tracks it keeps of them). Uses only the shared files and the geometry crate.

pub mod dynamics;
pub mod reach;
pub mod sensor;
pub mod track;

use serde::{Deserialize, Serialize};

use searoom_geometry::KinematicLimits;

use crate::Vec2;
use crate::angle::{direction_angle, unit};
use crate::bounds::{
    MAX_ACCEL, MAX_DURATION, MAX_INTERVAL, MAX_RUDDER, MAX_SIZE, MAX_SPEED, MAX_YAW_RATE,
    MIN_SPEED_MAX, MIN_TIME_CONSTANT,
};
use crate::error::{Result, finite, invalid, non_negative, positive_within, within};

/// One knot in m/s.
pub const KNOT: f64 = 1852.0 / 3600.0;

/// A vessel's size and manoeuvring parameters.
///
/// Surge is a first-order response to a speed setpoint with acceleration limits; yaw is
/// Nomoto's first-order model `T r' + r = K delta` with a rudder limit, and the heading autopilot
/// keeps the rate of turn within `yaw_rate_max` (see [`crate::vessel::dynamics`]). The Nomoto indices
/// are taken at service speed and held constant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VesselPreset {
    /// Length overall (m, at most [`MAX_SIZE`]).
    pub length: f64,
    /// Beam (m, at most [`MAX_SIZE`]).
    pub beam: f64,
    /// Lowest commanded speed through the water (m/s).
    pub speed_min: f64,
    /// Highest speed through the water (m/s, in `[MIN_SPEED_MAX, MAX_SPEED]`).
    pub speed_max: f64,
    /// Largest surge acceleration (m/s^2, at most [`MAX_ACCEL`]).
    pub accel_max: f64,
    /// Largest surge deceleration (m/s^2, positive, at most [`MAX_ACCEL`]).
    pub decel_max: f64,
    /// Time constant of the surge response to the speed setpoint (s, in `[MIN_TIME_CONSTANT, MAX_DURATION]`).
    pub surge_time_constant: f64,
    /// Nomoto gain `K` (1/s, at most [`MAX_YAW_RATE`]): steady yaw rate per radian of rudder.
    pub nomoto_k: f64,
    /// Nomoto time constant `T` (s, in `[MIN_TIME_CONSTANT, MAX_DURATION]`).
    pub nomoto_t: f64,
    /// Rudder limit (rad, at most [`MAX_RUDDER`]).
    pub rudder_max: f64,
    /// Autopilot rate-of-turn limit (rad/s); at most `nomoto_k * rudder_max` and [`MAX_YAW_RATE`].
    pub yaw_rate_max: f64,
    /// Longest integration sub-step (s, in `[MIN_TIME_CONSTANT, MAX_INTERVAL]`, at most
    /// `nomoto_t` and `surge_time_constant`).
    pub substep: f64,
}

impl VesselPreset {
    /// A small USV: 4 m x 1.6 m, up to 5 m/s (about 10 knots), cruising near 3 m/s.
    ///
    /// Sized like the small survey and harbour-patrol USVs of the paper's port setting. Nomoto
    /// indices of the order identified for small planing and catamaran USVs (K of 0.5-2 1/s,
    /// T of 0.5-2 s); the rate-of-turn limit of 20 degrees/s gives a turning radius of about two
    /// lengths at cruise speed. Acceleration 0.5 m/s^2 and braking 0.8 m/s^2 are typical of
    /// small outboard-powered craft.
    pub fn usv() -> Self {
        Self {
            length: 4.0,
            beam: 1.6,
            speed_min: 0.0,
            speed_max: 5.0,
            accel_max: 0.5,
            decel_max: 0.8,
            surge_time_constant: 3.0,
            nomoto_k: 0.8,
            nomoto_t: 1.2,
            rudder_max: 35f64.to_radians(),
            yaw_rate_max: 20f64.to_radians(),
            substep: 0.05,
        }
    }

    /// A large merchant ship: 150 m x 25 m, service speed 15 knots, up to 17 knots (8.75 m/s).
    ///
    /// Speeds in knots are converted with [`KNOT`].
    ///
    /// Nomoto indices from the dimensionless values typical of conventional merchant hulls in the
    /// manoeuvring literature (`K' = K L / U` near 1, `T' = T U / L` near 1.5, as tabulated for
    /// cargo ships in Nomoto's and later system-identification studies): at 7.7 m/s this gives
    /// K = 0.05 1/s and T = 30 s. Full rudder (35 degrees) then turns at 1.75 degrees/s, a
    /// turning circle of about 3.3 lengths (within the IMO manoeuvring standard of 5); the
    /// autopilot's rate-of-turn limit is 1 degree/s. Speed changes of 0.02-0.03 m/s^2 reflect
    /// a laden ship of some 20,000 t.
    pub fn large_ship() -> Self {
        Self {
            length: 150.0,
            beam: 25.0,
            speed_min: 0.0,
            speed_max: 17.0 * KNOT,
            accel_max: 0.02,
            decel_max: 0.03,
            surge_time_constant: 100.0,
            nomoto_k: 0.05,
            nomoto_t: 30.0,
            rudder_max: 35f64.to_radians(),
            yaw_rate_max: 1f64.to_radians(),
            substep: 0.5,
        }
    }

    /// The preset with the given name (`"usv"`, `"large_ship"`).
    pub fn named(name: &str) -> Option<Self> {
        match name {
            "usv" => Some(Self::usv()),
            "large_ship" => Some(Self::large_ship()),
            _ => None,
        }
    }

    /// Names accepted by [`VesselPreset::named`].
    pub const NAMES: [&'static str; 2] = ["usv", "large_ship"];

    /// Collision radius: the radius of the disc circumscribing the hull's `length x beam`
    /// rectangle about its centre, `sqrt(L^2 + B^2) / 2`. It contains the hull in every
    /// orientation, so two vessels whose discs do not overlap cannot touch; searoom uses this
    /// one definition in collision checks, cones and metrics alike.
    pub fn collision_radius(&self) -> f64 {
        0.5 * self.length.hypot(self.beam)
    }

    /// Yaw rate the rudder can sustain, `K * rudder_max` (rad/s).
    pub fn rudder_yaw_rate(&self) -> f64 {
        self.nomoto_k * self.rudder_max
    }

    /// The limits in the geometry crate's terms.
    pub fn limits(&self) -> KinematicLimits {
        KinematicLimits {
            speed_min: self.speed_min,
            speed_max: self.speed_max,
            accel_max: self.accel_max,
            decel_max: self.decel_max,
            yaw_rate_max: self.yaw_rate_max,
        }
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        const SIZE: &str = "must be finite, > 0 and at most 1e5 m";
        const ACCEL: &str = "must be finite, > 0 and at most 100 m/s^2";
        const DURATION: &str = "must be in [1e-3, 1e6] s";
        let t = MIN_TIME_CONSTANT;
        positive_within("length", self.length, MAX_SIZE, SIZE)?;
        positive_within("beam", self.beam, MAX_SIZE, SIZE)?;
        within(
            "speed_max",
            self.speed_max,
            MIN_SPEED_MAX,
            MAX_SPEED,
            "must be in [0.01, 100] m/s",
        )?;
        non_negative("speed_min", self.speed_min)?;
        if self.speed_min > self.speed_max {
            return invalid("speed_min", "must not exceed speed_max");
        }
        positive_within("accel_max", self.accel_max, MAX_ACCEL, ACCEL)?;
        positive_within("decel_max", self.decel_max, MAX_ACCEL, ACCEL)?;
        within(
            "surge_time_constant",
            self.surge_time_constant,
            t,
            MAX_DURATION,
            DURATION,
        )?;
        positive_within(
            "nomoto_k",
            self.nomoto_k,
            MAX_YAW_RATE,
            "must be finite, > 0 and at most 10 1/s",
        )?;
        within("nomoto_t", self.nomoto_t, t, MAX_DURATION, DURATION)?;
        positive_within(
            "rudder_max",
            self.rudder_max,
            MAX_RUDDER,
            "must be finite, > 0 and at most pi/2 rad",
        )?;
        positive_within(
            "yaw_rate_max",
            self.yaw_rate_max,
            MAX_YAW_RATE,
            "must be finite, > 0 and at most 10 rad/s",
        )?;
        if self.yaw_rate_max > self.rudder_yaw_rate() * (1.0 + 1e-12) {
            return invalid("yaw_rate_max", "must not exceed nomoto_k * rudder_max");
        }
        within(
            "substep",
            self.substep,
            t,
            MAX_INTERVAL,
            "must be in [1e-3, 3600] s",
        )?;
        // RK4 on the first-order lags is stable for sub-steps up to the time constants.
        if self.substep > self.nomoto_t.min(self.surge_time_constant) {
            return invalid(
                "substep",
                "must not exceed nomoto_t and surge_time_constant (a stable integration)",
            );
        }
        Ok(())
    }
}

/// A vessel's state: position (m, ENU), heading (rad, ENU), surge speed through the water
/// (m/s) and yaw rate (rad/s, counter-clockwise positive). Sway is not modelled: the hull moves
/// along its heading through the water, and the drift of current and wind is added over ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VesselState {
    /// Position (m, east/north).
    pub position: Vec2,
    /// Heading (rad, counter-clockwise from east).
    pub heading: f64,
    /// Surge speed through the water (m/s, >= 0).
    pub speed: f64,
    /// Yaw rate (rad/s, counter-clockwise positive).
    pub yaw_rate: f64,
}

impl VesselState {
    /// A state at rest in yaw.
    pub fn new(position: Vec2, heading: f64, speed: f64) -> Self {
        Self {
            position,
            heading,
            speed,
            yaw_rate: 0.0,
        }
    }

    /// Checks the state against a preset: finite, speed `>= 0`, yaw rate within the autopilot's
    /// rate-of-turn limit.
    pub fn validate(&self, preset: &VesselPreset) -> Result<()> {
        finite("position.x", self.position.x)?;
        finite("position.y", self.position.y)?;
        finite("heading", self.heading)?;
        non_negative("speed", self.speed)?;
        finite("yaw_rate", self.yaw_rate)?;
        if self.yaw_rate.abs() > preset.yaw_rate_max {
            return invalid("yaw_rate", "must be within the preset's yaw_rate_max");
        }
        Ok(())
    }

    /// Velocity through the water (m/s).
    pub fn velocity_through_water(&self) -> Vec2 {
        unit(self.heading) * self.speed
    }

    /// Velocity over ground given the drift (current plus leeway) acting on the vessel.
    pub fn velocity_over_ground(&self, drift: Vec2) -> Vec2 {
        self.velocity_through_water() + drift
    }
}

/// What the autopilot is asked for at the end of the decision interval: a speed through the
/// water and a heading. This is what the action and the shield speak in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Desired speed through the water (m/s).
    pub speed: f64,
    /// Desired heading (rad, ENU).
    pub heading: f64,
}

/// Speeds through the water up to this (m/s) are at rest: they have no heading.
pub const REST_SPEED: f64 = 1e-12;

impl Command {
    /// The command that yields `velocity` over ground under `drift`. A velocity through the
    /// water at rest ([`REST_SPEED`]) has no heading; `fallback_heading` is used then.
    pub fn from_velocity_over_ground(velocity: Vec2, drift: Vec2, fallback_heading: f64) -> Self {
        let w = velocity - drift;
        let speed = w.norm();
        let heading = if speed > REST_SPEED {
            direction_angle(w)
        } else {
            fallback_heading
        };
        Self { speed, heading }
    }

    /// Keep the present speed and heading.
    pub fn hold(state: &VesselState) -> Self {
        Self {
            speed: state.speed,
            heading: state.heading,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_in_their_classes() {
        let usv = VesselPreset::usv();
        usv.validate().unwrap();
        assert!(usv.length < 10.0 && usv.speed_max >= 2.0 && usv.speed_max <= 5.0);
        let ship = VesselPreset::large_ship();
        ship.validate().unwrap();
        let knot = KNOT;
        assert!(ship.length >= 100.0);
        assert!(ship.speed_max >= 10.0 * knot && ship.speed_max <= 17.0 * knot + 1e-9);
        for name in VesselPreset::NAMES {
            assert!(VesselPreset::named(name).is_some());
        }
        assert!(VesselPreset::named("dinghy").is_none());
    }

    #[test]
    fn collision_radius_circumscribes_the_hull() {
        let p = VesselPreset {
            length: 8.0,
            beam: 6.0,
            ..VesselPreset::usv()
        };
        assert!((p.collision_radius() - 5.0).abs() < 1e-12);
        let r = VesselPreset::large_ship().collision_radius();
        assert!(r > 75.0 && r < 76.1);
    }

    #[test]
    fn validation_names_the_field() {
        let mut p = VesselPreset::usv();
        p.beam = -1.0;
        assert!(matches!(
            p.validate(),
            Err(crate::SimError::Invalid { field: "beam", .. })
        ));
        let mut p = VesselPreset::usv();
        p.yaw_rate_max = 2.0 * p.rudder_yaw_rate();
        assert!(matches!(
            p.validate(),
            Err(crate::SimError::Invalid {
                field: "yaw_rate_max",
                ..
            })
        ));
        let mut p = VesselPreset::usv();
        p.substep = f64::NAN;
        assert!(p.validate().is_err());
    }

    #[test]
    fn preset_serde_round_trips_and_rejects_unknown_fields() {
        let p = VesselPreset::large_ship();
        let s = serde_json::to_string(&p).unwrap();
        let q: VesselPreset = serde_json::from_str(&s).unwrap();
        assert_eq!(p, q);
        let bad = s.replacen('{', "{\"draught\":9.0,", 1);
        assert!(serde_json::from_str::<VesselPreset>(&bad).is_err());
    }

    #[test]
    fn command_from_velocity_inverts_the_drift() {
        let drift = Vec2::new(0.3, -0.2);
        let s = VesselState::new(Vec2::zeros(), 1.0, 2.0);
        let c = Command::from_velocity_over_ground(s.velocity_over_ground(drift), drift, 0.0);
        assert!((c.speed - 2.0).abs() < 1e-12 && (c.heading - 1.0).abs() < 1e-12);
        let c = Command::from_velocity_over_ground(drift, drift, 0.7);
        assert_eq!((c.speed, c.heading), (0.0, 0.7));
    }
}
