//! Collision cones in velocity space: the relative collision cone RCC, the velocity obstacle
//! VO = ACC (eq. 1), the interactive/reciprocal VO IVO (eq. 2) and the hybrid HIVO (eq. 3), each
//! optionally truncated at a time horizon.
//!
//! One [`Cone`] type carries all three shapes. A cone is the set of own-ship velocities `u` whose
//! relative velocity `w = scale * (u - apex)` brings the discs within `r` before the horizon:
//! VO has `apex = v_O, scale = 1`; IVO has `apex = (v_R + v_O) / 2, scale = 2`, since eq. 2 reads
//! `2 u - v_R - v_O in RCC`. Truncation at `tau` keeps the velocities with `ttc <= tau`; for the IVO
//! the cut-off therefore sits where `u - apex` has `ttc <= 2 tau`.
//!
//! Membership is strict: a velocity on a leg grazes at distance `r` and is allowed (up to a
//! rounding margin of `1e-12 (1 + |p|)` in distance). When the
//! discs already overlap, the cone becomes the half-plane of velocities that close the distance
//! (only separating or tangential relative motion is allowed); with `p = 0` nothing is forbidden.

mod obstacle;

use obstacle::check_inputs;
pub use obstacle::{Hivo, VelocityObstacle};

use crate::Vec2;
use crate::disc::{REL_SPEED_SQ_EPS, ttc_unchecked};
use crate::error::{Result, finite_vec, horizon as check_horizon, non_negative};
use crate::primitive::{Primitive, det, perp};

/// Distance tolerance of the selection's "forbidden" test, relative to `1 + |p|` (m per m).
pub(crate) const FORBID_TOL: f64 = 1e-9;

/// Relative tolerance on `|p|^2 / r^2 - 1` below which touching discs count as overlapping.
const TOUCH_TOL: f64 = 1e-12;

/// Distance tolerance of [`Cone::contains`], relative to `1 + |p|`: rounding only.
const CONTAINS_TOL: f64 = 1e-12;

/// Which of the paper's cones an obstacle contributes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ConeKind {
    /// The velocity obstacle VO = ACC of eq. 1: the obstacle keeps its velocity.
    Vo,
    /// The interactive (reciprocal) VO of eq. 2: the obstacle takes half the avoidance.
    Ivo,
    /// The hybrid of eq. 3: VO for velocities that cross the line of sight, IVO for the rest.
    Hivo,
}

impl ConeKind {
    /// Lower-case name (`"vo"`, `"ivo"`, `"hivo"`).
    pub fn name(self) -> &'static str {
        match self {
            ConeKind::Vo => "vo",
            ConeKind::Ivo => "ivo",
            ConeKind::Hivo => "hivo",
        }
    }
}

/// Which rounding margin a membership or TTC test uses.
#[derive(Debug, Clone, Copy)]
enum Margin {
    /// [`Cone::contains`]: rounding only.
    Contains,
    /// The selection's `forbids`: [`FORBID_TOL`].
    Forbids,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
    /// Nothing is forbidden at any horizon (`p = 0` or zero combined radius).
    Empty,
    /// Discs overlap: velocities with `(u - apex) . p > 0` close the distance.
    Overlap,
    /// Proper cone with unit legs; `tangent` is `sqrt(|p|^2 - r^2)`.
    Open {
        left: Vec2,
        right: Vec2,
        tangent: f64,
    },
}

/// A (possibly truncated) collision cone with its apex in absolute velocity space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cone {
    apex: Vec2,
    p: Vec2,
    r: f64,
    horizon: f64,
    scale: f64,
    shape: Shape,
    /// `|p|`.
    dist: f64,
    /// Squared distance below which [`Cone::contains`] reports penetration.
    floor_sq: f64,
    /// The same threshold less the selection's tolerance (never negative).
    forbid_sq: f64,
}

impl Cone {
    /// The relative collision cone RCC (apex at the origin of relative-velocity space).
    pub fn rcc(p: Vec2, r: f64, horizon: f64) -> Result<Self> {
        Self::build(Vec2::zeros(), p, r, horizon, 1.0)
    }

    /// VO = ACC = RCC shifted by the obstacle velocity `v_o` (eq. 1).
    pub fn vo(p: Vec2, v_o: Vec2, r: f64, horizon: f64) -> Result<Self> {
        Self::build(finite_vec("v_o", v_o)?, p, r, horizon, 1.0)
    }

