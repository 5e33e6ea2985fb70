"""Encounter-by-encounter COLREG compliance: verdicts on Rules 8 and 13-17 per encounter.

The audit (native, ``searoom_sim::colreg::audit``) reads every ship's position, heading and
speed over an episode, finds each encounter of own ship with each target, holds the role
given at its onset, and judges own ship's conduct in it. Each verdict is a dict::

    {"ship_id": 3, "type": "crossing_give_way", "onset_t": 0.0, "end_t": 131.0,
     "end_reason": "passed" | "clear" | "collision" | "target_lost" | "record_end",
     "compliant": False,
     "checks": [{"name": "early", "rules": ["rule16"], "passed": False,
                 "reason": "substantial at t = 61.0 s (begun at t = 58.0 s), deadline ..."}, ...],
     "rules": [{"rule": "rule16", "verdict": "fail", "reasons": ["early: ..."]}, ...],
     "figures": {"tcpa_onset": 100.0, "passing_distance": 60.0, "min_range": 41.2, ...}}

Checks (their rules): ``no_collision`` (all), ``early`` (16), ``substantial`` (8, 16),
``well_clear`` (8; 13 when overtaking), ``starboard``, ``no_port_turn``, ``port_to_port``
(14, head-on), ``no_port_turn`` and ``astern`` (15, crossing give-way), ``kept_course``,
``kept_speed`` and ``no_port_turn_after_point`` (17, stand-on). Onset, the scales of the
passing distance and horizon, the deadline, the Rule 17 point and each default with its
source are documented with ``AUDIT_DEFAULTS`` below.

Entry points: `audit_log` (an episode log, ``searoom.episode/1``), `audit_path` (a log file
or a folder of them), `TrackRecorder` (a live episode, from ``env.state()`` dicts), and
`summarize` (shares of compliant encounters per type with Wilson intervals, and the most
common failures). The command line: ``searoom colregs LOG.json|DIR``.

Any ship can be the judged one: ``ship_id=`` (``--ship ID`` on the command line) judges that
ship's conduct against every other ship, own ship among them, e.g. a COLREG-reactive target's.
"""

from __future__ import annotations

import math
import os
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from searoom import _native
from searoom.episode_log import read_episode_log, validate_episode_log
from searoom.exceptions import InvalidArgumentError, MissingFileError

__all__ = [
    "AUDIT_DEFAULTS",
    "ENCOUNTER_TYPES",
    "TrackRecorder",
    "audit_log",
    "audit_path",
    "audit_tracks",
    "format_verdicts",
    "summarize",
]

#: Encounter types, as the verdicts name them.
ENCOUNTER_TYPES = (
    "head_on",
    "crossing_give_way",
    "crossing_stand_on",
    "overtaking",
    "overtaken",
)

#: The audit's thresholds and their defaults. A pair's passing distance is ``max(pass_lengths
#: * larger length, pass_time * faster speed)`` (centre to centre), its horizon ``max(horizon_min,
#: horizon_factor * d_pass / faster speed)``; onset is the first sample with ``0 < tcpa <=
#: horizon`` and ``dcpa <= d_pass``. Give-way action must reach ``min_alteration_deg`` (or a
#: speed cut of ``min_speed_cut``) before the unmanoeuvred TCPA has fallen to
#: ``early_fraction`` of its onset value (the deadline), with at most ``port_tolerance_deg``
#: to port in head-on and crossing encounters; the stand-on ship keeps its heading within
#: ``stand_on_course_deg`` and its speed within ``stand_on_speed`` until the Rule 17 point
#: (the first sample after the deadline with risk remaining). An encounter ends after
#: ``release_time`` clear. Calibrated from Woerner et al. (Autonomous Robots 2019; OCEANS
#: 2016) and the TUM CommonOcean rule monitor (20-degree manoeuvre, 10-degree stand-on
#: heading); no default is more lenient than the floors of 20 degrees or half speed, half the
#: TCPA, 10 degrees to port, 10 degrees and 20 % stand-on, and one hull length or 10 s of
#: travel passing distance.
AUDIT_DEFAULTS: dict[str, float] = _native.default_audit_config()


def _audit_config(config: Mapping[str, Any] | None) -> dict[str, float]:
    if config is None:
        return {}
    if not isinstance(config, Mapping):
        raise InvalidArgumentError(f"config: expected a dict, got {type(config).__name__}")
    for key, value in config.items():
        if key not in AUDIT_DEFAULTS:
            raise InvalidArgumentError(
                f"config.{key}: unknown field (known: {', '.join(AUDIT_DEFAULTS)})"
            )
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InvalidArgumentError(f"config.{key}: expected a number, got {value!r}")
        if not math.isfinite(value):
            raise InvalidArgumentError(f"config.{key}: must be finite, got {value!r}")
    return {k: float(v) for k, v in config.items()}


