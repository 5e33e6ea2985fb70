//! Velocity-obstacle geometry for searoom: pure functions and small value types, no I/O.
//!
//! Every checked call rejects an input beyond [`MAX_MAGNITUDE`] (1e12 m, m/s or s) with
//! [`GeometryError::TooLarge`]; within it every closed form is finite without rescaling.
//!
//! Frame: x east, y north, angles counter-clockwise from east (ENU). Relative quantities follow
//! one convention: `p = p_O - p_R` (obstacle relative to own ship), `v = v_R - v_O` (own ship
//! relative to the obstacle), `r = r_R + r_O`.
//!
//! | paper | here |
//! |---|---|
//! | RCC, legs `l_MO`, `l_NO` | [`Cone::rcc`], [`Cone::left_leg`], [`Cone::right_leg`] |
//! | eq. 1, VO = ACC | [`Cone::vo`], [`VelocityObstacle::Vo`] |
//! | eq. 2, IVO | [`Cone::ivo`], [`VelocityObstacle::Ivo`] |
//! | eq. 3, HIVO | [`Hivo`], [`VelocityObstacle::Hivo`] |
//! | eq. 4, `d_safe` | [`d_safe`] |
//! | eq. 5, `d_c` | [`collision_distance`] |
//! | eqs. 6-7, adaptive radius | [`AdaptiveRadius`] |
//! | eq. 8, time to collision | [`time_to_collision`] |
//! | VCS | [`Vcs`] |
//! | safe velocity in the VCS | [`safe_velocity`] |
//! | COLREG passing side (Kuwata's V2) | [`Wedge`], [`safe_velocity_with_rules`] |
//! | outlines of static obstacles | [`segment_distance`], [`polygon_signed_distance`] |

mod cone;
mod disc;
mod distance;
mod error;
mod primitive;
mod rule;
mod safety;
mod select;
mod trig;
mod vcs;

/// A vector in the plane (m or m/s, east/north).
pub type Vec2 = nalgebra::Vector2<f64>;

pub use cone::{Cone, ConeKind, Hivo, VelocityObstacle};
pub use disc::{
    Cpa, Disc, REL_SPEED_SQ_EPS, cpa, cpa_unchecked, min_distance, min_distance_within, relative,
    time_to_collision, ttc_unchecked,
};
pub use distance::{polygon_signed_distance, segment_distance};
pub use error::{GeometryError, MAX_MAGNITUDE, Result, bounded, bounded_vec};
pub use rule::Wedge;
pub use safety::{AdaptiveRadius, collision_distance, d_safe, d_safe_unchecked, decay};
pub use select::{
    FALLBACK_GRID, SafeVelocity, SelectionScratch, min_time_to_collision, safe_velocity,
    safe_velocity_with_rules, safe_velocity_with_rules_untimed,
};
pub use trig::sin_cos_small;
pub use vcs::{KinematicLimits, Vcs};