    /// IVO of eq. 2: `{u | 2 u - v_r - v_o in RCC}`, apex `(v_r + v_o) / 2`.
    pub fn ivo(p: Vec2, v_r: Vec2, v_o: Vec2, r: f64, horizon: f64) -> Result<Self> {
        let apex = 0.5 * (finite_vec("v_r", v_r)? + finite_vec("v_o", v_o)?);
        Self::build(apex, p, r, horizon, 2.0)
    }

    fn build(apex: Vec2, p: Vec2, r: f64, horizon: f64, scale: f64) -> Result<Self> {
        let p = finite_vec("p", p)?;
        let r = non_negative("r", r)?;
        let horizon = check_horizon("horizon", horizon)?;
        Ok(Self::build_valid(apex, p, r, horizon, scale))
    }

    /// Whether velocity `u` lies in the VO of [`Cone::vo`]`(p, v_o, r, horizon)`, exactly as
    /// that cone's [`Cone::contains`] says, without building its legs (membership needs only
    /// the distance and the shape's kind): an observation asks this of every contact each step.
    pub fn vo_contains(p: Vec2, v_o: Vec2, r: f64, horizon: f64, u: Vec2) -> Result<bool> {
        check_inputs(p, v_o, v_o, r, horizon)?;
        finite_vec("u", u)?;
        Ok(Self::vo_contains_unchecked(p, v_o, r, horizon, u))
    }

    /// [`Cone::vo_contains`] for inputs the caller has checked (as for
    /// [`VelocityObstacle::push_unchecked`]); the answer for other inputs means nothing.
    #[inline]
    pub fn vo_contains_unchecked(p: Vec2, v_o: Vec2, r: f64, horizon: f64, u: Vec2) -> bool {
        Self::build_shape(v_o, p, r, horizon, 1.0, false).contains(u)
    }

    /// [`Cone::build`] on checked inputs.
    #[inline]
    fn build_valid(apex: Vec2, p: Vec2, r: f64, horizon: f64, scale: f64) -> Self {
        Self::build_shape(apex, p, r, horizon, scale, true)
    }

    /// [`Cone::build_valid`], with the legs of an open cone left zero unless `legs`.
    #[inline]
    fn build_shape(apex: Vec2, p: Vec2, r: f64, horizon: f64, scale: f64, legs: bool) -> Self {
        let d2 = p.norm_squared();
        let dist = d2.sqrt();
        // The shape depends on `p` and `r` only; a zero horizon empties the set but keeps the
        // geometry, so `time_to_collision` (which ignores the horizon) stays meaningful.
        let shape = if d2 == 0.0 || r == 0.0 {
            Shape::Empty
        } else if d2 <= r * r * (1.0 + TOUCH_TOL) {
            // Touching to rounding counts as overlap: a cone with a vanishing tangent is a
            // half-plane, and its distance margin would admit closing angles ~ sqrt(margin).
            Shape::Overlap
        } else if legs {
            let tangent = (d2 - r * r).sqrt();
            let left = Vec2::new(p.x * tangent - p.y * r, p.x * r + p.y * tangent) / d2;
            let right = Vec2::new(p.x * tangent + p.y * r, -p.x * r + p.y * tangent) / d2;
            Shape::Open {
                left,
                right,
                tangent,
            }
        } else {
            Shape::Open {
                left: Vec2::zeros(),
                right: Vec2::zeros(),
                tangent: 0.0,
            }
        };
        let floor = r.min(dist);
        // `contains` keeps a rounding-sized margin so that points computed on a leg count as
        // outside; the selection's margin is larger (its candidates come from intersections).
        let inside = (floor - CONTAINS_TOL * (1.0 + dist)).max(0.0);
        let forbid = (floor - FORBID_TOL * (1.0 + dist)).max(0.0);
        Self {
            apex,
            p,
            r,
            horizon,
            scale,
            shape,
            dist,
            floor_sq: inside * inside,
            forbid_sq: forbid * forbid,
        }
    }

    /// The same cone truncated at another horizon (s, `inf` for none).
    pub fn with_horizon(&self, horizon: f64) -> Result<Self> {
        let horizon = check_horizon("horizon", horizon)?;
        Ok(Self { horizon, ..*self })
    }

    /// The apex in velocity space (m/s).
    pub fn apex(&self) -> Vec2 {
        self.apex
    }

    /// Relative position `p_O - p_R` the cone was built from (m).
    pub fn relative_position(&self) -> Vec2 {
        self.p
    }

    /// Combined radius `r_OR` (m).
    pub fn radius(&self) -> f64 {
        self.r
    }

    /// Time horizon (s, `inf` when untruncated).
    pub fn horizon(&self) -> f64 {
        self.horizon
    }

