//! A velocity obstacle of any kind ([`VelocityObstacle`]) and the hybrid HIVO of eq. 3,
//! built on [`Cone`].

use super::{Cone, ConeKind, TOUCH_TOL};
use crate::Vec2;
use crate::error::{MAX_MAGNITUDE, Result, finite_vec, horizon as check_horizon, non_negative};
use crate::primitive::{Primitive, det};

/// The velocity obstacle an obstacle contributes to the selection, in one of the paper's forms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VelocityObstacle {
    /// Eq. 1.
    Vo(Cone),
    /// Eq. 2.
    Ivo(Cone),
    /// Eq. 3: both cones and the side of the line of sight own ship's relative velocity is on.
    Hivo(Hivo),
}

/// The hybrid interactive VO of eq. 3.
///
/// With `alpha = angle(p)`, `theta = angle(v_R - v_O)` and `theta_new = angle(u - v_O)`, a
/// candidate `u` is tested against the VO when `(theta_new - alpha) (theta - alpha) <= 0` (it
/// crosses to the other side of the line of sight, or lies on it) and against the IVO otherwise.
/// Angle differences are taken in `(-pi, pi]`, so the sign test is the sign of `det(p, .)`; the
/// line of sight is the whole line through `v_O` along `p` (also the half pointing away), and a
/// zero `v_R - v_O` has no side, which makes the HIVO the VO.
///
/// The feasible set `(IVO side minus IVO) u (VO side minus VO)` is not closed; membership
/// ([`VelocityObstacle::contains`]) follows eq. 3 strictly, while the selection works on its
/// closure, where a velocity on the line of sight is allowed if either cone allows it.
///
/// This is *not* HRVO (Snape et al. 2011): HRVO builds one cone from an RVO leg and a VO leg;
/// HIVO switches between the whole VO and the whole IVO, so its forbidden set is (nearly) a subset
/// of HRVO's. A velocity that HIVO allows through its IVO half is safe only if the other ship
/// reciprocates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hivo {
    /// The VO half (its apex is the obstacle velocity `v_O`).
    pub vo: Cone,
    /// Apex of the IVO half, `(v_R + v_O) / 2`; the IVO is the VO's shape there at scale 2,
    /// so only the apex is kept (the obstacle is half the size, and a shield builds one per
    /// contact per step).
    ivo_apex: Vec2,
    p_hat: Vec2,
    /// Sign of `det(p, v_R - v_O)`: +1 left of the line of sight, -1 right, 0 on it.
    side: f64,
}

/// The checks every constructor makes, in the order they report.
pub(super) fn check_inputs(p: Vec2, v_r: Vec2, v_o: Vec2, r: f64, horizon: f64) -> Result<()> {
    // One test for the common case (a shield builds a cone per contact per step): a sum of
    // magnitudes within the bound means every term is; any other goes through the checks one
    // by one, which name the bad input (or pass, when bounded terms merely add up beyond it).
    let sum = p.x.abs() + p.y.abs() + v_r.x.abs() + v_r.y.abs() + v_o.x.abs() + v_o.y.abs() + r;
    if sum <= MAX_MAGNITUDE
        && r >= 0.0
        && ((0.0..=MAX_MAGNITUDE).contains(&horizon) || horizon == f64::INFINITY)
    {
        return Ok(());
    }
    finite_vec("v_o", v_o)?;
    finite_vec("p", p)?;
    non_negative("r", r)?;
    check_horizon("horizon", horizon)?;
    finite_vec("v_r", v_r)?;
    Ok(())
}

impl Hivo {
    /// Builds the HIVO of an obstacle at relative position `p` with velocity `v_o`, for own ship
    /// moving at `v_r`.
    pub fn new(p: Vec2, v_r: Vec2, v_o: Vec2, r: f64, horizon: f64) -> Result<Self> {
        check_inputs(p, v_r, v_o, r, horizon)?;
        Ok(Self::new_valid(p, v_r, v_o, r, horizon))
    }

    #[inline]
    fn new_valid(p: Vec2, v_r: Vec2, v_o: Vec2, r: f64, horizon: f64) -> Self {
        let vo = Cone::build_valid(v_o, p, r, horizon, 1.0);
        let n = vo.dist;
        let p_hat = if n > 0.0 { p / n } else { Vec2::zeros() };
        let s = det(p_hat, v_r - v_o);
        let side = if s > 0.0 {
            1.0
        } else if s < 0.0 {
            -1.0
        } else {
            0.0
        };
        Self {
            vo,
            ivo_apex: 0.5 * (v_r + v_o),
            p_hat,
            side,
        }
    }

    /// The IVO half: the VO's shape (it depends on `p` and `r` only) at the IVO's apex and
    /// scale.
    #[inline]
    pub fn ivo(&self) -> Cone {
        Cone {
            apex: self.ivo_apex,
            scale: 2.0,
            ..self.vo
        }
    }

