"""A picture of a finished episode for reports, from its episode log (`searoom.episode/1`).

``plot_episode_log(log)`` draws, in metres east/north with equal axes: the static obstacles,
own ship's goal, the track of every ship with start (circle) and end (square) markers, the
phases of own ship's encounter roles coloured along its track, and per traffic ship the
closest approach observed (both positions joined by a dotted line, labelled with the
distance). It needs matplotlib (in the ``train`` extra)::

    from searoom.plot import plot_episode_log

    fig, ax = plot_episode_log("runs/eval/episode_0003.json")
    fig.savefig("episode_0003.png", dpi=150)

Artists carry a ``gid`` naming what they show (``track-<id>``, ``start-<id>``, ``end-<id>``,
``encounter-<id>-<role>``, ``cpa-<id>``, ``cpa-label-<id>``, ``goal``, ``disc-<k>``,
``polygon-<k>``), so a figure can be inspected or restyled afterwards.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from searoom import _native
from searoom.exceptions import InvalidArgumentError

__all__ = ["ENCOUNTER_COLOURS", "SCHEMA", "plot_episode_log"]

SCHEMA = "searoom.episode/1"
"""The episode log schema this module reads."""

ENCOUNTER_COLOURS: dict[str, str] = {
    "head_on": "#c85a00",
    "crossing_give_way": "#c81414",
    "overtaking": "#8c1e78",
    "crossing_stand_on": "#1450c8",
    "overtaken": "#14a0c8",
}
"""Colour of each encounter role along own ship's track (give-way roles warm, stand-on cool,
as in the rendered frames)."""

_OWN = "#008c50"
_TRAFFIC = "#37415a"
_LAND = "#cdba8c"
_GOAL = "#e69600"


def plot_episode_log(log: Mapping[str, Any] | str | os.PathLike[str], ax: Any = None) -> Any:
    """Draws the episode log `log` (a dict, or the path of its JSON file) on `ax` (a
    matplotlib Axes; a new figure when None) and returns `(figure, axes)`.

    Raises `InvalidArgumentError` when the log is not a `searoom.episode/1` object (wrong
    `schema`, a missing or malformed field, an unknown encounter role, ship tracks of unequal
    lengths).
    """
    if isinstance(log, str | os.PathLike):
        with open(log, encoding="utf-8") as f:
            log = json.load(f)
    if not isinstance(log, Mapping):
        raise InvalidArgumentError(
            f"an episode log must be a dict or a path, got {type(log).__name__}"
        )
    if log.get("schema") != SCHEMA:
        raise InvalidArgumentError(f"episode log schema {log.get('schema')!r}: expected {SCHEMA!r}")
    ships = _field(log, "ships", list)
    if not ships:
        raise InvalidArgumentError("episode log: `ships` is empty")
    tracks = {}
    for k, ship in enumerate(ships):
        sid = _field(ship, "id", int, f"ships[{k}]")
        cols = {n: _floats(ship, n, f"ships[{k}]") for n in ("t", "x", "y")}
        if not len(cols["t"]) == len(cols["x"]) == len(cols["y"]):
            raise InvalidArgumentError(
                f"episode log: ships[{k}] has t, x, y of lengths "
                f"{len(cols['t'])}, {len(cols['x'])}, {len(cols['y'])}"
            )
        tracks[sid] = (ship.get("role", "traffic"), cols)

    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Polygon

    fig, ax = plt.subplots(figsize=(7, 7)) if ax is None else (ax.figure, ax)

    obstacles = log.get("obstacles") or {}
    for k, disc in enumerate(obstacles.get("discs") or []):
        x, y, r = _row(disc, 3, f"obstacles.discs[{k}]")
        ax.add_patch(Circle((x, y), r, facecolor=_LAND, edgecolor="#8c7a50", gid=f"disc-{k}"))
    for k, poly in enumerate(obstacles.get("polygons") or []):
        pts = np.array([_row(p, 2, f"obstacles.polygons[{k}]") for p in poly], dtype=float)
        ax.add_patch(Polygon(pts, facecolor=_LAND, edgecolor="#8c7a50", gid=f"polygon-{k}"))

    goal = log.get("goal")
    if goal:
        gx, gy, gr = (float(_field(goal, n, (int, float), "goal")) for n in ("x", "y", "radius"))
        ax.add_patch(
            Circle((gx, gy), gr, facecolor=_GOAL, alpha=0.3, edgecolor=_GOAL, ls="--", gid="goal")
        )
        ax.plot([gx], [gy], marker="*", ms=14, color=_GOAL, ls="none", label="goal")

    own_id = next((sid for sid, (role, _) in tracks.items() if role == "ego"), None)
    first_traffic = next((sid for sid in tracks if sid != own_id), None)
    for sid, (_, c) in tracks.items():
        own = sid == own_id
        colour = _OWN if own else _TRAFFIC
        label = "own ship" if own else "traffic" if sid == first_traffic else None
        ax.plot(
            c["x"],
            c["y"],
            color=colour,
            lw=2.0 if own else 1.2,
            label=label,
            gid=f"track-{sid}",
            zorder=3,
        )
        finite = np.flatnonzero(np.isfinite(c["x"]) & np.isfinite(c["y"]))
        if len(finite) == 0:
            continue
        first, last = finite[0], finite[-1]
        for k, marker, end in ((first, "o", "start"), (last, "s", "end")):
            ax.plot(
                [c["x"][k]],
                [c["y"][k]],
                marker=marker,
                color=colour,
                ls="none",
                gid=f"{end}-{sid}",
                zorder=4,
            )
        ax.annotate(
            str(sid),
            (c["x"][first], c["y"][first]),
            xytext=(4, 4),
            textcoords="offset points",
            fontsize=8,
            color=colour,
        )

    _draw_encounters(ax, log, tracks, own_id)
    _draw_cpa(ax, log)

    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.grid(True, lw=0.3, alpha=0.5)
    title = [str(log[k]) for k in ("scenario", "policy") if log.get(k)]
    if log.get("shield"):
        title.append(f"shield {log['shield']}")
    if log.get("seed") is not None:
        title.append(f"seed {log['seed']}")
    ax.set_title(", ".join(title))
    ax.legend(loc="best", fontsize=8)
    return fig, ax


def _draw_encounters(ax: Any, log: Mapping[str, Any], tracks: dict[int, Any], own_id: Any) -> None:
    encounters = log.get("encounters") or []
    if not encounters:
        return
    if own_id is None:
        raise InvalidArgumentError("episode log: encounters given but no ship has role 'ego'")
    known = set(_native.encounter_names()) - {"none"}
    own = tracks[own_id][1]
    labelled: set[str] = set()
    for k, e in enumerate(encounters):
        where = f"encounters[{k}]"
        role = _field(e, "role", str, where)
        if role not in known:
            raise InvalidArgumentError(
                f"episode log: {where}.role={role!r}: expected one of {sorted(known)}"
            )
        sid = _field(e, "ship_id", int, where)
        t0 = float(_field(e, "t_start", (int, float), where))
        t1 = float(_field(e, "t_end", (int, float), where))
        inside = (own["t"] >= t0) & (own["t"] <= t1)
        if not inside.any():
            continue
        # Only the phase: NaN outside it breaks the line there.
        x = np.where(inside, own["x"], np.nan)
        y = np.where(inside, own["y"], np.nan)
        label = role.replace("_", " ") if role not in labelled else None
        labelled.add(role)
        ax.plot(
            x,
            y,
            color=ENCOUNTER_COLOURS[role],
            lw=7,
            alpha=0.45,
            solid_capstyle="butt",
            label=label,
            gid=f"encounter-{sid}-{role}",
            zorder=2,
        )


def _draw_cpa(ax: Any, log: Mapping[str, Any]) -> None:
    for k, c in enumerate(log.get("cpa") or []):
        where = f"cpa[{k}]"
        sid = _field(c, "ship_id", int, where)
        ex, ey = _row(_field(c, "ego", list, where), 2, f"{where}.ego")
        sx, sy = _row(_field(c, "ship", list, where), 2, f"{where}.ship")
        d = c.get("distance")
        ax.plot(
            [ex, sx],
            [ey, sy],
            ls=":",
            color="#555555",
            marker="x",
            ms=6,
            lw=1.2,
            label="closest approach" if k == 0 else None,
            gid=f"cpa-{sid}",
            zorder=5,
        )
        text = "CPA ?" if d is None else f"CPA {float(d):.0f} m"
        ax.annotate(
            text,
            ((ex + sx) / 2, (ey + sy) / 2),
            xytext=(5, -10),
            textcoords="offset points",
            fontsize=8,
            color="#333333",
            gid=f"cpa-label-{sid}",
            bbox={"boxstyle": "round,pad=0.2", "fc": "white", "alpha": 0.75, "lw": 0},
        )


def _field(obj: Any, name: str, kind: Any, where: str = "") -> Any:
    path = f"{where}.{name}" if where else name
    if not isinstance(obj, Mapping) or name not in obj:
        raise InvalidArgumentError(f"episode log: `{path}` is missing")
    value = obj[name]
    if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
        raise InvalidArgumentError(f"episode log: `{path}` has type {type(value).__name__}")
    return value


def _floats(obj: Mapping[str, Any], name: str, where: str) -> np.ndarray:
    values = _field(obj, name, list, where)
    try:
        # null (a non-finite value in the log) becomes NaN.
        return np.array([np.nan if v is None else v for v in values], dtype=float)
    except (TypeError, ValueError):
        raise InvalidArgumentError(
            f"episode log: `{where}.{name}` must be a list of numbers"
        ) from None


def _row(value: Any, n: int, where: str) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        out = ()
    if len(out) != n:
        raise InvalidArgumentError(f"episode log: `{where}` must be {n} numbers")
    return out