    /// Unit direction of the left leg `l_MO` (counter-clockwise of the line of sight), if the cone
    /// is a proper cone (the discs do not overlap, `p != 0`, `r > 0`).
    pub fn left_leg(&self) -> Option<Vec2> {
        match self.shape {
            Shape::Open { left, .. } => Some(left),
            _ => None,
        }
    }

    /// Unit direction of the right leg `l_NO`, if the cone is a proper cone.
    pub fn right_leg(&self) -> Option<Vec2> {
        match self.shape {
            Shape::Open { right, .. } => Some(right),
            _ => None,
        }
    }

    /// Half-angle `asin(r / |p|)` (rad), if the cone is a proper cone.
    pub fn half_angle(&self) -> Option<f64> {
        match self.shape {
            Shape::Open { .. } => Some((self.r / self.dist).asin()),
            _ => None,
        }
    }

    /// Whether the discs already overlap (the cone is then a half-plane).
    pub fn is_overlap(&self) -> bool {
        self.shape == Shape::Overlap
    }

    /// Whether the cone forbids nothing (`p = 0`, `r = 0` or a zero horizon).
    pub fn is_empty(&self) -> bool {
        self.shape == Shape::Empty || self.horizon == 0.0
    }

    /// The truncation disc `(centre, radius)` in velocity space, for a truncated proper cone
    /// with a positive horizon. For the IVO it sits at horizon `2 tau` in `u - apex`.
    pub fn cutoff(&self) -> Option<(Vec2, f64)> {
        let k = self.reach();
        match self.shape {
            Shape::Open { .. } if k.is_finite() && k > 0.0 => {
                Some((self.apex + self.p / k, self.r / k))
            }
            _ => None,
        }
    }

    /// Horizon in the units of `u - apex` (the IVO's relative velocity is twice that).
    #[inline]
    fn reach(&self) -> f64 {
        self.scale * self.horizon
    }

    #[inline]
    fn threshold_sq(&self, m: Margin) -> f64 {
        match m {
            Margin::Contains => self.floor_sq,
            Margin::Forbids => self.forbid_sq,
        }
    }

    /// Whether `u` lies in the cone (strict: the boundary is allowed).
    pub fn contains(&self, u: Vec2) -> bool {
        self.penetrates(u, Margin::Contains)
    }

    #[inline]
    pub(crate) fn forbids(&self, u: Vec2) -> bool {
        self.penetrates(u, Margin::Forbids)
    }

    /// Whether the minimum distance over the horizon falls below the margin's threshold. Inlined
    /// `min_distance_within` on squares: the hot path of the selection.
    #[inline]
    fn penetrates(&self, u: Vec2, m: Margin) -> bool {
        if self.horizon == 0.0 {
            return false;
        }
        self.penetrates_at(u, m, self.reach())
    }

    /// [`Cone::penetrates`] at reach `reach` (horizon in units of `u - apex`, > 0).
    #[inline]
    fn penetrates_at(&self, u: Vec2, m: Margin, reach: f64) -> bool {
        if matches!(self.shape, Shape::Empty) {
            return false;
        }
        let w = u - self.apex;
        let b = self.p.dot(&w);
        if b <= 0.0 {
            return false; // not closing: the distance never drops below |p| >= floor
        }
        let a = w.norm_squared();
        if a <= REL_SPEED_SQ_EPS {
            return false;
        }
        if let Shape::Overlap = self.shape {
            // Closing at all is forbidden. A distance margin would let the closing rate grow
            // like the square root of the margin; compare the rate itself instead.
            let margin = match m {
                Margin::Contains => CONTAINS_TOL,
                Margin::Forbids => FORBID_TOL,
            };
            return b > margin * self.dist * (1.0 + w.x.abs() + w.y.abs());
        }
        let t = (b / a).min(reach);
        (self.p - t * w).norm_squared() < self.threshold_sq(m)
    }

    /// Lower bound on the distance from `q` to the forbidden set (0 when unsure), for pruning.
    pub(crate) fn distance_lower_bound(&self, q: Vec2) -> f64 {
        match self.shape {
            Shape::Empty => f64::INFINITY,
            _ if self.horizon == 0.0 => f64::INFINITY,
            Shape::Overlap => {
                // Half-plane (u - apex) . p > 0.
                let s = (q - self.apex).dot(&self.p) / self.dist;
                (-s).max(0.0)
            }
            Shape::Open { left, right, .. } => {
                let w = q - self.apex;
                let (dr, dl) = (det(right, w), det(w, left));
                // Distance to the untruncated cone (convex): 0 inside, else to the nearer leg;
                // the legs are unit vectors, so a perpendicular distance is a determinant.
                let to_cone = if dr > 0.0 && dl > 0.0 {
                    0.0
                } else {
                    let ray = |e: Vec2, perp: f64| {
                        if w.dot(&e) > 0.0 {
                            perp.abs()
                        } else {
                            w.norm()
                        }
                    };
                    ray(right, dr).min(ray(left, dl))
                };
                // Every forbidden `u - apex` is at least `(|p| - r) / reach` long (the square
                // root only when that bound can beat the cone's).
                let near = (self.dist - self.r) / self.reach();
                if near > to_cone {
                    to_cone.max(near - w.norm())
                } else {
                    to_cone
                }
            }
        }
    }