    /// The cone eq. 3 selects for candidate `u`.
    pub fn selected(&self, u: Vec2) -> ConeKind {
        if det(self.p_hat, u - self.vo.apex) * self.side > 0.0 {
            ConeKind::Ivo
        } else {
            ConeKind::Vo
        }
    }

    /// The cone of eq. 3 for `u`; on the line of sight (`<= 0`) it is the VO.
    #[inline]
    fn cone_for(&self, u: Vec2) -> Cone {
        if det(self.p_hat, u - self.vo.apex) * self.side > 0.0 {
            self.ivo()
        } else {
            self.vo
        }
    }

    /// The selection's test. Eq. 3 makes the feasible set `(IVO side \ IVO) u (VO side \ VO)`,
    /// which is not closed; the selection works on its closure, so on the line of sight (within
    /// a tolerance) a velocity is forbidden only when *both* cones forbid it. (Tying the line to
    /// one cone alone loses the nearest point whenever it is a limit from the other side.)
    #[inline]
    fn forbids(&self, u: Vec2) -> bool {
        let w = u - self.vo.apex;
        let s = det(self.p_hat, w) * self.side;
        let tol = 1e-9 * (1.0 + w.x.abs() + w.y.abs());
        if self.side == 0.0 || s < -tol {
            self.vo.forbids(u)
        } else if s > tol {
            self.ivo().forbids(u)
        } else {
            self.vo.forbids(u) && self.ivo().forbids(u)
        }
    }

    /// Selection TTC matching [`Hivo::forbids`]: on the line of sight the better of the cones.
    #[inline]
    fn closure_ttc(&self, u: Vec2, exact: bool) -> f64 {
        let w = u - self.vo.apex;
        let s = det(self.p_hat, w) * self.side;
        let tol = 1e-9 * (1.0 + w.x.abs() + w.y.abs());
        if self.side == 0.0 || s < -tol {
            self.vo.selection_ttc(u, exact)
        } else if s > tol {
            self.ivo().selection_ttc(u, exact)
        } else {
            self.vo
                .selection_ttc(u, exact)
                .max(self.ivo().selection_ttc(u, exact))
        }
    }

    /// The same HIVO with both cones truncated at another horizon.
    pub fn with_horizon(&self, horizon: f64) -> Result<Self> {
        Ok(Self {
            vo: self.vo.with_horizon(horizon)?,
            ..*self
        })
    }
}

impl VelocityObstacle {
    /// VO of eq. 1.
    pub fn vo(p: Vec2, v_o: Vec2, r: f64, horizon: f64) -> Result<Self> {
        Ok(Self::Vo(Cone::vo(p, v_o, r, horizon)?))
    }

    /// IVO of eq. 2.
    pub fn ivo(p: Vec2, v_r: Vec2, v_o: Vec2, r: f64, horizon: f64) -> Result<Self> {
        Ok(Self::Ivo(Cone::ivo(p, v_r, v_o, r, horizon)?))
    }

    /// HIVO of eq. 3.
    pub fn hivo(p: Vec2, v_r: Vec2, v_o: Vec2, r: f64, horizon: f64) -> Result<Self> {
        Ok(Self::Hivo(Hivo::new(p, v_r, v_o, r, horizon)?))
    }

    /// Builds the obstacle of the given kind.
    pub fn new(
        kind: ConeKind,
        p: Vec2,
        v_r: Vec2,
        v_o: Vec2,
        r: f64,
        horizon: f64,
    ) -> Result<Self> {
        match kind {
            ConeKind::Vo => Self::vo(p, v_o, r, horizon),
            ConeKind::Ivo => Self::ivo(p, v_r, v_o, r, horizon),
            ConeKind::Hivo => Self::hivo(p, v_r, v_o, r, horizon),
        }
    }

    /// [`VelocityObstacle::new`] written straight into `out`: the same obstacle, without moving
    /// a few hundred bytes through a `Result` (a shield builds one per contact per step). It
    /// checks every input for every kind (a VO's `v_r` too).
    pub fn push_new(
        out: &mut Vec<Self>,
        kind: ConeKind,
        p: Vec2,
        v_r: Vec2,
        v_o: Vec2,
        r: f64,
        horizon: f64,
    ) -> Result<()> {
        check_inputs(p, v_r, v_o, r, horizon)?;
        Self::push_unchecked(out, kind, p, v_r, v_o, r, horizon);
        Ok(())
    }

