//! Units and frames of maritime-schema files: knots, compass degrees and WGS-84 lat/lon, and the
//! local flat-earth frame (metres east/north) searoom works in.

use searoom_geometry::Vec2;
use std::f64::consts::{PI, TAU};

/// One international knot in m/s (1852 m per hour).
pub const KNOT_MPS: f64 = 1852.0 / 3600.0;

/// WGS-84 semi-major axis (m).
pub const WGS84_A: f64 = 6_378_137.0;

/// WGS-84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;

/// Largest |latitude| (degrees) accepted for the frame origin: the east scale `cos(lat0)` and
/// the error of the flat-earth map both blow up towards the poles.
pub const MAX_ORIGIN_ABS_LAT_DEG: f64 = 85.0;

/// A maritime heading or course (degrees clockwise from north) as an ENU angle (radians
/// counter-clockwise from east), wrapped to `(-pi, pi]`. The one place this conversion lives.
pub fn compass_deg_to_enu_rad(deg: f64) -> f64 {
    wrap_pi((90.0 - deg).to_radians())
}

/// The inverse of [`compass_deg_to_enu_rad`]: ENU radians to compass degrees in `[0, 360)`.
pub fn enu_rad_to_compass_deg(rad: f64) -> f64 {
    let deg = (90.0 - rad.to_degrees()).rem_euclid(360.0);
    // rem_euclid can round up to exactly 360 for tiny negative inputs.
    if deg >= 360.0 { 0.0 } else { deg }
}

/// An angle wrapped to `(-pi, pi]`.
pub fn wrap_pi(a: f64) -> f64 {
    let a = a.rem_euclid(TAU);
    if a > PI { a - TAU } else { a }
}

/// A longitude difference wrapped to `(-180, 180]` degrees, so a situation may straddle the
/// antimeridian.
fn wrap_180(deg: f64) -> f64 {
    let d = deg.rem_euclid(360.0);
    if d > 180.0 { d - 360.0 } else { d }
}

/// A WGS-84 position in degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeoPoint {
    /// Latitude (degrees north, -90..=90).
    pub lat_deg: f64,
    /// Longitude (degrees east, -180..=180).
    pub lon_deg: f64,
}

/// A local flat-earth frame: x east, y north in metres around an origin.
///
/// `north = dlat * M(lat0)`, `east = dlon * N(lat0) * cos(lat0)`, with `M` and `N` the WGS-84
/// meridional and prime-vertical radii of curvature at the origin. This is the flat-earth map
/// trafficgen itself uses around own ship's start (after Fossen's Marine Systems Simulator), so
/// an imported situation has exactly the planar geometry trafficgen designed (to the 1e-8 degree,
/// about 1 mm, rounding of its output). Against the ellipsoid the map is exact at the origin and
/// drifts with range `d` roughly as `d^2 tan(lat0) / R`: at 59 degrees north a point 10 km out
/// is misplaced by about 5 m (bearing error 0.08 degrees), at 20 km by 20 m (0.16 degrees),
/// at 50 km by 125 m; ship-to-ship distances between points 20 km out are off by at most 0.5 %.
/// At the equator the error is below 1 m within 100 km.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    origin: GeoPoint,
    /// Metres per radian of latitude at the origin (`M`).
    north_m_per_rad: f64,
    /// Metres per radian of longitude at the origin (`N cos(lat0)`).
    east_m_per_rad: f64,
}

impl LocalFrame {
    /// The frame around `origin`; `None` unless the origin is finite, within longitude
    /// -180..=180 and within [`MAX_ORIGIN_ABS_LAT_DEG`] of the equator.
    pub fn new(origin: GeoPoint) -> Option<Self> {
        let GeoPoint { lat_deg, lon_deg } = origin;
        if !(lat_deg.abs() <= MAX_ORIGIN_ABS_LAT_DEG && lon_deg.abs() <= 180.0) {
            return None;
        }
        let e2 = WGS84_F * (2.0 - WGS84_F);
        let (sin, cos) = lat_deg.to_radians().sin_cos();
        let w = 1.0 - e2 * sin * sin;
        let n = WGS84_A / w.sqrt();
        let m = n * (1.0 - e2) / w;
        Some(Self {
            origin,
            north_m_per_rad: m,
            east_m_per_rad: n * cos,
        })
    }

    /// The origin (maps to `(0, 0)`).
    pub fn origin(&self) -> GeoPoint {
        self.origin
    }

    /// A WGS-84 position in local metres east/north.
    pub fn to_local(&self, p: GeoPoint) -> Vec2 {
        let dlat = (p.lat_deg - self.origin.lat_deg).to_radians();
        let dlon = wrap_180(p.lon_deg - self.origin.lon_deg).to_radians();
        Vec2::new(dlon * self.east_m_per_rad, dlat * self.north_m_per_rad)
    }

    /// The inverse of [`LocalFrame::to_local`].
    pub fn to_geo(&self, p: Vec2) -> GeoPoint {
        GeoPoint {
            lat_deg: self.origin.lat_deg + (p.y / self.north_m_per_rad).to_degrees(),
            lon_deg: wrap_180(self.origin.lon_deg + (p.x / self.east_m_per_rad).to_degrees()),
        }
    }
}
