//! The velocity change space (VCS): the velocities a vessel can reach within one decision
//! interval. Under speed limits, acceleration limits and a heading-rate limit it is an annular
//! sector in velocity space, shifted by the current when velocities are over ground.

use std::f64::consts::PI;

use crate::Vec2;
use crate::error::{GeometryError, Result, finite, finite_vec, non_negative};
use crate::primitive::{Primitive, det};
use crate::trig::sin_cos;

/// Relative tolerance of the admissibility test (m/s per m/s, and rad).
const ADMIT_TOL: f64 = 1e-9;

/// A vessel's kinematic limits through the water.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicLimits {
    /// Lowest speed through the water (m/s, >= 0).
    pub speed_min: f64,
    /// Highest speed through the water (m/s).
    pub speed_max: f64,
    /// Largest speed increase rate (m/s^2).
    pub accel_max: f64,
    /// Largest speed decrease rate (m/s^2).
    pub decel_max: f64,
    /// Largest heading rate (rad/s).
    pub yaw_rate_max: f64,
}

/// An annular sector of velocities: `center + s (cos h, sin h)` with `s in [speed_lo, speed_hi]`
/// and `h` within `half_width` of `heading`. `center` is the current's velocity when the VCS
/// speaks in velocity over ground (zero through the water).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vcs {
    center: Vec2,
    heading: f64,
    dir: Vec2,
    half_width: f64,
    speed_lo: f64,
    speed_hi: f64,
    left: Vec2,
    right: Vec2,
    /// `cos(half_width)`.
    cos_half: f64,
    /// A disc containing the sector (centre, radius), for pruning in the selection.
    bound: (Vec2, f64),
}

impl Vcs {
    /// A sector with explicit bounds. `half_width >= pi` gives a full annulus.
    pub fn new(
        center: Vec2,
        heading: f64,
        half_width: f64,
        speed_lo: f64,
        speed_hi: f64,
    ) -> Result<Self> {
        let center = finite_vec("center", center)?;
        let heading = finite("heading", heading)?;
        let half_width = non_negative("half_width", half_width)?.min(PI);
        let speed_lo = non_negative("speed_lo", speed_lo)?;
        let speed_hi = non_negative("speed_hi", speed_hi)?;
        if speed_lo > speed_hi {
            return Err(GeometryError::InvalidRange {
                name: "speed_lo, speed_hi",
                reason: "speed_lo must not exceed speed_hi",
            });
        }
        // The edges are the axis turned by +- half_width: two sines for three directions.
        let (sh, ch) = heading.sin_cos();
        // One interval's turn is mostly small: the series (and the same as `velocity` uses, so
        // that the edges are its velocities at offsets +- half_width bit for bit).
        let (sw, cw) = sin_cos(half_width);
        let dir = Vec2::new(ch, sh);
        let left = Vec2::new(ch * cw - sh * sw, sh * cw + ch * sw);
        let right = Vec2::new(ch * cw + sh * sw, sh * cw - ch * sw);
        let bound = if half_width >= PI / 2.0 {
            (center, speed_hi)
        } else {
            // On the axis, distance to the sector's points peaks at a corner or an arc's middle.
            let m = center + dir * (0.5 * (speed_lo * cw + speed_hi));
            let rho = [
                center + left * speed_hi,
                center + left * speed_lo,
                center + dir * speed_hi,
                center + dir * speed_lo,
            ]
            .iter()
            .map(|&x| (x - m).norm())
            .fold(0.0, f64::max);
            (m, rho)
        };
        Ok(Self {
            center,
            heading,
            dir,
            half_width,
            speed_lo,
            speed_hi,
            left,
            right,
            cos_half: cw,
            bound,
        })
    }

    /// A disc `(centre, radius)` containing every admissible velocity (the selection's test of
    /// which obstacles can matter; see [`crate::VelocityObstacle::may_reach`]).
    pub fn bounding_disc(&self) -> (Vec2, f64) {
        self.bound
    }