    /// [`VelocityObstacle::push_new`] for inputs the caller has checked: finite and of
    /// magnitude within a small multiple of [`MAX_MAGNITUDE`], `r` and `horizon` not negative
    /// (`horizon` may be infinite). For a shield, which checks its inputs once per step; the
    /// cone of other inputs means nothing.
    #[inline]
    pub fn push_unchecked(
        out: &mut Vec<Self>,
        kind: ConeKind,
        p: Vec2,
        v_r: Vec2,
        v_o: Vec2,
        r: f64,
        horizon: f64,
    ) {
        out.push(match kind {
            ConeKind::Vo => Self::Vo(Cone::build_valid(v_o, p, r, horizon, 1.0)),
            ConeKind::Ivo => Self::Ivo(Cone::build_valid(0.5 * (v_r + v_o), p, r, horizon, 2.0)),
            ConeKind::Hivo => Self::Hivo(Hivo::new_valid(p, v_r, v_o, r, horizon)),
        });
    }

    /// Whether the obstacle [`VelocityObstacle::new`] builds from the same inputs may forbid a
    /// velocity within `radius` of `center`, or bring a piece of its boundary near it. `false`
    /// only when it provably does neither, by a margin of `1e-6 (1 + radius + |center|_1 +
    /// |v_r|_1 + |v_o|_1)`: the selection drops such an obstacle anyway (it cannot reach a disc
    /// bounding the VCS), so a shield need not build it. This is the common case: a distant
    /// ship's cone is narrow, and the horizon puts its forbidden velocities far from its apex.
    /// Invalid inputs give `true`, which leaves their report to the constructor.
    ///
    /// A HIVO may reach the disc when either of its cones may (each is tested whole, both
    /// sides of the line of sight).
    ///
    /// The bound on the distance from `center` to a cone's forbidden set is the larger of two:
    /// - the untruncated cone's: with `w = center - apex`, `phi` the angle of `w` off `p` and
    ///   `theta = asin(r / |p|)` the half-angle, `|w| sin(phi - theta)` (exact when
    ///   `theta < phi < theta + pi/2`, below the distance to the apex beyond), which is
    ///   `(|det(p, w)| sqrt(|p|^2 - r^2) - (p . w) r) / |p|^2`; overlapping discs have the
    ///   half-plane `(u - apex) . p > 0` instead, which contains every narrower cone;
    /// - the horizon's: a forbidden `u` has `|u - apex| >= (|p| - r) / (scale horizon)`.
    #[allow(clippy::too_many_arguments)]
    pub fn may_reach(
        kind: ConeKind,
        p: Vec2,
        v_r: Vec2,
        v_o: Vec2,
        r: f64,
        horizon: f64,
        center: Vec2,
        radius: f64,
    ) -> bool {
        // One bounded sum of magnitudes for every input but the horizon (which may be
        // infinite); anything else may reach (the cone's checked constructor then says why).
        let sum = p.x.abs()
            + p.y.abs()
            + v_r.x.abs()
            + v_r.y.abs()
            + v_o.x.abs()
            + v_o.y.abs()
            + r
            + center.x.abs()
            + center.y.abs()
            + radius;
        if !(sum <= MAX_MAGNITUDE && r >= 0.0 && radius >= 0.0 && horizon >= 0.0) {
            return true;
        }
        Self::may_reach_unchecked(kind, p, v_r, v_o, r, horizon, center, radius)
    }

    /// [`VelocityObstacle::may_reach`] for inputs the caller has checked: finite, and `r`,
    /// `horizon` and `radius` not negative (`horizon` may be infinite). For a caller that
    /// validates its inputs once per step (a shield); the answer for other inputs means
    /// nothing.
    #[allow(clippy::too_many_arguments)]
    pub fn may_reach_unchecked(
        kind: ConeKind,
        p: Vec2,
        v_r: Vec2,
        v_o: Vec2,
        r: f64,
        horizon: f64,
        center: Vec2,
        radius: f64,
    ) -> bool {
        let d2 = p.norm_squared();
        if d2 == 0.0 || r == 0.0 || horizon == 0.0 {
            return false; // the cone's `Empty` shape, or a zero horizon: nothing is forbidden
        }
        let l1 = |u: Vec2| u.x.abs() + u.y.abs();
        // Covers both apexes: `|(v_r + v_o) / 2|_1 <= |v_r|_1 + |v_o|_1`.
        let slack = radius + 1e-6 * (1.0 + radius + l1(center) + l1(v_r) + l1(v_o));
        let dist = d2.sqrt();
        let ivo_apex = 0.5 * (v_r + v_o);
        // Twice the constructor's touching tolerance: a nearly touching pair takes the
        // half-plane, which is the weaker bound.
        if d2 <= r * r * (1.0 + 2.0 * TOUCH_TOL) {
            let behind = |apex: Vec2| -(center - apex).dot(&p) > slack * dist;
            return match kind {
                ConeKind::Vo => !behind(v_o),
                ConeKind::Ivo => !behind(ivo_apex),
                ConeKind::Hivo => !(behind(v_o) && behind(ivo_apex)),
            };
        }
        // `|center - apex| < near - slack`, without a square root. The cheaper bound goes
        // first: it alone rules out about half the cones a shield sees.
        let beyond_horizon = |apex: Vec2, scale: f64| {
            let m = (dist - r) / (scale * horizon) - slack;
            m > 0.0 && m * m > (center - apex).norm_squared()
        };
        let outside_cone = |apex: Vec2, tangent: f64| {
            let w = center - apex;
            det(p, w).abs() * tangent - p.dot(&w) * r > slack * d2
        };
        let tangent = || (d2 - r * r).sqrt();
        match kind {
            ConeKind::Vo => !(beyond_horizon(v_o, 1.0) || outside_cone(v_o, tangent())),
            ConeKind::Ivo => !(beyond_horizon(ivo_apex, 2.0) || outside_cone(ivo_apex, tangent())),
            ConeKind::Hivo => {
                let (vo_far, ivo_far) = (beyond_horizon(v_o, 1.0), beyond_horizon(ivo_apex, 2.0));
                if vo_far && ivo_far {
                    return false;
                }
                let t = tangent();
                !((vo_far || outside_cone(v_o, t)) && (ivo_far || outside_cone(ivo_apex, t)))
            }
        }
    }