def audit_tracks(
    t: Any,
    x: Any,
    y: Any,
    heading: Any,
    speed: Any,
    lengths: Any,
    radii: Any,
    *,
    ship_ids: Sequence[int] | None = None,
    config: Mapping[str, Any] | None = None,
    ship: int = 0,
) -> list[dict[str, Any]]:
    """Verdicts of the encounters of ship `ship` (an index, default 0: own ship) with every
    other ship, from arrays: `t` (T,), `x`, `y`, `heading` (rad, counter-clockwise from east),
    `speed` (m/s through the water) of shape (ships, T), NaN where a ship is absent; `lengths`
    and `radii` (ships,). `ship_ids` name the ships in the verdicts (default: their
    indices)."""

    def arr(a: Any, ndim: int, name: str) -> np.ndarray:
        try:
            out = np.ascontiguousarray(a, dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise InvalidArgumentError(f"{name}: not an array of numbers ({e})") from None
        if out.ndim != ndim:
            raise InvalidArgumentError(f"{name}: expected {ndim} dimensions, got {out.ndim}")
        return out

    t = arr(t, 1, "t")
    arrays = [arr(a, 2, n) for a, n in ((x, "x"), (y, "y"), (heading, "heading"), (speed, "speed"))]
    lengths, radii = arr(lengths, 1, "lengths"), arr(radii, 1, "radii")
    ids = list(range(len(lengths))) if ship_ids is None else [int(i) for i in ship_ids]
    if isinstance(ship, bool) or not isinstance(ship, (int, np.integer)):
        raise InvalidArgumentError(f"ship: must be an int index, got {type(ship).__name__}")
    if not 0 <= ship < len(lengths):
        raise InvalidArgumentError(f"ship: index {ship} out of range for {len(lengths)} ships")
    if len(ids) != len(lengths):
        raise InvalidArgumentError(f"ship_ids: {len(ids)} ids for {len(lengths)} ships")
    if ship:
        # The judged ship first, the others in their order.
        order = [ship, *(i for i in range(len(lengths)) if i != ship)]
        if any(a.shape[0] != len(lengths) for a in arrays):
            raise InvalidArgumentError("x, y, heading, speed: one row per ship of lengths")
        arrays = [np.ascontiguousarray(a[order]) for a in arrays]
        lengths, radii = lengths[order], radii[order]
        ids = [ids[i] for i in order]
    verdicts = _native.audit_encounters(t, *arrays, lengths, radii, _audit_config(config))
    for v in verdicts:
        v["ship_id"] = ids[v.pop("target") + 1]
    return [{"ship_id": v.pop("ship_id"), **v} for v in verdicts]


def _collision_radius(length: float, beam: float) -> float:
    # The simulator's collision radius: the disc circumscribing the hull.
    return 0.5 * math.hypot(length, beam)


def _ship_index(ids: Sequence[int], ship_id: int | None) -> int:
    if ship_id is None:
        return 0
    if isinstance(ship_id, bool) or not isinstance(ship_id, (int, np.integer)):
        raise InvalidArgumentError(f"ship_id: must be an int, got {type(ship_id).__name__}")
    if ship_id not in ids:
        raise InvalidArgumentError(
            f"ship_id: no ship {ship_id} in the record (ids: {', '.join(map(str, ids))})"
        )
    return list(ids).index(ship_id)


def audit_log(
    log: Mapping[str, Any],
    config: Mapping[str, Any] | None = None,
    ship_id: int | None = None,
) -> list[dict[str, Any]]:
    """Verdicts of own ship's encounters in an episode log (validated first: a malformed log
    raises `searoom.episode_log.SchemaError` naming the field), or of ship `ship_id`'s (an id
    of the log's ships) with every other ship."""
    validate_episode_log(log)
    ships = log["ships"]
    ids = [s["id"] for s in ships]
    ship = _ship_index(ids, ship_id)

    def rows(key: str) -> np.ndarray:
        return np.array(
            [[np.nan if v is None else v for v in s[key]] for s in ships], dtype=np.float64
        )

    t = np.array(ships[0]["t"], dtype=np.float64)
    return audit_tracks(
        t,
        rows("x"),
        rows("y"),
        rows("heading"),
        rows("speed"),
        [s["length"] for s in ships],
        [_collision_radius(s["length"], s["beam"]) for s in ships],
        ship_ids=ids,
        config=config,
        ship=ship,
    )


def _log_files(path: Path) -> list[Path]:
    if path.is_dir():
        files = sorted(
            p for p in path.glob("*.json") if p.is_file() and not p.name.startswith("summary")
        )
        if not files:
            raise InvalidArgumentError(f"{path}: no episode logs (*.json) in this folder")
        return files
    if not path.exists():
        raise MissingFileError(f"{path}: no such file or folder")
    if not path.is_file():
        raise InvalidArgumentError(f"{path}: not a regular file")
    return [path]


def audit_path(
    path: str | os.PathLike[str],
    config: Mapping[str, Any] | None = None,
    ship_id: int | None = None,
) -> dict[str, list[dict[str, Any]]]:
    """Verdicts per log file: `path` is one episode log or a folder of them (``*.json``
    except ``summary*.json``); `ship_id` as for `audit_log`."""
    return {str(p): audit_log(read_episode_log(p), config, ship_id) for p in _log_files(Path(path))}


class TrackRecorder:
    """Records a live episode's ships from ``env.state()`` dicts and audits it.

    ``start(env.state())`` after the reset, ``add(env.state())`` after every step, then
    ``verdicts()``. Ships keep the order and ids of the state (own ship first).
    """

    def __init__(self, config: Mapping[str, Any] | None = None) -> None:
        _audit_config(config)  # rejects a bad config now, not at the end of the episode
        self._config = config
        self._t: list[float] = []
        self._rows: dict[str, list[np.ndarray]] = {k: [] for k in ("x", "y", "headings", "speeds")}
        self._first: Mapping[str, Any] | None = None

    def start(self, state: Mapping[str, Any]) -> None:
        self._first = state
        self._t = []
        self._rows = {k: [] for k in self._rows}
        self.add(state)

    def add(self, state: Mapping[str, Any]) -> None:
        if self._first is None:
            raise InvalidArgumentError("TrackRecorder.add: call start(state) first")
        self._t.append(float(state["time"]))
        for k, rows in self._rows.items():
            rows.append(np.array(state[k], dtype=np.float64))

    def verdicts(self, ship_id: int | None = None) -> list[dict[str, Any]]:
        """Own ship's verdicts, or ship `ship_id`'s (an id of the state's ships)."""
        if self._first is None:
            raise InvalidArgumentError("TrackRecorder.verdicts: nothing recorded")
        first = self._first
        ids = [int(i) for i in first["ids"]]
        lengths = np.asarray(first["lengths"], dtype=np.float64)
        stacked = {k: np.stack(v, axis=1) for k, v in self._rows.items()}  # (ships, T)
        return audit_tracks(
            np.asarray(self._t),
            stacked["x"],
            stacked["y"],
            stacked["headings"],
            stacked["speeds"],
            lengths,
            np.asarray(first["collision_radii"], dtype=np.float64),
            ship_ids=ids,
            config=self._config,
            ship=_ship_index(ids, ship_id),
        )


def _wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def summarize(verdicts: Iterable[Mapping[str, Any]], top: int = 5) -> dict[str, Any]:
    """Shares of compliant encounters per type and overall, each ``{"value", "lo", "hi", "n",
    "compliant"}`` (Wilson 95 % interval; value None with no encounter), and the `top` most
    common failed checks as ``[name, count]``."""
    verdicts = list(verdicts)

    def share(vs: list[Mapping[str, Any]]) -> dict[str, Any]:
        k = sum(bool(v["compliant"]) for v in vs)
        lo, hi = _wilson(k, len(vs))
        value = k / len(vs) if vs else None
        return {"value": value, "lo": lo, "hi": hi, "n": len(vs), "compliant": k}

    out: dict[str, Any] = {"overall": share(verdicts)}
    for kind in ENCOUNTER_TYPES:
        out[kind] = share([v for v in verdicts if v["type"] == kind])
    failures = Counter(
        f"{v['type']}: {c['name']}" for v in verdicts for c in v["checks"] if not c["passed"]
    )
    out["top_failures"] = [[name, n] for name, n in failures.most_common(top)]
    return out


def format_verdicts(verdicts: Sequence[Mapping[str, Any]]) -> str:
    """The verdicts as text, one block per encounter."""
    if not verdicts:
        return "no encounters"
    lines = []
    for v in verdicts:
        head = (
            f"ship {v['ship_id']}: {v['type']} t = {v['onset_t']:.1f}-{v['end_t']:.1f} s "
            f"({v['end_reason']}): {'COMPLIANT' if v['compliant'] else 'NOT COMPLIANT'}"
        )
        lines.append(head)
        for r in v["rules"]:
            if r["verdict"] == "not_applicable":
                continue
            lines.append(f"  {r['rule']}: {r['verdict']}")
            lines.extend(f"    - {reason}" for reason in r["reasons"])
    return "\n".join(lines)