    /// The VCS of a vessel at `heading` and `speed` through the water after `dt` seconds under
    /// `limits`, shifted by `current` (pass zero for velocities through the water).
    ///
    /// Speeds reachable: `[max(speed_min, speed - decel dt), min(speed_max, speed + accel dt)]`;
    /// when the vessel is outside its speed band and cannot return within `dt`, the interval
    /// collapses to the reachable speed nearest the band. Headings: within `yaw_rate_max dt`.
    pub fn from_limits(
        heading: f64,
        speed: f64,
        limits: &KinematicLimits,
        dt: f64,
        current: Vec2,
    ) -> Result<Self> {
        let speed = non_negative("speed", speed)?;
        let dt = non_negative("dt", dt)?;
        let smin = non_negative("speed_min", limits.speed_min)?;
        let smax = non_negative("speed_max", limits.speed_max)?;
        if smin > smax {
            return Err(GeometryError::InvalidRange {
                name: "speed_min, speed_max",
                reason: "speed_min must not exceed speed_max",
            });
        }
        let acc = non_negative("accel_max", limits.accel_max)?;
        let dec = non_negative("decel_max", limits.decel_max)?;
        let yaw = non_negative("yaw_rate_max", limits.yaw_rate_max)?;
        let (reach_lo, reach_hi) = ((speed - dec * dt).max(0.0), speed + acc * dt);
        let (mut lo, mut hi) = (reach_lo.max(smin), reach_hi.min(smax));
        if lo > hi {
            let s = if speed > smax { reach_lo } else { reach_hi };
            (lo, hi) = (s, s);
        }
        Self::new(current, heading, yaw * dt, lo, hi)
    }

    /// Velocity offset of the sector (the current, over ground).
    pub fn center(&self) -> Vec2 {
        self.center
    }
    /// Heading of the sector's middle (rad, counter-clockwise from east).
    pub fn heading(&self) -> f64 {
        self.heading
    }
    /// Heading half-range (rad, at most pi).
    pub fn half_width(&self) -> f64 {
        self.half_width
    }
    /// Speed bounds (m/s).
    pub fn speed_range(&self) -> (f64, f64) {
        (self.speed_lo, self.speed_hi)
    }
    /// Whether the sector is a full annulus (no heading limit).
    pub fn is_full_circle(&self) -> bool {
        self.half_width >= PI
    }

    /// The velocity at speed `s` and heading `heading + offset`.
    pub fn velocity(&self, speed: f64, offset: f64) -> Vec2 {
        // The axis turned by the offset: no sine of a large angle.
        let (so, co) = sin_cos(offset);
        let d = self.dir;
        self.center + Vec2::new(d.x * co - d.y * so, d.y * co + d.x * so) * speed
    }

    /// Whether `u` is admissible (within a relative tolerance of 1e-9).
    pub fn contains(&self, u: Vec2) -> bool {
        let w = u - self.center;
        let s = w.norm();
        let tol = ADMIT_TOL * (1.0 + self.speed_hi);
        if s < self.speed_lo - tol || s > self.speed_hi + tol {
            return false;
        }
        if self.is_full_circle() || s <= tol {
            return true;
        }
        let atol = -ADMIT_TOL * s;
        let ccw_of_right = det(self.right, w) >= atol;
        let cw_of_left = det(w, self.left) >= atol;
        if self.half_width <= PI / 2.0 {
            ccw_of_right && cw_of_left && w.dot(&self.dir) >= atol
        } else {
            ccw_of_right || cw_of_left
        }
    }

    /// The admissible velocity nearest `u`.
    pub fn project(&self, u: Vec2) -> Vec2 {
        if self.contains(u) {
            return u;
        }
        let w = u - self.center;
        let s = w.norm();
        if !self.is_full_circle() && s > 0.0 && self.speed_lo < self.speed_hi {
            // Within the heading limits the nearest point is radial, on the nearer speed arc
            // (`contains` failed, so the speed is outside the band); beyond them, on the
            // nearer heading-limit segment, since the nearest direction of the sector to one
            // outside it is an edge's.
            // Up to a right angle the two half-planes meet in the sector's wedge alone.
            let (of_right, of_left) = (det(self.right, w) >= 0.0, det(w, self.left) >= 0.0);
            let within = if self.half_width <= PI / 2.0 {
                of_right && of_left
            } else {
                of_right || of_left
            };
            if within {
                let radius = if s > self.speed_hi {
                    self.speed_hi
                } else {
                    self.speed_lo
                };
                return self.center + w * (radius / s);
            }
            let on_edge = |e: Vec2| self.center + e * w.dot(&e).clamp(self.speed_lo, self.speed_hi);
            let (a, b) = (on_edge(self.left), on_edge(self.right));
            return if (a - u).norm_squared() <= (b - u).norm_squared() {
                a
            } else {
                b
            };
        }
        // A full annulus, a single speed or the centre itself: the nearest of the boundary
        // pieces' feet.
        let (pieces, n) = self.boundary_pieces();
        let mut best = self.velocity(self.speed_lo, 0.0);
        let mut best_d = f64::INFINITY;
        for piece in &pieces[..n] {
            let q = piece.project(u);
            let d = (q - u).norm_squared();
            if d < best_d {
                (best, best_d) = (q, d);
            }
        }
        best
    }

