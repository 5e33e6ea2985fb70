//! A scenario is data: own ship and its goal, target ships with their behaviours, static
//! obstacles, disturbances, the sensor model, encounter thresholds and the time limit. It is a
//! serde struct with a closed schema (unknown fields are rejected), read and written as JSON or
//! TOML; a load never executes anything.
//!
//! Schema (JSON shown; TOML has the same keys). Units: metres, seconds, m/s, radians; positions
//! east/north; headings counter-clockwise from east.
//!
//! ```json
//! {
//!   "name": "head_on",                 // free text
//!   "family": "head_on",               // optional: the generator that made it
//!   "seed": 7,                         // optional: the generator's seed
//!   "own_ship": {
//!     "ship": {"preset": "usv", "position": [0, 0], "heading": 1.5708, "speed": 3.0},
//!     "goal": [0, 600], "goal_radius": 10
//!   },
//!   "agents": [],                      // optional: further learning ships, as own_ship
//!   "targets": [{
//!     "ship": {"id": 1, "preset": "usv", "length": 6, "beam": 2,
//!              "position": [0, 500], "heading": -1.5708, "speed": 3.0},
//!     "behaviour": {"kind": "constant_velocity"}
//!   }],
//!   "obstacles": [{"kind": "disc", "center": [50, 300], "radius": 5}],
//!   "disturbances": {"current": {"velocity": [0.2, 0]}},
//!   "sensor": {"range": 1500},
//!   "colreg": {"head_on_half_width_deg": 10, ...},
//!   "time_limit": 400, "dt": 1.0,
//!   "bounds": {"min": [-1000, -1000], "max": [1000, 1000]}
//! }
//! ```
//!
//! - `ship.preset`: `"usv"`, `"large_ship"` or `"custom"` (then `ship.custom` holds a full
//!   [`VesselPreset`]); `ship.length` / `ship.beam` override the preset's size (the collision
//!   radius follows them). `ship.speed` is through the water.
//! - `behaviour.kind`: `constant_velocity`; `waypoints` (`waypoints`, optional `speed`,
//!   `lookahead`, `cyclic`); `colreg` (COLREG-compliant avoidance with cone `vo`|`ivo`|`hivo`,
//!   optional `horizon` and route `waypoints`); `non_compliant` (`mode`: `ignore` or
//!   `wrong_way`); `anchored`.
//! - `obstacles[].kind`: `disc` (`center`, `radius`); `disc_chain` (`points`, a polyline along
//!   which discs of `radius` are laid at most `radius` apart: coastlines, breakwaters);
//!   `polygon` (`vertices`, convex, counter-clockwise).
//!
//! [`Scenario::validate`] checks every field and that no two bodies start in collision; its
//! error names the field path and the reason, e.g.
//! `targets[1].ship.length: must be finite, > 0 and at most 1e5 m`. Coordinates must lie
//! within [`MAX_COORDINATE`] of the origin, sizes below [`MAX_SIZE`](crate::bounds::MAX_SIZE); a scenario has at most
//! [`MAX_TARGETS`] targets and [`MAX_OBSTACLES`] obstacles, and its disc chains lay at most
//! [`MAX_CHAIN_DISCS`] discs in all; other physical quantities lie in the ranges of
//! [`crate::bounds`]; a polygon must be convex (one turn, every turn to the
//! left); the goal must lie outside every obstacle. Parse errors name the field too: unknown
//! and missing fields, wrong types, numbers out of range (`1e999` in JSON, which has no NaN).
//!
//! Files: [`load_scenario_file`] is the single entry point for reading scenario files
//! ([`detect_format`] tells the formats apart); [`save_scenario_file`] writes them. `seed`
//! is written as an integer, or as a decimal string above `i64::MAX`, which TOML cannot hold.
//!
//! Here: the schema and its errors; `validate`, `file` (formats, parsing, reading),
//! [`source`] (where episodes' scenarios come from), [`families`] (seeded generators) and
//! [`trafficgen`] (import of traffic situations). Uses `sea`, `colreg`, `vessel` and the
//! shared files, whose configuration types the schema holds; never `traffic`, `world` or
//! anything above.

pub mod families;
mod file;
pub mod source;
pub mod trafficgen;
mod validate;

