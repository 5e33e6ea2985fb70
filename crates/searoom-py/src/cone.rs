//! Collision cones (RCC, VO, IVO) and the velocity obstacles of eqs. 1-3 as Python classes, plus
//! batched membership.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use searoom_geometry::{Cone, ConeKind, VelocityObstacle};

use crate::convert::{Batch, V2, finite, row, vec_out};
use crate::error::{Error, Result, guard};

pub(crate) fn parse_kind(kind: &str) -> Result<ConeKind> {
    match kind {
        "vo" => Ok(ConeKind::Vo),
        "ivo" => Ok(ConeKind::Ivo),
        "hivo" => Ok(ConeKind::Hivo),
        _ => Err(Error::argument(format!(
            "`kind` must be 'vo', 'ivo' or 'hivo', got {kind:?}"
        ))),
    }
}

/// A collision cone in velocity space, possibly truncated at a time horizon.
///
/// Build one with Cone.rcc, Cone.vo or Cone.ivo. Velocities in m/s, positions in m, times in s;
/// x east, y north. Membership is strict: a velocity on a leg grazes at distance r and is allowed.
#[pyclass(frozen, name = "Cone", module = "searoom._native")]
#[derive(Clone, Copy)]
pub(crate) struct PyCone(pub(crate) Cone);

#[pymethods]
impl PyCone {
    /// Relative collision cone RCC: apex at the origin of relative-velocity space.
    #[staticmethod]
    #[pyo3(signature = (p, r, horizon = f64::INFINITY))]
    fn rcc(p: V2, r: f64, horizon: f64) -> Result<Self> {
        guard(|| Ok(Self(Cone::rcc(p.0, r, horizon)?)))
    }

    /// Velocity obstacle VO = ACC (eq. 1): the RCC shifted by the obstacle velocity v_o.
    #[staticmethod]
    #[pyo3(signature = (p, v_o, r, horizon = f64::INFINITY))]
    fn vo(p: V2, v_o: V2, r: f64, horizon: f64) -> Result<Self> {
        guard(|| Ok(Self(Cone::vo(p.0, v_o.0, r, horizon)?)))
    }

    /// Interactive (reciprocal) VO of eq. 2: apex (v_r + v_o) / 2; truncation at horizon cuts it
    /// where u - apex has time to collision 2 * horizon.
    #[staticmethod]
    #[pyo3(signature = (p, v_r, v_o, r, horizon = f64::INFINITY))]
    fn ivo(p: V2, v_r: V2, v_o: V2, r: f64, horizon: f64) -> Result<Self> {
        guard(|| Ok(Self(Cone::ivo(p.0, v_r.0, v_o.0, r, horizon)?)))
    }

    /// Apex (m/s).
    #[getter]
    fn apex<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, self.0.apex())
    }

    /// Relative position p = p_O - p_R the cone was built from (m).
    #[getter]
    fn relative_position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, self.0.relative_position())
    }

    /// Combined radius r = r_R + r_O (m).
    #[getter]
    fn radius(&self) -> f64 {
        self.0.radius()
    }

    /// Time horizon (s, inf when untruncated).
    #[getter]
    fn horizon(&self) -> f64 {
        self.0.horizon()
    }

    /// Unit direction of the left leg l_MO (counter-clockwise of the line of sight), or None
    /// when the discs overlap or nothing is forbidden.
    #[getter]
    fn left_leg<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.0.left_leg().map(|v| vec_out(py, v))
    }

    /// Unit direction of the right leg l_NO, or None.
    #[getter]
    fn right_leg<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.0.right_leg().map(|v| vec_out(py, v))
    }

    /// Half-angle asin(r / |p|) (rad), or None.
    #[getter]
    fn half_angle(&self) -> Option<f64> {
        self.0.half_angle()
    }

    /// The truncation disc (centre (m/s), radius (m/s)) of a truncated cone, or None.
    #[getter]
    fn cutoff<'py>(&self, py: Python<'py>) -> Option<(Bound<'py, PyArray1<f64>>, f64)> {
        self.0.cutoff().map(|(c, r)| (vec_out(py, c), r))
    }

    /// Whether the discs already overlap (the cone is then the half-plane of closing velocities).
    #[getter]
    fn is_overlap(&self) -> bool {
        self.0.is_overlap()
    }

    /// Whether own-ship velocity u (m/s) lies strictly inside the cone.
    fn contains(&self, u: V2) -> Result<bool> {
        guard(|| Ok(self.0.contains(finite("u", u.0)?)))
    }

    /// Time to collision (s) implied by own-ship velocity u, ignoring the horizon; inf when never.
    fn time_to_collision(&self, u: V2) -> Result<f64> {
        guard(|| Ok(self.0.time_to_collision(finite("u", u.0)?)))
    }

    fn __repr__(&self) -> String {
        let c = &self.0;
        format!(
            "Cone(apex=({:.6}, {:.6}), p=({:.6}, {:.6}), r={}, horizon={})",
            c.apex().x,
            c.apex().y,
            c.relative_position().x,
            c.relative_position().y,
            c.radius(),
            c.horizon()
        )
    }
}

