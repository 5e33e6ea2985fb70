//! Closed-form checks against hand-worked values (the reference notes' table and examples).

use std::f64::consts::{FRAC_PI_2, FRAC_PI_6, PI};

use searoom_geometry::{
    AdaptiveRadius, Cone, ConeKind, GeometryError, Hivo, KinematicLimits, SelectionScratch, Vcs,
    Vec2, VelocityObstacle, collision_distance, cpa, d_safe, d_safe_unchecked, min_distance,
    safe_velocity, time_to_collision,
};

mod cones;
mod errors;
mod safety;
mod selection;
mod ttc_cpa;
mod vcs;

fn v(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn limits() -> KinematicLimits {
    KinematicLimits {
        speed_min: 1.0,
        speed_max: 8.0,
        accel_max: 0.5,
        decel_max: 1.0,
        yaw_rate_max: 0.1,
    }
}
