//! One ship object (`ownShip` or `targetShips[i]`): read in file units, then resolved and
//! projected into an [`ImportedShip`].

use super::json::{
    Map, Result, array, closed, index, invalid, key, non_negative, number_in, object, optional,
    positive, required, string, string_or_code,
};
use super::projection::{GeoPoint, KNOT_MPS, LocalFrame, compass_deg_to_enu_rad};
use super::{ImportedShip, MAX_BEAM_M, MAX_EXTENT_M, MAX_LENGTH_M, MAX_SOG_KN};
use serde_json::Value;

const SHIP_KEYS: &[&str] = &["static", "initial", "waypoints"];
const INITIAL_KEYS: &[&str] = &["position", "sog", "cog", "heading", "navStatus"];
const POSITION_KEYS: &[&str] = &["lat", "lon", "latitude", "longitude"];
const DIMENSION_KEYS: &[&str] = &["length", "width", "height", "draught", "a", "b", "c", "d"];
const WAYPOINT_KEYS: &[&str] = &["position", "turnRadius", "leg"];
const LEG_KEYS: &[&str] = &["starboardXtd", "portsideXtd", "sog", "data"];

/// A length sum `a + b` may differ from `length` by this much (m) before it counts as a
/// contradiction (trafficgen writes `a = b = length / 2`).
const DIMENSION_TOLERANCE_M: f64 = 0.01;

/// A position with the path it was read from, for errors found after projection.
#[derive(Debug, Clone)]
pub(super) struct Located {
    pub geo: GeoPoint,
    pub path: String,
}

#[derive(Debug)]
struct RawWaypoint {
    at: Located,
    /// Speed of the leg this waypoint carries (knots): `leg.data.sog.value`, else `leg.sog`.
    leg_sog_kn: Option<f64>,
}

/// A ship as written, before the start state is resolved.
#[derive(Debug)]
pub(super) struct RawShip {
    path: String,
    id: String,
    name: Option<String>,
    ship_type: Option<String>,
    nav_status: Option<String>,
    length_m: f64,
    beam_m: f64,
    init_delay_s: f64,
    initial_position: Option<Located>,
    sog_kn: Option<f64>,
    cog_deg: Option<f64>,
    heading_deg: Option<f64>,
    waypoints: Vec<RawWaypoint>,
}

impl RawShip {
    /// Where the ship starts: `initial.position`, else the first waypoint.
    pub fn start(&self) -> &Located {
        self.initial_position
            .as_ref()
            .unwrap_or(&self.waypoints[0].at)
    }

    /// Whether `initial` carries the start position (the older layout).
    pub fn has_initial_position(&self) -> bool {
        self.initial_position.is_some()
    }