    /// Maps two numbers in `[0, 1)` to a velocity uniformly distributed over the sector's area
    /// (the caller owns the randomness, so the crate needs no RNG).
    pub fn sample(&self, u1: f64, u2: f64) -> Vec2 {
        let (lo2, hi2) = (self.speed_lo * self.speed_lo, self.speed_hi * self.speed_hi);
        let s = (lo2 + u1.clamp(0.0, 1.0) * (hi2 - lo2)).sqrt();
        let offset = (2.0 * u2.clamp(0.0, 1.0) - 1.0) * self.half_width;
        self.velocity(s, offset)
    }

    /// `n_speed x n_heading` velocities on a regular grid covering the sector, boundary included.
    pub fn grid(&self, n_speed: usize, n_heading: usize) -> impl Iterator<Item = Vec2> + '_ {
        let ns = n_speed.max(1);
        let nh = n_heading.max(1);
        (0..ns).flat_map(move |i| {
            let fs = if ns == 1 {
                0.5
            } else {
                i as f64 / (ns - 1) as f64
            };
            let s = self.speed_lo + fs * (self.speed_hi - self.speed_lo);
            (0..nh).map(move |j| {
                let fh = if nh == 1 {
                    0.5
                } else {
                    j as f64 / (nh - 1) as f64
                };
                let offset = if self.is_full_circle() {
                    2.0 * PI * j as f64 / nh as f64
                } else {
                    (2.0 * fh - 1.0) * self.half_width
                };
                self.velocity(s, offset)
            })
        })
    }

    /// `n` points along the sector's boundary, in counter-clockwise order, for drawing.
    pub fn boundary(&self, n: usize) -> Vec<Vec2> {
        let n = n.max(8);
        let mut out = Vec::with_capacity(2 * n);
        let span = 2.0 * self.half_width;
        for k in 0..n {
            let off = -self.half_width + span * k as f64 / (n - 1) as f64;
            out.push(self.velocity(self.speed_hi, off));
        }
        for k in 0..n {
            let off = self.half_width - span * k as f64 / (n - 1) as f64;
            out.push(self.velocity(self.speed_lo, off));
        }
        out
    }

    /// Appends the sector's boundary pieces: speed arcs, heading-limit segments and corners.
    pub(crate) fn push_boundary(&self, out: &mut Vec<Primitive>) {
        let (pieces, n) = self.boundary_pieces();
        out.extend_from_slice(&pieces[..n]);
    }

    /// The boundary pieces in a fixed array (at most 9), so that projecting allocates nothing.
    fn boundary_pieces(&self) -> ([Primitive; 9], usize) {
        let mut out = [Primitive::Point(self.center); 9];
        let mut n = 0;
        let mut push = |p: Primitive| {
            out[n] = p;
            n += 1;
        };
        let full = self.is_full_circle();
        let cos_half = if full { -2.0 } else { self.cos_half };
        let corner = |s: f64, e: Vec2| self.center + e * s;
        for s in [self.speed_hi, self.speed_lo] {
            if s > 0.0 {
                push(Primitive::Arc {
                    center: self.center,
                    radius: s,
                    mid: self.dir,
                    cos_half,
                    ends: [corner(s, self.left), corner(s, self.right)],
                });
            }
            if self.speed_lo == self.speed_hi {
                break;
            }
        }
        if !full {
            for e in [self.left, self.right] {
                push(Primitive::Linear {
                    origin: corner(self.speed_lo, e),
                    dir: e,
                    t0: 0.0,
                    t1: self.speed_hi - self.speed_lo,
                });
                push(Primitive::Point(corner(self.speed_lo, e)));
                push(Primitive::Point(corner(self.speed_hi, e)));
            }
        }
        if self.speed_hi == 0.0 || (self.speed_lo == 0.0 && full) {
            push(Primitive::Point(self.center));
        }
        (out, n)
    }
}
