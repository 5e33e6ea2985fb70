"""Independent numpy oracles for the geometry, written from the definitions in the notes rather
than from the Rust code: the closest approach of a segment of relative motion, membership of the
VO / IVO / HIVO, and admissibility in a VCS."""

from __future__ import annotations

import numpy as np

# Slack for "outside the cone": the selection may sit this far inside a leg (m per m of |p|).
OUTSIDE_TOL = 1e-7


def min_distance(p, w, reach):
    """Smallest |p - t w| over t in [0, reach] (rows broadcast); reach may be inf."""
    p, w = np.asarray(p, float), np.asarray(w, float)
    a = np.einsum("...i,...i->...", w, w)
    b = np.einsum("...i,...i->...", p, w)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(a > 1e-18, b / a, 0.0)
    t = np.clip(t, 0.0, reach)
    return np.linalg.norm(p - t[..., None] * w, axis=-1)


def _cone_penetration(u, p, apex, scale, r, horizon):
    """How far (m) the motion implied by u dips below the allowed distance; > 0 means forbidden.

    The cone forbids closing within r before the horizon; when the discs already overlap it
    forbids any further closing (the allowed distance is the current one)."""
    u, p, apex = (np.asarray(x, float) for x in (u, p, apex))
    dist = np.linalg.norm(p, axis=-1)
    floor = np.minimum(r, dist)
    d = min_distance(p, u - apex, scale * horizon)
    pen = floor - d
    empty = (dist == 0) | (np.asarray(r) == 0) | (np.asarray(horizon) == 0)
    return np.where(empty, -np.inf, pen)


def _vo_ivo_penetrations(u, p, v_r, v_o, r, horizon):
    """Penetrations of u into the VO (apex v_o) and the IVO (apex (v_r + v_o) / 2, twice the
    reach) of one obstacle."""
    vo = _cone_penetration(u, p, v_o, 1.0, r, horizon)
    ivo = _cone_penetration(u, p, 0.5 * (v_r + v_o), 2.0, r, horizon)
    return vo, ivo


def _det(a, b):
    """The 2-D cross product a x b, row-wise: which side of a the vector b points to."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def penetration(kind, u, p, v_r, v_o, r, horizon, closure=True):
    """Penetration of u into the obstacle of `kind` (see _cone_penetration).

    For HIVO, eq. 3 tests u against the VO when ``det(p, u - v_o) det(p, v_r - v_o) <= 0`` and
    against the IVO otherwise. With ``closure``, a u within rounding of the line of sight is
    judged as the selection judges it, by the closure of eq. 3's feasible set: forbidden only if
    both cones forbid it."""
    u, p, v_r, v_o = (np.asarray(x, float) for x in (u, p, v_r, v_o))
    vo, ivo = _vo_ivo_penetrations(u, p, v_r, v_o, r, horizon)
    if kind == "vo":
        return vo
    if kind == "ivo":
        return ivo
    side = np.sign(_det(p, v_r - v_o))
    w = u - v_o
    s = _det(p, w) * side
    tol = 1e-9 * (1 + np.abs(w).sum(axis=-1)) * (1 + np.linalg.norm(p, axis=-1))
    if not closure:
        return np.where((side == 0) | (s <= 0), vo, ivo)
    return np.where((side == 0) | (s < -tol), vo, np.where(s > tol, ivo, np.minimum(vo, ivo)))


def outside(kind, u, p, v_r, v_o, r, horizon, tol=OUTSIDE_TOL):
    """u is outside the obstacle (allowing the selection's rounding slack)."""
    pen = penetration(kind, u, p, v_r, v_o, r, horizon)
    return pen <= tol * (1 + np.linalg.norm(np.asarray(p, float), axis=-1))


def admissible(u, vcs, tol=1e-7):
    """u lies in the annular sector of the VCS (independent of Vcs.contains)."""
    w = np.asarray(u, float) - vcs.center
    s = np.linalg.norm(w, axis=-1)
    ok = (s >= vcs.speed_lo - tol * (1 + vcs.speed_hi)) & (
        s <= vcs.speed_hi + tol * (1 + vcs.speed_hi)
    )
    if vcs.is_full_circle:
        return ok
    off = np.angle(np.exp(1j * (np.arctan2(w[..., 1], w[..., 0]) - vcs.heading)))
    return ok & ((np.abs(off) <= vcs.half_width + 1e-7) | (s <= tol * (1 + vcs.speed_hi)))


def clearly_outside(kind, u, p, v_r, v_o, r, horizon, margin=1e-6):
    """u is outside the obstacle by a margin (m per m of |p|), and for HIVO clearly on one side of
    the line of sight: a point the selection must count as feasible whatever its tolerances."""
    u, p, v_r, v_o = (np.asarray(x, float) for x in (u, p, v_r, v_o))
    scale = margin * (1 + np.linalg.norm(p, axis=-1))
    vo, ivo = (pen < -scale for pen in _vo_ivo_penetrations(u, p, v_r, v_o, r, horizon))
    if kind == "vo":
        return vo
    if kind == "ivo":
        return ivo
    side = np.sign(_det(p, v_r - v_o))
    s = _det(p, u - v_o) * side
    band = 1e-6 * (1 + np.abs(u - v_o).sum(axis=-1)) * (1 + np.linalg.norm(p, axis=-1))
    return np.where(side == 0, vo, np.where(s > band, ivo, np.where(s < -band, vo, False)))