    pub fn read(v: &Value, path: &str) -> Result<Self> {
        let ship = object(v, path)?;
        closed(ship, path, SHIP_KEYS)?;

        let static_path = key(path, "static");
        let st = object(required(ship, path, "static")?, &static_path)?;
        let id = read_id(st, &static_path)?;
        let name = optional(st, "name")
            .map(|v| string(v, &key(&static_path, "name")).map(str::to_owned))
            .transpose()?;
        let ship_type = string_or_code(st, &static_path, "shipType", 99)?;
        let (length_m, beam_m) = read_size(st, &static_path)?;
        let init_delay_s = non_negative(st, &static_path, "initDelay")?;
        if let Some(v) = optional(st, "pathType") {
            let p = key(&static_path, "pathType");
            let kind = string(v, &p)?;
            if !matches!(kind, "rtz" | "linear") {
                return Err(invalid(
                    &p,
                    format!("`{kind}` paths are not supported (only rtz and linear polylines)"),
                ));
            }
        }

        let (mut initial_position, mut sog_kn, mut cog_deg, mut heading_deg, mut nav_status) =
            (None, None, None, None, None);
        if let Some(v) = optional(ship, "initial") {
            let ip = key(path, "initial");
            let init = object(v, &ip)?;
            closed(init, &ip, INITIAL_KEYS)?;
            initial_position = optional(init, "position")
                .map(|v| read_position(v, &key(&ip, "position")))
                .transpose()?;
            sog_kn = number_in(init, &ip, "sog", 0.0, MAX_SOG_KN, "kn")?;
            cog_deg = number_in(init, &ip, "cog", 0.0, 360.0, "degrees")?;
            heading_deg = number_in(init, &ip, "heading", 0.0, 360.0, "degrees")?;
            nav_status = string_or_code(init, &ip, "navStatus", 15)?;
        }

        let wp_path = key(path, "waypoints");
        let items = array(required(ship, path, "waypoints")?, &wp_path)?;
        if items.is_empty() {
            return Err(invalid(&wp_path, "needs at least 1 waypoint, found 0"));
        }
        let waypoints = items
            .iter()
            .enumerate()
            .map(|(i, w)| read_waypoint(w, &index(&wp_path, i)))
            .collect::<Result<Vec<_>>>()?;

        Ok(Self {
            path: path.to_owned(),
            id,
            name,
            ship_type,
            nav_status,
            length_m,
            beam_m,
            init_delay_s: init_delay_s.unwrap_or(0.0),
            initial_position,
            sog_kn,
            cog_deg,
            heading_deg,
            waypoints,
        })
    }

    /// Resolves the start state and projects everything into `frame`.
    ///
    /// Segment `k` (waypoint `k` to `k + 1`) takes the leg speed written on waypoint `k + 1`
    /// (maritime-schema: a leg's items live on its end waypoint); failing that, the previous
    /// segment's speed, and for the first segment the leg on waypoint 0 (where trafficgen 0.9
    /// also writes it) or `initial.sog`. The start speed is `initial.sog`, else the leg on
    /// waypoint 0, else the first segment's. The course is `initial.cog`, else the bearing from
    /// waypoint 0 to 1, else `initial.heading`; the heading is `initial.heading`, else the course.
    pub fn resolve(self, frame: &LocalFrame, default_name: String) -> Result<ImportedShip> {
        let project = |at: &Located| -> Result<_> {
            let p = frame.to_local(at.geo);
            let d = p.norm();
            if d > MAX_EXTENT_M {
                return Err(invalid(
                    &at.path,
                    format!(
                        "{:.0} km from own ship's start; the local flat-earth frame is only used \
                         within {:.0} km",
                        d / 1e3,
                        MAX_EXTENT_M / 1e3
                    ),
                ));
            }
            Ok(p)
        };
        let position = project(self.start())?;
        let waypoints = self
            .waypoints
            .iter()
            .map(|w| project(&w.at))
            .collect::<Result<Vec<_>>>()?;

        let wp0_sog = self.waypoints[0].leg_sog_kn;
        let mut leg_speeds_kn = Vec::with_capacity(waypoints.len() - 1);
        for (k, end) in self.waypoints.iter().enumerate().skip(1) {
            let fallback = if k == 1 {
                wp0_sog.or(self.sog_kn)
            } else {
                leg_speeds_kn.last().copied()
            };
            match end.leg_sog_kn.or(fallback) {
                Some(s) => leg_speeds_kn.push(s),
                None => {
                    return Err(invalid(
                        &key(&key(&end.at.path_of_waypoint(), "leg"), "sog"),
                        "missing; no leg speed and no initial.sog to fall back on",
                    ));
                }
            }
        }
        let Some(speed_kn) = self.sog_kn.or(wp0_sog).or(leg_speeds_kn.first().copied()) else {
            return Err(invalid(
                &key(&index(&key(&self.path, "waypoints"), 0), "leg.sog"),
                "missing; the start speed needs initial.sog or a leg speed",
            ));
        };

        let route_course = match waypoints.as_slice() {
            [a, b, ..] if (b - a).norm() > 1e-6 => Some((b - a).y.atan2((b - a).x)),
            _ => None,
        };
        let course_rad = match (self.cog_deg, route_course, self.heading_deg) {
            (Some(cog), _, _) => compass_deg_to_enu_rad(cog),
            (None, Some(c), _) => c,
            (None, None, Some(h)) => compass_deg_to_enu_rad(h),
            (None, None, None) => {
                return Err(invalid(
                    &key(&key(&self.path, "initial"), "cog"),
                    "missing; needed because the waypoints do not define a course",
                ));
            }
        };
        let heading_rad = self.heading_deg.map_or(course_rad, compass_deg_to_enu_rad);

        Ok(ImportedShip {
            name: self.name.unwrap_or(default_name),
            id: self.id,
            ship_type: self.ship_type,
            nav_status: self.nav_status,
            length_m: self.length_m,
            beam_m: self.beam_m,
            init_delay_s: self.init_delay_s,
            position,
            heading_rad,
            speed_mps: speed_kn * KNOT_MPS,
            course_rad,
            waypoints,
            leg_speeds_mps: leg_speeds_kn.into_iter().map(|s| s * KNOT_MPS).collect(),
        })
    }

