//! Import of traffic situations written by DNV's `trafficgen` (maritime-schema "traffic
//! situation" JSON) into local metres, self-contained: it depends only on the geometry crate.
//!
//! # Layouts
//! Both layouts trafficgen has written with camelCase keys are read:
//! - [`Layout::FirstWaypoint`] (trafficgen 0.8.5 and later, `schemaVersion` 0.2.0): `initial`
//!   holds only `heading` and `navStatus`; the start position is the first waypoint and the
//!   start speed its `leg.sog`; sizes under `static.dimensions`.
//! - [`Layout::Initial`] (older trafficgen and hand-written files): `initial` holds `position`,
//!   `sog` and `cog` too; sizes under `static.dimensions` or, in the 2024 files, as
//!   `static.length`/`static.width`, with `latitude`/`longitude` position keys and string ids.
//!
//! Units in every layout: positions in WGS-84 degrees, speeds (`sog`, `leg.sog`) in knots
//! ([`KNOT_MPS`]), `heading`/`cog` in degrees clockwise from north, sizes in metres. Only the
//! short-lived early-2024 files written in SI units (radians, m/s, with `north`/`east` inside
//! positions) are not read: their positions fail the closed-object check below.
//!
//! # Output
//! [`TrafficSituation`] in searoom's frame: metres east/north of own ship's start through
//! [`LocalFrame`] (trafficgen's own flat-earth map; accuracy documented there), angles in
//! radians counter-clockwise from east ([`compass_deg_to_enu_rad`]), speeds in m/s.
//!
//! # Strictness
//! Reading never executes anything: the text goes through `serde_json` into a `Value` and is
//! read field by field. Every rejection is an [`ImportError`] naming the field path and the
//! reason, e.g. `targetShips[1].static.dimensions.length: must be > 0, found -3`.
//! Objects whose keys searoom relies on are closed, so a misspelt or misplaced key is an error
//! rather than a silently missing value: the document root, each ship, `initial`, every
//! `position`, `dimensions`, each waypoint and its `leg`. Open, because maritime-schema and
//! trafficgen carry free metadata there that searoom does not use: `static` (mmsi, imo,
//! speedMax, sogMin/sogMax, ...), `environment` and `leg.data`. Unused fields are still
//! rejected when they hold a non-finite number (Python's `NaN`/`Infinity`) anywhere.

pub mod as_scenario;

mod json;
mod projection;
mod ship;

pub use projection::{
    GeoPoint, KNOT_MPS, LocalFrame, MAX_ORIGIN_ABS_LAT_DEG, WGS84_A, WGS84_F,
    compass_deg_to_enu_rad, enu_rad_to_compass_deg, wrap_pi,
};

use json::{array, closed, index, invalid, object, optional, required, string};
use searoom_geometry::{Disc, Vec2};
use serde_json::Value;
use ship::RawShip;
use std::fmt;
use std::path::{Path, PathBuf};

/// Largest file [`TrafficSituation::from_path`] reads (bytes); trafficgen's are a few KB.
pub const MAX_FILE_BYTES: u64 = 16 << 20;

/// Most target ships in one situation.
pub const MAX_TARGET_SHIPS: usize = 1000;

/// Farthest any position may lie from own ship's start (m); beyond it the flat-earth frame's
/// error passes about 1 % at mid latitudes (see [`LocalFrame`]).
pub const MAX_EXTENT_M: f64 = 250_000.0;

/// Largest accepted ship length (m); the longest ships ever built are about 460 m.
pub const MAX_LENGTH_M: f64 = 1000.0;

/// Largest accepted beam (m).
pub const MAX_BEAM_M: f64 = 200.0;

/// Largest accepted speed (knots).
pub const MAX_SOG_KN: f64 = 100.0;

/// How a hull's collision disc is derived from its length and beam.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HullRadius {
    /// Half the diagonal of the length x beam rectangle: the disc covers the whole hull.
    HalfDiagonal,
    /// Half the length.
    HalfLength,
}