pub use crate::sea::obstacles::StaticObstacle;
pub use file::{FileFormat, MAX_FILE_BYTES, detect_format, load_scenario_file, save_scenario_file};
pub use validate::{MAX_AGENTS, MAX_CHAIN_DISCS, MAX_COORDINATE, MAX_OBSTACLES, MAX_TARGETS};

use std::fmt;
use std::path::Path;

use serde::{Deserialize, Serialize};

use searoom_geometry::ConeKind;

use crate::Vec2;
use crate::colreg::ColregConfig;
use crate::sea::disturbance::DisturbanceConfig;
use crate::vessel::VesselPreset;
use crate::vessel::sensor::SensorConfig;

/// Default decision interval (s).
pub const DEFAULT_DT: f64 = 1.0;

fn default_dt() -> f64 {
    DEFAULT_DT
}

/// A complete scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Free-text name.
    pub name: String,
    /// The scenario family whose generator made it, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub family: Option<String>,
    /// The generator's seed, if any. Written as an integer, or as a decimal string above
    /// `i64::MAX` (TOML integers are 64-bit signed); both forms are read.
    #[serde(default, skip_serializing_if = "Option::is_none", with = "seed_serde")]
    pub seed: Option<u64>,
    /// Own ship and its goal: the only learning ship, or agent 0 of a multi-agent scenario.
    pub own_ship: OwnShipSpec,
    /// Further learning ships with their goals (agents 1, 2, ...): empty for a single-agent
    /// scenario. Each is stepped by its own policy through its own shield (`crate::multi`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub agents: Vec<OwnShipSpec>,
    /// Target ships.
    #[serde(default)]
    pub targets: Vec<TargetSpec>,
    /// Static obstacles.
    #[serde(default)]
    pub obstacles: Vec<StaticObstacle>,
    /// Current, wind and gusts.
    #[serde(default)]
    pub disturbances: DisturbanceConfig,
    /// How own ship senses the other ships.
    #[serde(default)]
    pub sensor: SensorConfig,
    /// Encounter thresholds.
    #[serde(default)]
    pub colreg: ColregConfig,
    /// Episode time limit (s).
    pub time_limit: f64,
    /// Decision interval (s).
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// Leaving this box ends the episode (none: unbounded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounds: Option<Bounds>,
}

/// An axis-aligned box (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// South-west corner.
    pub min: [f64; 2],
    /// North-east corner.
    pub max: [f64; 2],
}

impl Bounds {
    /// Whether `p` lies inside (boundary included).
    pub fn contains(&self, p: Vec2) -> bool {
        p.x >= self.min[0] && p.x <= self.max[0] && p.y >= self.min[1] && p.y <= self.max[1]
    }
}

/// A ship's identity, vessel type and initial state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShipSpec {
    /// Identifier (unique within a scenario; assigned in order when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<u32>,
    /// Free-text name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// `"usv"`, `"large_ship"` or `"custom"`.
    pub preset: String,
    /// Full parameters when `preset` is `"custom"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub custom: Option<VesselPreset>,
    /// Length overall overriding the preset's (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    /// Beam overriding the preset's (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beam: Option<f64>,
    /// Initial position (m).
    pub position: [f64; 2],
    /// Initial heading (rad, counter-clockwise from east).
    pub heading: f64,
    /// Initial speed through the water (m/s).
    pub speed: f64,
}

/// Own ship: a ship and the goal it must reach.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OwnShipSpec {
    /// The ship.
    pub ship: ShipSpec,
    /// Goal position (m).
    pub goal: [f64; 2],
    /// Reaching within this distance of the goal ends the episode (m).
    pub goal_radius: f64,
}

/// A target ship and how it behaves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// The ship.
    pub ship: ShipSpec,
    /// Its behaviour.
    pub behaviour: Behaviour,
}

/// The cone a COLREG-compliant target avoids with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AvoidanceCone {
    /// Velocity obstacle (eq. 1).
    Vo,
    /// Reciprocal VO (eq. 2).
    Ivo,
    /// Hybrid (eq. 3).
    #[default]
    Hivo,
}

impl From<AvoidanceCone> for ConeKind {
    fn from(c: AvoidanceCone) -> Self {
        match c {
            AvoidanceCone::Vo => ConeKind::Vo,
            AvoidanceCone::Ivo => ConeKind::Ivo,
            AvoidanceCone::Hivo => ConeKind::Hivo,
        }
    }
}