/// The velocity obstacle one obstacle contributes: VO (eq. 1), IVO (eq. 2) or HIVO (eq. 3).
///
/// kind is 'vo', 'ivo' or 'hivo'; p = p_O - p_R (m); v_r, v_o own and obstacle velocity (m/s);
/// r = r_R + r_O (m); horizon (s, inf for no truncation). HIVO tests a velocity against the VO
/// when it crosses the line of sight relative to the current relative velocity and against the
/// IVO otherwise; it is not HRVO.
#[pyclass(frozen, name = "VelocityObstacle", module = "searoom._native")]
#[derive(Clone, Copy)]
pub(crate) struct PyVelocityObstacle(pub(crate) VelocityObstacle);

#[pymethods]
impl PyVelocityObstacle {
    #[new]
    #[pyo3(signature = (kind, p, v_r, v_o, r, horizon = f64::INFINITY))]
    fn new(kind: &str, p: V2, v_r: V2, v_o: V2, r: f64, horizon: f64) -> Result<Self> {
        guard(|| {
            let kind = parse_kind(kind)?;
            Ok(Self(VelocityObstacle::new(
                kind, p.0, v_r.0, v_o.0, r, horizon,
            )?))
        })
    }

    /// VO of eq. 1 (own velocity not needed).
    #[staticmethod]
    #[pyo3(signature = (p, v_o, r, horizon = f64::INFINITY))]
    fn vo(p: V2, v_o: V2, r: f64, horizon: f64) -> Result<Self> {
        guard(|| Ok(Self(VelocityObstacle::vo(p.0, v_o.0, r, horizon)?)))
    }

    /// IVO of eq. 2.
    #[staticmethod]
    #[pyo3(signature = (p, v_r, v_o, r, horizon = f64::INFINITY))]
    fn ivo(p: V2, v_r: V2, v_o: V2, r: f64, horizon: f64) -> Result<Self> {
        guard(|| Ok(Self(VelocityObstacle::ivo(p.0, v_r.0, v_o.0, r, horizon)?)))
    }

    /// HIVO of eq. 3.
    #[staticmethod]
    #[pyo3(signature = (p, v_r, v_o, r, horizon = f64::INFINITY))]
    fn hivo(p: V2, v_r: V2, v_o: V2, r: f64, horizon: f64) -> Result<Self> {
        guard(|| Ok(Self(VelocityObstacle::hivo(p.0, v_r.0, v_o.0, r, horizon)?)))
    }