impl HullRadius {
    /// The disc radius (m) for a hull of `length_m` x `beam_m`.
    pub fn radius(self, length_m: f64, beam_m: f64) -> f64 {
        match self {
            Self::HalfDiagonal => 0.5 * length_m.hypot(beam_m),
            Self::HalfLength => 0.5 * length_m,
        }
    }
}

/// The rule used for [`ImportedShip::hull_radius_m`] and the start-collision check; change it
/// here.
pub const HULL_RADIUS: HullRadius = HullRadius::HalfDiagonal;

/// Which layout a file used for own ship's start state (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// Start position and speed from the first waypoint and its leg (trafficgen >= 0.8.5).
    FirstWaypoint,
    /// Start position, `sog` and `cog` under `initial`.
    Initial,
}

/// A traffic situation in searoom's local frame.
#[derive(Debug, Clone, PartialEq)]
pub struct TrafficSituation {
    /// `title`, if any.
    pub title: Option<String>,
    /// `description`, if any.
    pub description: Option<String>,
    /// `startTime` as written (ISO 8601), if any.
    pub start_time: Option<String>,
    /// `trafficgenVersion`, if any.
    pub trafficgen_version: Option<String>,
    /// `schemaVersion` (or the older `version`), if any.
    pub schema_version: Option<String>,
    /// Layout of own ship's start state.
    pub layout: Layout,
    /// The frame: origin at own ship's start.
    pub frame: LocalFrame,
    /// Own ship (starts at the origin).
    pub own_ship: ImportedShip,
    /// Target ships, in file order.
    pub target_ships: Vec<ImportedShip>,
}

/// One ship in the local frame. Angles are ENU: radians counter-clockwise from east.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportedShip {
    /// `static.id` as text (integers in decimal). Old trafficgen files may repeat target ids.
    pub id: String,
    /// `static.name`, else trafficgen's default (`OS`, `TGT <id>`).
    pub name: String,
    /// `static.shipType` (AIS name, or its code in decimal), if any.
    pub ship_type: Option<String>,
    /// `initial.navStatus` (AIS name, or its code in decimal), if any.
    pub nav_status: Option<String>,
    /// Length overall (m, > 0).
    pub length_m: f64,
    /// Beam (m, > 0).
    pub beam_m: f64,
    /// `static.initDelay`: seconds before the ship enters the situation (0 if absent).
    pub init_delay_s: f64,
    /// Start position (m east/north of own ship's start).
    pub position: Vec2,
    /// Start heading (rad, ENU, in `(-pi, pi]`).
    pub heading_rad: f64,
    /// Start speed over ground (m/s, >= 0).
    pub speed_mps: f64,
    /// Start course over ground (rad, ENU, in `(-pi, pi]`).
    pub course_rad: f64,
    /// The route (m east/north), first waypoint included; at least one point.
    pub waypoints: Vec<Vec2>,
    /// Planned speed (m/s) of each leg: `leg_speeds_mps[k]` from `waypoints[k]` to
    /// `waypoints[k + 1]`, so one fewer than the waypoints.
    pub leg_speeds_mps: Vec<f64>,
}

impl ImportedShip {
    /// Start velocity over ground (m/s, east/north).
    pub fn velocity(&self) -> Vec2 {
        self.speed_mps * Vec2::new(self.course_rad.cos(), self.course_rad.sin())
    }

    /// Collision-disc radius under [`HULL_RADIUS`] (m).
    pub fn hull_radius_m(&self) -> f64 {
        HULL_RADIUS.radius(self.length_m, self.beam_m)
    }
}