    /// Which form this is.
    pub fn kind(&self) -> ConeKind {
        match self {
            Self::Vo(_) => ConeKind::Vo,
            Self::Ivo(_) => ConeKind::Ivo,
            Self::Hivo(_) => ConeKind::Hivo,
        }
    }

    /// Whether the own-ship velocity `u` is forbidden (strict; eq. 3's tie goes to the VO).
    pub fn contains(&self, u: Vec2) -> bool {
        match self {
            Self::Vo(c) | Self::Ivo(c) => c.contains(u),
            Self::Hivo(h) => h.cone_for(u).contains(u),
        }
    }

    /// The selection's test: forbidden by more than a small tolerance.
    #[inline]
    pub(crate) fn forbids(&self, u: Vec2) -> bool {
        match self {
            Self::Vo(c) | Self::Ivo(c) => c.forbids(u),
            Self::Hivo(h) => h.forbids(u),
        }
    }

    /// Time to collision of velocity `u` under this obstacle's assumption (s, `inf` when never).
    pub fn time_to_collision(&self, u: Vec2) -> f64 {
        match self {
            Self::Vo(c) | Self::Ivo(c) => c.time_to_collision(u),
            Self::Hivo(h) => h.cone_for(u).time_to_collision(u),
        }
    }

    /// The TTC the selection works with: [`VelocityObstacle::time_to_collision`] at the
    /// selection's tolerance, and on a HIVO's line of sight the better of the two cones (the
    /// closure of eq. 3).
    #[inline]
    pub(crate) fn selection_ttc(&self, u: Vec2, exact: bool) -> f64 {
        match self {
            Self::Vo(c) | Self::Ivo(c) => c.selection_ttc(u, exact),
            Self::Hivo(h) => h.closure_ttc(u, exact),
        }
    }

    /// The same obstacle truncated at another horizon (s, `inf` for none).
    pub fn with_horizon(&self, horizon: f64) -> Result<Self> {
        Ok(match self {
            Self::Vo(c) => Self::Vo(c.with_horizon(horizon)?),
            Self::Ivo(c) => Self::Ivo(c.with_horizon(horizon)?),
            Self::Hivo(h) => Self::Hivo(h.with_horizon(horizon)?),
        })
    }

    /// Lower bound on the distance from `q` to the forbidden set, for pruning.
    pub(crate) fn distance_lower_bound(&self, q: Vec2) -> f64 {
        match self {
            Self::Vo(c) | Self::Ivo(c) => c.distance_lower_bound(q),
            Self::Hivo(h) if h.side == 0.0 => h.vo.distance_lower_bound(q),
            Self::Hivo(h) => {
                h.vo.distance_lower_bound(q)
                    .min(h.ivo().distance_lower_bound(q))
            }
        }
    }

    pub(crate) fn push_boundary(&self, out: &mut Vec<Primitive>) {
        match self {
            Self::Vo(c) | Self::Ivo(c) => c.push_boundary(out),
            Self::Hivo(h) => {
                // The VO's leg on the IVO side bounds nothing there (eq. 3 uses the IVO).
                let skip = (h.side != 0.0).then_some(h.side > 0.0);
                h.vo.push_boundary_except(out, skip);
                if h.side != 0.0 {
                    h.ivo().push_boundary(out);
                    if h.p_hat != Vec2::zeros() {
                        out.push(Primitive::line(h.vo.apex, h.p_hat));
                    }
                }
            }
        }
    }
}