    pub fn id(&self) -> &str {
        &self.id
    }
}

impl Located {
    /// `ship.waypoints[i]` from `ship.waypoints[i].position`.
    fn path_of_waypoint(&self) -> String {
        self.path
            .strip_suffix(".position")
            .unwrap_or(&self.path)
            .to_owned()
    }
}

/// `static.id`: a non-negative integer (maritime-schema, at most 2^32) or a non-empty string
/// (the 2024 layout used UUIDs).
fn read_id(st: &Map, path: &str) -> Result<String> {
    let p = key(path, "id");
    match required(st, path, "id")? {
        Value::String(s) if !s.trim().is_empty() => Ok(s.trim().to_owned()),
        Value::Number(n) => match n.as_u64() {
            Some(i) if i <= 1 << 32 => Ok(i.to_string()),
            _ => Err(invalid(
                &p,
                format!("must be an integer in [0, 4294967296] or a string, found {n}"),
            )),
        },
        _ => Err(invalid(
            &p,
            "must be a non-negative integer or a non-empty string",
        )),
    }
}

/// Length and beam from `static.dimensions` (`length`/`width`, or `a + b` / `c + d`), or from
/// `static.length`/`static.width` in the 2024 layout. Both places at once is ambiguous.
fn read_size(st: &Map, path: &str) -> Result<(f64, f64)> {
    let flat_len = positive(st, path, "length", MAX_LENGTH_M)?;
    let flat_wid = positive(st, path, "width", MAX_BEAM_M)?;
    let Some(v) = optional(st, "dimensions") else {
        let length = flat_len.ok_or_else(|| {
            invalid(
                &key(path, "dimensions"),
                "missing required field (the ship's length and width)",
            )
        })?;
        let beam =
            flat_wid.ok_or_else(|| invalid(&key(path, "width"), "missing required field"))?;
        return Ok((length, beam));
    };
    let dp = key(path, "dimensions");
    for (k, given) in [("length", flat_len), ("width", flat_wid)] {
        if given.is_some() {
            return Err(invalid(
                &key(path, k),
                "given both here and in static.dimensions; use one",
            ));
        }
    }
    let dims = object(v, &dp)?;
    closed(dims, &dp, DIMENSION_KEYS)?;
    let mut parts = [0.0; 4];
    let mut have = [false; 4];
    for (i, k) in ["a", "b", "c", "d"].into_iter().enumerate() {
        if let Some(x) = positive(dims, &dp, k, MAX_LENGTH_M)? {
            (parts[i], have[i]) = (x, true);
        }
    }
    positive(dims, &dp, "height", f64::MAX)?;
    positive(dims, &dp, "draught", f64::MAX)?;
    let length = side(
        dims,
        &dp,
        "length",
        MAX_LENGTH_M,
        ("a", "b"),
        [parts[0], parts[1]],
        have[0] && have[1],
    )?;
    let beam = side(
        dims,
        &dp,
        "width",
        MAX_BEAM_M,
        ("c", "d"),
        [parts[2], parts[3]],
        have[2] && have[3],
    )?;
    Ok((length, beam))
}