/// Why a file was not imported.
#[derive(Debug)]
pub enum ImportError {
    /// The file could not be read.
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file is larger than [`MAX_FILE_BYTES`].
    TooLarge {
        /// Its size (bytes), or more than the limit.
        bytes: u64,
    },
    /// The bytes are not JSON (or not UTF-8).
    Syntax {
        /// 1-based line of the problem (0 if unknown).
        line: usize,
        /// 1-based column of the problem (0 if unknown).
        column: usize,
        /// What the parser said.
        message: String,
    },
    /// JSON, but not a valid traffic situation.
    Invalid {
        /// Path of the offending field, e.g. `targetShips[1].static.dimensions.length`
        /// (empty for the document itself).
        field: String,
        /// What is wrong with it.
        reason: String,
    },
}

impl ImportError {
    /// The offending field's path, for [`ImportError::Invalid`].
    pub fn field(&self) -> Option<&str> {
        match self {
            Self::Invalid { field, .. } => Some(field),
            _ => None,
        }
    }
}

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io { path, source } => write!(f, "cannot read {}: {source}", path.display()),
            Self::TooLarge { bytes } => write!(
                f,
                "file too large: {bytes} bytes (a traffic situation is at most {MAX_FILE_BYTES})"
            ),
            Self::Syntax {
                line,
                column,
                message,
            } => write!(
                f,
                "not valid JSON (line {line}, column {column}): {message}"
            ),
            Self::Invalid { field, reason } if field.is_empty() => write!(f, "document: {reason}"),
            Self::Invalid { field, reason } => write!(f, "{field}: {reason}"),
        }
    }
}

impl std::error::Error for ImportError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

const TOP_KEYS: &[&str] = &[
    "trafficgenVersion",
    "schemaVersion",
    "version",
    "title",
    "description",
    "startTime",
    "ownShip",
    "targetShips",
    "environment",
];

/// Whether `value` looks like a traffic situation (a JSON object with an `ownShip` key), so a
/// generic scenario loader can hand it to [`TrafficSituation::from_value`]; the strict checks
/// happen there.
pub fn is_traffic_situation(value: &Value) -> bool {
    value.as_object().is_some_and(|m| m.contains_key("ownShip"))
}

impl TrafficSituation {
    /// Reads a situation file (a regular file of at most [`MAX_FILE_BYTES`]; a FIFO, device
    /// or directory is refused without blocking).
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self, ImportError> {
        use crate::scenario::file::FileError;
        let path = path.as_ref();
        let io = |source| ImportError::Io {
            path: path.to_owned(),
            source,
        };
        let bytes =
            crate::scenario::file::read_regular(path, MAX_FILE_BYTES).map_err(|e| match e {
                FileError::NotFound(e) | FileError::Io(e) => io(e),
                FileError::NotRegular(kind) => io(std::io::Error::new(
                    std::io::ErrorKind::InvalidInput,
                    format!("not a regular file but {kind}"),
                )),
                FileError::TooLarge(_) => ImportError::TooLarge {
                    bytes: MAX_FILE_BYTES + 1,
                },
            })?;
        Self::from_slice(&bytes)
    }

    /// Reads a situation from UTF-8 bytes.
    pub fn from_slice(bytes: &[u8]) -> Result<Self, ImportError> {
        let text = std::str::from_utf8(bytes).map_err(|e| {
            let before = &bytes[..e.valid_up_to()];
            let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
            let column = before.iter().rev().take_while(|&&b| b != b'\n').count() + 1;
            ImportError::Syntax {
                line,
                column,
                message: format!("not UTF-8 at byte {}", e.valid_up_to()),
            }
        })?;
        Self::from_json_str(text)
    }