    /// Time (s) until the relative motion implied by `u` penetrates the cone's disc, ignoring
    /// the horizon: the disc TTC for a proper cone (in the IVO's own time scale), `0` for a
    /// closing velocity when the discs overlap, `inf` when never (always for `p = 0` or `r = 0`).
    ///
    /// A grazing velocity (on a leg) only touches the disc and gets `inf`, like
    /// [`Cone::contains`]; the free [`crate::time_to_collision`] reports the touching time. So
    /// `contains(u)` holds exactly when this is below the horizon (up to rounding).
    pub fn time_to_collision(&self, u: Vec2) -> f64 {
        self.ttc_below(u, Margin::Contains, self.r)
    }

    /// TTC at the selection's tolerance: `inf` unless [`Cone::forbids`] would flag the motion
    /// at an infinite horizon. With `exact`, the time the distance reaches `r` (for reports);
    /// otherwise the time it drops below the selection's threshold, so that `forbids(u)` at
    /// horizon `T` iff this is `< T` (what the infeasible fallback's bisection needs).
    #[inline]
    pub(crate) fn selection_ttc(&self, u: Vec2, exact: bool) -> f64 {
        let root = if exact { self.r } else { self.forbid_sq.sqrt() };
        self.ttc_below(u, Margin::Forbids, root)
    }

    #[inline]
    fn ttc_below(&self, u: Vec2, m: Margin, root_r: f64) -> f64 {
        if matches!(self.shape, Shape::Empty) {
            return f64::INFINITY;
        }
        let w = u - self.apex;
        let b = self.p.dot(&w);
        let a = w.norm_squared();
        if b <= 0.0 || a <= REL_SPEED_SQ_EPS {
            return f64::INFINITY;
        }
        if let Shape::Overlap = self.shape {
            // Same closing test as `penetrates` (any positive horizon).
            return if self.penetrates_at(u, m, f64::INFINITY) {
                0.0
            } else {
                f64::INFINITY
            };
        }
        // Distance at the closest approach (untruncated): penetrating at all?
        if (self.p - (b / a) * w).norm_squared() >= self.threshold_sq(m) {
            return f64::INFINITY;
        }
        ttc_unchecked(self.p, w, root_r) / self.scale
    }

    /// Appends the boundary pieces of the cone.
    pub(crate) fn push_boundary(&self, out: &mut Vec<Primitive>) {
        self.push_boundary_except(out, None);
    }

    /// Appends the boundary pieces, leaving out the left (`Some(true)`) or right leg and its
    /// end point.
    fn push_boundary_except(&self, out: &mut Vec<Primitive>, skip_left: Option<bool>) {
        let keep_left = skip_left != Some(true);
        let keep_right = skip_left != Some(false);
        if self.horizon == 0.0 {
            return;
        }
        match self.shape {
            Shape::Empty => {}
            Shape::Overlap => {
                let n = self.p / self.dist;
                out.push(Primitive::line(self.apex, perp(n)));
            }
            Shape::Open {
                left,
                right,
                tangent,
            } => {
                let k = self.reach();
                if k.is_finite() {
                    let tl = self.apex + left * (tangent / k);
                    let tr = self.apex + right * (tangent / k);
                    let d = self.dist;
                    out.push(Primitive::Arc {
                        center: self.apex + self.p / k,
                        radius: self.r / k,
                        mid: -self.p / d,
                        cos_half: self.r / d,
                        ends: [tl, tr],
                    });
                    if keep_left {
                        out.push(Primitive::ray(tl, left));
                        out.push(Primitive::Point(tl));
                    }
                    if keep_right {
                        out.push(Primitive::ray(tr, right));
                        out.push(Primitive::Point(tr));
                    }
                } else {
                    if keep_left {
                        out.push(Primitive::ray(self.apex, left));
                    }
                    if keep_right {
                        out.push(Primitive::ray(self.apex, right));
                    }
                    out.push(Primitive::Point(self.apex));
                }
            }
        }
    }
}