/// One overall size (`length` or `width`) from itself or its two CCRP offsets, checked to agree.
fn side(
    dims: &Map,
    path: &str,
    k: &str,
    max: f64,
    (n1, n2): (&str, &str),
    [x1, x2]: [f64; 2],
    have_parts: bool,
) -> Result<f64> {
    let p = key(path, k);
    let sum = x1 + x2;
    match (positive(dims, path, k, max)?, have_parts) {
        (Some(x), true) if (x - sum).abs() > DIMENSION_TOLERANCE_M + 1e-9 * x => Err(invalid(
            &p,
            format!("must equal {n1} + {n2} = {sum}, found {x}"),
        )),
        (Some(x), _) => Ok(x),
        (None, true) if sum <= max => Ok(sum),
        (None, true) => Err(invalid(
            &p,
            format!("{n1} + {n2} = {sum} exceeds the maximum {max}"),
        )),
        (None, false) => Err(invalid(&p, "missing required field")),
    }
}

/// A position object: `lat`/`lon` (maritime-schema) or `latitude`/`longitude` (2024 layout),
/// in degrees. Closed, so the 2024 SI-unit files (radians, with `north`/`east`) are refused
/// rather than misread.
fn read_position(v: &Value, path: &str) -> Result<Located> {
    let pos = object(v, path)?;
    closed(pos, path, POSITION_KEYS)?;
    let coord = |short: &str, long: &str, limit: f64| -> Result<f64> {
        let name = match (optional(pos, short), optional(pos, long)) {
            (Some(_), Some(_)) => {
                return Err(invalid(
                    &key(path, long),
                    format!("given as both {short} and {long}"),
                ));
            }
            (Some(_), None) => short,
            (None, Some(_)) => long,
            (None, None) => return Err(invalid(&key(path, short), "missing required field")),
        };
        number_in(pos, path, name, -limit, limit, "degrees").map(|x| x.unwrap_or_default())
    };
    let lat_deg = coord("lat", "latitude", 90.0)?;
    let lon_deg = coord("lon", "longitude", 180.0)?;
    Ok(Located {
        geo: GeoPoint { lat_deg, lon_deg },
        path: path.to_owned(),
    })
}

fn read_waypoint(v: &Value, path: &str) -> Result<RawWaypoint> {
    let wp = object(v, path)?;
    closed(wp, path, WAYPOINT_KEYS)?;
    let at = read_position(required(wp, path, "position")?, &key(path, "position"))?;
    non_negative(wp, path, "turnRadius")?;
    let mut leg_sog_kn = None;
    if let Some(v) = optional(wp, "leg") {
        let lp = key(path, "leg");
        let leg = object(v, &lp)?;
        closed(leg, &lp, LEG_KEYS)?;
        non_negative(leg, &lp, "starboardXtd")?;
        non_negative(leg, &lp, "portsideXtd")?;
        leg_sog_kn = number_in(leg, &lp, "sog", 0.0, MAX_SOG_KN, "kn")?;
        // `data` is an open container; only `data.sog.value` means something here, and it takes
        // priority over `sog` (maritime-schema).
        if let Some(v) = optional(leg, "data") {
            let dp = key(&lp, "data");
            let data = object(v, &dp)?;
            if let Some(v) = optional(data, "sog") {
                let sp = key(&dp, "sog");
                let sog = object(v, &sp)?;
                if let Some(x) = number_in(sog, &sp, "value", 0.0, MAX_SOG_KN, "kn")? {
                    leg_sog_kn = Some(x);
                }
            }
        }
    }
    Ok(RawWaypoint { at, leg_sog_kn })
}