    /// Reads a situation from JSON text (a leading byte-order mark is skipped).
    pub fn from_json_str(text: &str) -> Result<Self, ImportError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let tagged = json::tag_non_finite(text);
        let value: Value =
            serde_json::from_str(tagged.as_deref().unwrap_or(text)).map_err(|e| {
                ImportError::Syntax {
                    line: e.line(),
                    column: e.column(),
                    message: e.to_string(),
                }
            })?;
        Self::from_value(&value)
    }

    /// Reads a situation from a parsed JSON value.
    pub fn from_value(value: &Value) -> Result<Self, ImportError> {
        json::reject_non_finite(value, "")?;
        let root = object(value, "")?;
        closed(root, "", TOP_KEYS)?;
        let text = |k: &str| -> Result<Option<String>, ImportError> {
            optional(root, k)
                .map(|v| string(v, k).map(str::to_owned))
                .transpose()
        };
        let (title, description, start_time) =
            (text("title")?, text("description")?, text("startTime")?);
        let trafficgen_version = text("trafficgenVersion")?;
        let schema_version = match (text("schemaVersion")?, text("version")?) {
            (Some(s), _) | (None, Some(s)) => Some(s),
            (None, None) => None,
        };
        if let Some(v) = optional(root, "environment") {
            object(v, "environment")?;
        }

        let own = RawShip::read(required(root, "", "ownShip")?, "ownShip")?;
        let layout = if own.has_initial_position() {
            Layout::Initial
        } else {
            Layout::FirstWaypoint
        };
        let start = own.start();
        let frame = LocalFrame::new(start.geo).ok_or_else(|| {
            invalid(
                &start.path,
                format!(
                    "own ship's start is the frame origin and must be within {MAX_ORIGIN_ABS_LAT_DEG} \
                     degrees of the equator, found {}",
                    start.geo.lat_deg
                ),
            )
        })?;
        let own_ship = own.resolve(&frame, "OS".to_owned())?;

        let mut target_ships = Vec::new();
        if let Some(v) = optional(root, "targetShips") {
            let items = array(v, "targetShips")?;
            if items.len() > MAX_TARGET_SHIPS {
                return Err(invalid(
                    "targetShips",
                    format!("at most {MAX_TARGET_SHIPS} ships, found {}", items.len()),
                ));
            }
            target_ships.reserve(items.len());
            for (i, item) in items.iter().enumerate() {
                let raw = RawShip::read(item, &index("targetShips", i))?;
                let name = format!("TGT {}", raw.id());
                target_ships.push(raw.resolve(&frame, name)?);
            }
        }

        let situation = Self {
            title,
            description,
            start_time,
            trafficgen_version,
            schema_version,
            layout,
            frame,
            own_ship,
            target_ships,
        };
        situation.check_start_separation()?;
        Ok(situation)
    }

    /// All ships, own ship first, with the path each was read from.
    fn ships_with_paths(&self) -> impl Iterator<Item = (String, &ImportedShip)> {
        std::iter::once(("ownShip".to_owned(), &self.own_ship)).chain(
            self.target_ships
                .iter()
                .enumerate()
                .map(|(i, s)| (index("targetShips", i), s)),
        )
    }

    /// Rejects hull discs ([`HULL_RADIUS`]) that overlap at the start (touching is allowed);
    /// ships with an `initDelay` are not there yet and are skipped.
    fn check_start_separation(&self) -> Result<(), ImportError> {
        let discs: Vec<(String, Disc)> = self
            .ships_with_paths()
            .filter(|(_, s)| s.init_delay_s == 0.0)
            .map(|(p, s)| {
                Disc::new(s.position, s.hull_radius_m())
                    .map(|d| (p.clone(), d))
                    .map_err(|e| invalid(&p, format!("invalid hull disc: {e}")))
            })
            .collect::<Result<_, _>>()?;
        for (j, (pj, dj)) in discs.iter().enumerate() {
            if let Some((pi, di)) = discs[..j].iter().find(|(_, di)| di.overlaps(dj)) {
                return Err(invalid(
                    pj,
                    format!(
                        "starts in collision with {pi}: centre distance {:.1} m < {:.1} m, the sum \
                         of the hull radii ({HULL_RADIUS:?})",
                        (dj.center - di.center).norm(),
                        di.radius + dj.radius
                    ),
                ));
            }
        }
        Ok(())
    }
}