    /// 'vo', 'ivo' or 'hivo'.
    #[getter]
    fn kind(&self) -> &'static str {
        self.0.kind().name()
    }

    /// The VO cone (for kinds 'vo' and 'hivo'), else None.
    #[getter]
    fn vo_cone(&self) -> Option<PyCone> {
        match self.0 {
            VelocityObstacle::Vo(c) => Some(PyCone(c)),
            VelocityObstacle::Hivo(h) => Some(PyCone(h.vo)),
            VelocityObstacle::Ivo(_) => None,
        }
    }

    /// The IVO cone (for kinds 'ivo' and 'hivo'), else None.
    #[getter]
    fn ivo_cone(&self) -> Option<PyCone> {
        match self.0 {
            VelocityObstacle::Ivo(c) => Some(PyCone(c)),
            VelocityObstacle::Hivo(h) => Some(PyCone(h.ivo())),
            VelocityObstacle::Vo(_) => None,
        }
    }

    /// The cones this obstacle is made of: one for 'vo' and 'ivo', (vo, ivo) for 'hivo'.
    #[getter]
    fn cones<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        match self.0 {
            VelocityObstacle::Vo(c) | VelocityObstacle::Ivo(c) => PyTuple::new(py, [PyCone(c)]),
            VelocityObstacle::Hivo(h) => PyTuple::new(py, [PyCone(h.vo), PyCone(h.ivo())]),
        }
    }

    /// The kind of cone eq. 3 tests u against ('vo' or 'ivo'); for 'vo' and 'ivo' the kind itself.
    fn selected(&self, u: V2) -> Result<&'static str> {
        guard(|| {
            Ok(match self.0 {
                VelocityObstacle::Hivo(h) => h.selected(finite("u", u.0)?).name(),
                other => other.kind().name(),
            })
        })
    }

    /// Whether own-ship velocity u (m/s) is forbidden (strict; eq. 3's tie goes to the VO).
    fn contains(&self, u: V2) -> Result<bool> {
        guard(|| Ok(self.0.contains(finite("u", u.0)?)))
    }

    /// Time to collision (s) of own-ship velocity u under this obstacle's assumption; inf when
    /// never.
    fn time_to_collision(&self, u: V2) -> Result<f64> {
        guard(|| Ok(self.0.time_to_collision(finite("u", u.0)?)))
    }

    fn __repr__(&self) -> String {
        let c = match self.0 {
            VelocityObstacle::Vo(c) | VelocityObstacle::Ivo(c) => c,
            VelocityObstacle::Hivo(h) => h.vo,
        };
        let p = c.relative_position();
        format!(
            "VelocityObstacle(kind='{}', p=({:.6}, {:.6}), r={}, horizon={})",
            self.0.kind().name(),
            p.x,
            p.y,
            c.radius(),
            c.horizon()
        )
    }
}

/// Row-wise membership: whether u[i] lies in the cone of `kind` built from p[i], v_r[i], v_o[i],
/// r[i], horizon[i]. u, p, v_r, v_o float64 (n, 2); r, horizon float64 (n,).
#[pyfunction]
#[allow(clippy::too_many_arguments)] // one argument per column of the batch
pub(crate) fn contains_batch<'py>(
    py: Python<'py>,
    kind: &str,
    u: &Bound<'py, PyAny>,
    p: &Bound<'py, PyAny>,
    v_r: &Bound<'py, PyAny>,
    v_o: &Bound<'py, PyAny>,
    r: &Bound<'py, PyAny>,
    horizon: &Bound<'py, PyAny>,
) -> Result<Bound<'py, PyArray1<bool>>> {
    guard(|| {
        let kind = parse_kind(kind)?;
        let ub = Batch::new(u, "u", Some(2))?;
        let pb = Batch::new(p, "p", Some(2))?;
        let vrb = Batch::new(v_r, "v_r", Some(2))?;
        let vob = Batch::new(v_o, "v_o", Some(2))?;
        let rb = Batch::new(r, "r", None)?;
        let hb = Batch::new(horizon, "horizon", None)?;
        let n = Batch::same_len(&[&ub, &pb, &vrb, &vob, &rb, &hb])?;
        let (us, ps, vrs, vos, rs, hs) = (
            ub.slice()?,
            pb.slice()?,
            vrb.slice()?,
            vob.slice()?,
            rb.slice()?,
            hb.slice()?,
        );
        let out = py.detach(|| {
            (0..n)
                .map(|i| {
                    let o = VelocityObstacle::new(
                        kind,
                        row(ps, i),
                        row(vrs, i),
                        row(vos, i),
                        rs[i],
                        hs[i],
                    )
                    .map_err(Error::at_row(i))?;
                    let u = finite("u", row(us, i)).map_err(Error::at_row(i))?;
                    Ok(o.contains(u))
                })
                .collect::<Result<Vec<bool>>>()
        })?;
        Ok(PyArray1::from_vec(py, out))
    })
}