/// How a non-compliant target misbehaves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NonCompliance {
    /// Ignores own ship entirely (holds course and speed even when it should give way).
    Ignore,
    /// Turns to port when it should turn to starboard.
    WrongWay,
}

/// A target ship's behaviour.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Behaviour {
    /// Holds its initial course and speed.
    ConstantVelocity,
    /// Follows waypoints with line-of-sight guidance.
    Waypoints {
        /// Route (m).
        waypoints: Vec<[f64; 2]>,
        /// Speed along the route (m/s; default: the initial speed).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        speed: Option<f64>,
        /// LOS lookahead distance (m; default: a few ship lengths).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        lookahead: Option<f64>,
        /// Start again from the first waypoint after the last.
        #[serde(default)]
        cyclic: bool,
    },
    /// Avoids by the COLREGs with own ship's planner (the shield's COLREG manoeuvre setting):
    /// gives way early and to starboard, stands on until Rule 17 lets it act; reciprocal agents
    /// use IVO/HIVO.
    Colreg {
        /// Cone it avoids with.
        #[serde(default)]
        cone: AvoidanceCone,
        /// Its planner's cone time horizon (s; default: the shield's, 120 s).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        horizon: Option<f64>,
        /// Route to resume after avoiding (empty: hold the initial course).
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        waypoints: Vec<[f64; 2]>,
    },
    /// Breaks the rules.
    NonCompliant {
        /// How.
        mode: NonCompliance,
    },
    /// Stationary (speed forced to zero).
    Anchored,
    /// Holds course and speed, then at `turn_at` turns once onto a collision course with own
    /// ship (within its turn limits) and holds that.
    Rogue {
        /// When it turns (s from the start).
        turn_at: f64,
    },
}

/// Why a scenario was rejected: a field path and a reason, or a parse failure.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// Dotted field path (`targets[1].ship.length`), empty when the whole document failed.
    pub path: String,
    /// What is wrong.
    pub reason: String,
    /// The scenario named a file that does not exist (bindings raise `FileNotFoundError`).
    pub not_found: bool,
}

impl ScenarioError {
    /// An error at `path`.
    pub fn new(path: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            reason: reason.into(),
            not_found: false,
        }
    }

    /// A scenario file that does not exist.
    pub fn not_found(reason: impl Into<String>) -> Self {
        Self {
            not_found: true,
            ..Self::new("scenario", reason)
        }
    }

    /// A file that could not be read.
    pub(crate) fn file(path: &Path, e: crate::scenario::file::FileError) -> Self {
        let reason = format!("cannot read {}: {e}", path.display());
        match e {
            crate::scenario::file::FileError::NotFound(_) => Self::not_found(reason),
            _ => Self::new("", reason),
        }
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() {
            write!(f, "{}", self.reason)
        } else {
            write!(f, "{}: {}", self.path, self.reason)
        }
    }
}

impl std::error::Error for ScenarioError {}

/// The generator seed as an integer, or as a decimal string where TOML's signed 64-bit
/// integers cannot hold it.
mod seed_serde {
    use serde::de::{self, Visitor};
    use serde::{Deserializer, Serializer};
    use std::fmt;

    pub fn serialize<S: Serializer>(seed: &Option<u64>, s: S) -> Result<S::Ok, S::Error> {
        match seed {
            None => s.serialize_none(),
            Some(v) if i64::try_from(*v).is_ok() => s.serialize_u64(*v),
            Some(v) => s.serialize_str(&v.to_string()),
        }
    }

    struct SeedVisitor;

    impl<'de> Visitor<'de> for SeedVisitor {
        type Value = Option<u64>;

        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("a seed: an integer in [0, 2^64) or its decimal string")
        }

        fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
            Ok(Some(v))
        }

        fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
            u64::try_from(v)
                .map(Some)
                .map_err(|_| E::custom("a seed must be >= 0"))
        }

        fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
            // Digits only: `str::parse` would also take a leading '+'.
            if v.is_empty() || !v.bytes().all(|b| b.is_ascii_digit()) {
                return Err(E::custom("a seed string must be decimal digits"));
            }
            v.parse()
                .map(Some)
                .map_err(|_| E::custom("a seed must be below 2^64"))
        }

        fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
            Ok(None)
        }

        fn visit_none<E: de::Error>(self) -> Result<Self::Value, E> {
            Ok(None)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u64>, D::Error> {
        d.deserialize_any(SeedVisitor)
    }
}
