//! The physical ranges configuration fields are checked against. Each is far beyond any vessel,
//! sea or sensor, and small enough that every derived quantity of an episode (positions after
//! the longest episode, squared ranges, margins of eq. 4, reward terms) stays finite and well
//! within the geometry crate's [`searoom_geometry::MAX_MAGNITUDE`]. The error message of a
//! field out of its range states the range.

/// Speeds (m/s): ship speeds and speed limits, behaviour speeds, currents and their variation,
/// velocity noise, speed tolerances. 100 m/s is about 190 knots.
pub const MAX_SPEED: f64 = 100.0;

/// Smallest `speed_max` of a preset (m/s): speed-normalised observations and rewards divide by it.
pub const MIN_SPEED_MAX: f64 = 0.01;

/// Winds and gusts (m/s): above the strongest gust measured (about 113 m/s).
pub const MAX_WIND: f64 = 150.0;

/// Accelerations (m/s^2): ship limits and the contacts' `a_O_max` of eq. 4.
pub const MAX_ACCEL: f64 = 100.0;

/// Durations (s): time limits, periods, time constants, horizons, TCPA thresholds (11.6 days).
pub const MAX_DURATION: f64 = 1e6;

/// Shortest decision interval `dt` (s).
pub const MIN_INTERVAL: f64 = 1e-3;

/// Shortest period, time constant or integration sub-step (s): a phase or a decay over a
/// decision interval divides by it.
pub const MIN_TIME_CONSTANT: f64 = 1e-3;

/// Most integration sub-steps per decision interval (`dt / substep`).
pub const MAX_SUBSTEPS: f64 = 1e5;

/// Decision intervals, action periods and integration sub-steps (s): an hour.
pub const MAX_INTERVAL: f64 = 3600.0;

/// Shortest time scale that a normalisation divides by (`colreg.t_max`, s).
pub const MIN_TIME_SCALE: f64 = 1e-3;

/// Ranges and distances (m): sensor and shield ranges, goal radius, look-ahead, CPA limits.
pub const MAX_RANGE: f64 = 1e8;

/// Smallest observation distance scale (`sensing_range`, m).
pub const MIN_SENSING_RANGE: f64 = 1.0;

/// Position noise (m, per axis).
pub const MAX_POSITION_SIGMA: f64 = 1e4;

/// Headings as given (rad): any direction is within `[-pi, pi]`; far larger values lose the
/// precision of their sine and cosine.
pub const MAX_HEADING: f64 = 1e3;

/// Yaw rates (rad/s), rudder angles' gain `nomoto_k` (1/s).
pub const MAX_YAW_RATE: f64 = 10.0;

/// Rudder angles (rad): a quarter turn.
pub const MAX_RUDDER: f64 = std::f64::consts::FRAC_PI_2;

/// Factors of the adaptive radius (eq. 7).
pub const MAX_FACTOR: f64 = 1e6;

/// Reward weights.
pub const MAX_WEIGHT: f64 = 1e6;

/// Smallest angle a reward term divides by (degrees).
pub const MIN_ANGLE_DEG: f64 = 1e-3;

/// Smallest fraction a reward term divides by.
pub const MIN_FRACTION: f64 = 1e-3;

/// Largest size accepted for a ship's length or beam or an obstacle's radius (m).
pub const MAX_SIZE: f64 = 1e5;
