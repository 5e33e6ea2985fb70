"""Episode logs: one JSON object per episode, schema ``searoom.episode/1``.

The schema is a stable contract (plots, notebooks and other tools read it); fields are only
ever added. Values are JSON numbers (non-finite floats are written as ``null``), positions in
metres east (x) and north (y), headings in radians counter-clockwise from east, times in
seconds.

.. code-block:: text

    {
      "schema": "searoom.episode/1",
      "dt": 1.0,                      # decision interval (s)
      "env_id": "searoom/Mixed-v0",   # or null
      "scenario": "head_on",          # family name, file path, or null
      "scenario_name": "...",         # optional
      "seed": 123,                    # episode seed
      "policy": "random",             # random | goal | vo | path of a model
      "shield": "hivo",               # off | vo | ivo | hivo
      "ships": [                      # own ship first, then traffic (env.state() order)
        {"id": 0, "role": "ego" | "traffic", "length": m, "beam": m,
         "t": [s...], "x": [m...], "y": [m...], "heading": [rad...],
         "speed": [m/s through the water...]}
      ],
      "obstacles": {"discs": [[x, y, r], ...], "polygons": [[[x, y], ...], ...]},
      "goal": {"x": m, "y": m, "radius": m},
      "steps": {                      # one entry per env step (t = (k+1) dt)
        "t": [...], "reward": [...], "cost": [...],
        "intervened": [bool...], "infeasible": [bool...], "rules_relaxed": [bool...],
        "commanded": [[vx, vy]...], "executed": [[vx, vy]...], "correction": [...],
        "min_ttc_after": [...], "goal_distance": [...],
        "max_inflation": [...],       # optional (m); absent in logs written before it
        "violations": {"rule14": [bool...], "rule15": [...], "rule16": [...], "rule17": [...]}
      },
      "cpa": [                        # per traffic ship: closest approach actually observed
        {"ship_id": 3, "t": s, "distance": m, "ego": [x, y], "ship": [x, y]}
      ],
      "encounters": [                 # phases of own ship's held role with each ship
        {"ship_id": 3, "role": "head_on" | "crossing_give_way" | "crossing_stand_on" |
                               "overtaking" | "overtaken", "t_start": s, "t_end": s}
      ],
      "outcome": {"terminated": bool, "truncated": bool, "collision": bool,
                  "goal_reached": bool, "out_of_bounds": bool, "steps": int,
                  "return": float, "min_distance": m, "min_dcpa": m}
    }

Meanings:

- ``ships[i].t`` starts at 0 (the reset state) and has one more sample than ``steps.t``;
  ``speed`` is through the water, ``commanded``/``executed`` are velocities over ground (m/s)
  before and after the shield, ``correction`` their distance.
- ``cpa[].distance`` and ``outcome.min_distance`` are surface gaps: centre distance minus both
  collision radii (negative on overlap); ``cpa`` is taken over the ship samples, ``min_distance``
  over the steps (``info["min_clearance"]``). ``outcome.min_dcpa`` is the smallest DCPA to an
  approaching ship over the episode (``info["min_dcpa"]``; null when none approached).
- ``encounters[].role`` uses ``searoom._native.encounter_names()``; a phase runs from the first
  sample holding the role to the last one (``t_end`` inclusive).
"""

from __future__ import annotations

import itertools
import json
import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from searoom import _native

_SHIELD_MODES = tuple(_native.shield_mode_names())

__all__ = [
    "ENCOUNTER_ROLES",
    "SCHEMA",
    "EpisodeRecorder",
    "SchemaError",
    "read_episode_log",
    "validate_episode_log",
    "write_episode_log",
]

SCHEMA = "searoom.episode/1"
ENCOUNTER_NAMES: tuple[str, ...] = tuple(_native.encounter_names())
ENCOUNTER_ROLES: tuple[str, ...] = ENCOUNTER_NAMES[1:]  # code 0 is "none"
RULES = ("rule14", "rule15", "rule16", "rule17")


class SchemaError(ValueError):
    """An episode log does not follow ``searoom.episode/1``; the message names the field."""


def _num(x: Any) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _nums(a: Any) -> list[float | None]:
    return [_num(v) for v in np.asarray(a, dtype=float).ravel()]


class EpisodeRecorder:
    """Collects one episode from `env.state()` dicts and step infos, then builds its log.

    `start(state)` after the reset, `add(state, reward, info)` after every step, `finish(...)`
    at the end; `log()` returns the JSON-ready dict.
    """

    def __init__(
        self,
        *,
        dt: float,
        env_id: str | None,
        scenario: str | None,
        seed: int,
        policy: str,
        shield: str,
        scenario_name: str | None = None,
    ) -> None:
        self.meta = {
            "schema": SCHEMA,
            "dt": float(dt),
            "env_id": env_id,
            "scenario": scenario,
            "seed": int(seed),
            "policy": policy,
            "shield": shield,
        }
        if scenario_name is not None:
            self.meta["scenario_name"] = scenario_name
        self._states: list[Mapping[str, Any]] = []
        self._steps: dict[str, list[Any]] = {
            k: []
            for k in (
                "t reward cost intervened infeasible rules_relaxed commanded executed "
                "correction min_ttc_after goal_distance max_inflation"
            ).split()
        }
        self._violations: dict[str, list[bool]] = {r: [] for r in RULES}
        self._outcome: dict[str, Any] | None = None

    def start(self, state: Mapping[str, Any]) -> None:
        self._states = [_copy_state(state)]

    def add(self, state: Mapping[str, Any], reward: float, info: Mapping[str, Any]) -> None:
        self._states.append(_copy_state(state))
        s, sh = self._steps, info["shield"]
        s["t"].append(float(info["time"]))
        s["reward"].append(float(reward))
        s["cost"].append(float(info["cost"]))
        for key in ("intervened", "infeasible", "rules_relaxed"):
            s[key].append(bool(sh[key]))
        s["commanded"].append(_nums(sh["commanded"]))
        s["executed"].append(_nums(sh["executed"]))
        s["correction"].append(_num(sh["correction"]))
        s["min_ttc_after"].append(_num(sh["min_ttc_after"]))
        s["goal_distance"].append(_num(info["goal_distance"]))
        s["max_inflation"].append(_num(sh["max_inflation"]))
        for r in RULES:
            self._violations[r].append(bool(info["violations"][r]))

    def finish(self, outcome: Mapping[str, Any]) -> None:
        self._outcome = dict(outcome)

    def log(self) -> dict[str, Any]:
        if not self._states or self._outcome is None:
            raise RuntimeError("EpisodeRecorder.log() needs start(), add() and finish() first")
        first = self._states[0]
        t = np.array([s["time"] for s in self._states], dtype=float)
        xs = np.stack([s["x"] for s in self._states])  # (T+1, ships)
        ys = np.stack([s["y"] for s in self._states])
        hs = np.stack([s["headings"] for s in self._states])
        vs = np.stack([s["speeds"] for s in self._states])
        enc = np.stack([s["encounters"] for s in self._states])
        radii = np.asarray(first["collision_radii"], dtype=float)
        ships = []
        for i, sid in enumerate(np.asarray(first["ids"])):
            ships.append(
                {
                    "id": int(sid),
                    "role": "ego" if i == 0 else "traffic",
                    "length": float(first["lengths"][i]),
                    "beam": float(first["beams"][i]),
                    "t": _nums(t),
                    "x": _nums(xs[:, i]),
                    "y": _nums(ys[:, i]),
                    "heading": _nums(hs[:, i]),
                    "speed": _nums(vs[:, i]),
                }
            )
        cpa, encounters = [], []
        for i in range(1, xs.shape[1]):
            gap = np.hypot(xs[:, i] - xs[:, 0], ys[:, i] - ys[:, 0]) - radii[i] - radii[0]
            k = int(np.argmin(gap))
            cpa.append(
                {
                    "ship_id": ships[i]["id"],
                    "t": float(t[k]),
                    "distance": float(gap[k]),
                    "ego": [float(xs[k, 0]), float(ys[k, 0])],
                    "ship": [float(xs[k, i]), float(ys[k, i])],
                }
            )
            encounters.extend(_phases(ships[i]["id"], enc[:, i], t))
        polygons = []
        starts = np.asarray(first["polygon_starts"], dtype=int)
        for a, b in itertools.pairwise(starts):
            px, py = first["polygon_x"][a:b], first["polygon_y"][a:b]
            polygons.append([[float(x), float(y)] for x, y in zip(px, py, strict=True)])
        discs = [
            [float(x), float(y), float(r)]
            for x, y, r in zip(first["disc_x"], first["disc_y"], first["disc_radii"], strict=True)
        ]
        goal = first["goal"]
        return {
            **self.meta,
            "ships": ships,
            "obstacles": {"discs": discs, "polygons": polygons},
            "goal": {
                "x": float(goal[0]),
                "y": float(goal[1]),
                "radius": float(first["goal_radius"]),
            },
            "steps": {**self._steps, "violations": self._violations},
            "cpa": cpa,
            "encounters": encounters,
            "outcome": {k: _json_value(v) for k, v in self._outcome.items()},
        }


def _copy_state(state: Mapping[str, Any]) -> dict[str, Any]:
    return {k: (np.array(v) if isinstance(v, np.ndarray) else v) for k, v in state.items()}


def _json_value(v: Any) -> Any:
    if isinstance(v, bool | np.bool_):
        return bool(v)
    if isinstance(v, int | np.integer):
        return int(v)
    if isinstance(v, float | np.floating):
        return _num(v)
    return v


def _phases(ship_id: int, codes: np.ndarray, t: np.ndarray) -> list[dict[str, Any]]:
    """Runs of the same non-zero encounter code."""
    out = []
    start = 0
    for k in range(1, len(codes) + 1):
        if k == len(codes) or codes[k] != codes[start]:
            if codes[start] != 0:
                out.append(
                    {
                        "ship_id": int(ship_id),
                        "role": ENCOUNTER_NAMES[int(codes[start])],
                        "t_start": float(t[start]),
                        "t_end": float(t[k - 1]),
                    }
                )
            start = k
    return out


def write_episode_log(log: Mapping[str, Any], path: str | os.PathLike[str]) -> None:
    """Validates `log` and writes it as JSON (non-finite floats as null)."""
    validate_episode_log(log)
    with open(path, "w", encoding="utf-8") as f:
        json.dump(log, f, allow_nan=False, separators=(",", ":"))


MAX_LOG_BYTES = 1 << 30
"""Largest episode log read (a 4000-step episode with 20 ships is about 10 MB)."""


def read_episode_log(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Reads and validates one episode log. A path that is not a regular file (a FIFO would
    block), a file beyond `MAX_LOG_BYTES`, or text that is not JSON raise `SchemaError`
    naming the path, before or instead of reading it."""
    name = os.fspath(path)
    if not os.path.isfile(path):
        what = "no such file" if not os.path.exists(path) else "not a regular file"
        raise SchemaError(f"episode log {name!r}: {what}")
    size = os.path.getsize(path)
    if size > MAX_LOG_BYTES:
        raise SchemaError(f"episode log {name!r}: {size} bytes, more than {MAX_LOG_BYTES}")
    try:
        with open(path, encoding="utf-8") as f:
            log = json.load(f)
    except (ValueError, RecursionError) as e:  # bad JSON or UTF-8, or nested too deeply
        raise SchemaError(f"episode log {name!r}: not JSON ({type(e).__name__}: {e})") from None
    validate_episode_log(log)
    return log


# Validation ------------------------------------------------------------------------------


def _fail(path: str, msg: str) -> None:
    raise SchemaError(f"episode log `{path}`: {msg}")


def _need(obj: Any, key: str, path: str) -> Any:
    if not isinstance(obj, Mapping) or key not in obj:
        _fail(f"{path}.{key}".lstrip("."), "missing")
    return obj[key]


def _is_num(v: Any, nullable: bool = True) -> bool:
    if v is None:
        return nullable
    return isinstance(v, int | float) and not isinstance(v, bool)


def _check_num(v: Any, path: str, nullable: bool = False) -> None:
    if not _is_num(v, nullable):
        _fail(path, f"expected a number{' or null' if nullable else ''}, got {v!r}")


def _check_list(v: Any, path: str, n: int | None, kind: str) -> None:
    if not isinstance(v, list):
        _fail(path, f"expected a list, got {type(v).__name__}")
    if n is not None and len(v) != n:
        _fail(path, f"expected {n} entries, got {len(v)}")
    for i, item in enumerate(v):
        ok = {
            "num": lambda x: _is_num(x),
            "bool": lambda x: isinstance(x, bool),
            "vec": lambda x: isinstance(x, list) and len(x) == 2 and all(map(_is_num, x)),
        }[kind](item)
        if not ok:
            _fail(f"{path}[{i}]", f"expected {kind}, got {item!r}")


def validate_episode_log(log: Any) -> None:
    """Raises `SchemaError` naming the first field of `log` that breaks the schema."""
    if not isinstance(log, Mapping):
        _fail("", f"expected an object, got {type(log).__name__}")
    if _need(log, "schema", "") != SCHEMA:
        _fail("schema", f"expected {SCHEMA!r}, got {log['schema']!r}")
    dt = _need(log, "dt", "")
    _check_num(dt, "dt")
    if not dt > 0:
        _fail("dt", "must be positive")
    for key in ("env_id", "scenario"):
        v = _need(log, key, "")
        if v is not None and not isinstance(v, str):
            _fail(key, "expected a string or null")
    seed = _need(log, "seed", "")
    if not isinstance(seed, int) or isinstance(seed, bool):
        _fail("seed", "expected an integer")
    for key in ("policy", "shield"):
        if not isinstance(_need(log, key, ""), str):
            _fail(key, "expected a string")
    if log["shield"] not in _SHIELD_MODES:
        _fail("shield", f"expected one of {', '.join(_SHIELD_MODES)}, got {log['shield']!r}")

    steps = _need(log, "steps", "")
    n_steps = len(_need(steps, "t", "steps"))
    ships = _need(log, "ships", "")
    if not isinstance(ships, list) or not ships:
        _fail("ships", "expected a non-empty list")
    for i, ship in enumerate(ships):
        p = f"ships[{i}]"
        if not isinstance(_need(ship, "id", p), int):
            _fail(f"{p}.id", "expected an integer")
        role = _need(ship, "role", p)
        if role != ("ego" if i == 0 else "traffic"):
            _fail(f"{p}.role", f"expected {'ego' if i == 0 else 'traffic'}, got {role!r}")
        for key in ("length", "beam"):
            _check_num(_need(ship, key, p), f"{p}.{key}")
        for key in ("t", "x", "y", "heading", "speed"):
            _check_list(_need(ship, key, p), f"{p}.{key}", n_steps + 1, "num")
        if ship["t"] and ship["t"][0] != 0:
            _fail(f"{p}.t[0]", "the first sample is the reset state, t = 0")

    obstacles = _need(log, "obstacles", "")
    for i, d in enumerate(_need(obstacles, "discs", "obstacles")):
        if not (isinstance(d, list) and len(d) == 3 and all(map(_is_num, d))):
            _fail(f"obstacles.discs[{i}]", "expected [x, y, r]")
    for i, poly in enumerate(_need(obstacles, "polygons", "obstacles")):
        _check_list(poly, f"obstacles.polygons[{i}]", None, "vec")
    goal = _need(log, "goal", "")
    for key in ("x", "y", "radius"):
        _check_num(_need(goal, key, "goal"), f"goal.{key}")

    for key in ("t", "reward", "cost", "correction", "min_ttc_after", "goal_distance"):
        _check_list(_need(steps, key, "steps"), f"steps.{key}", n_steps, "num")
    if "max_inflation" in steps:
        _check_list(steps["max_inflation"], "steps.max_inflation", n_steps, "num")
    for key in ("intervened", "infeasible", "rules_relaxed"):
        _check_list(_need(steps, key, "steps"), f"steps.{key}", n_steps, "bool")
    for key in ("commanded", "executed"):
        _check_list(_need(steps, key, "steps"), f"steps.{key}", n_steps, "vec")
    violations = _need(steps, "violations", "steps")
    for r in RULES:
        _check_list(
            _need(violations, r, "steps.violations"), f"steps.violations.{r}", n_steps, "bool"
        )

    ids = {s["id"] for s in ships[1:]}
    for i, c in enumerate(_need(log, "cpa", "")):
        p = f"cpa[{i}]"
        if _need(c, "ship_id", p) not in ids:
            _fail(f"{p}.ship_id", "not a traffic ship id")
        for key in ("t", "distance"):
            _check_num(_need(c, key, p), f"{p}.{key}", nullable=True)
        _check_list([_need(c, "ego", p), _need(c, "ship", p)], p, 2, "vec")
    for i, e in enumerate(_need(log, "encounters", "")):
        p = f"encounters[{i}]"
        if _need(e, "ship_id", p) not in ids:
            _fail(f"{p}.ship_id", "not a traffic ship id")
        if _need(e, "role", p) not in ENCOUNTER_ROLES:
            _fail(f"{p}.role", f"expected one of {ENCOUNTER_ROLES}, got {e['role']!r}")
        _check_num(_need(e, "t_start", p), f"{p}.t_start")
        _check_num(_need(e, "t_end", p), f"{p}.t_end")
        if e["t_end"] < e["t_start"]:
            _fail(f"{p}.t_end", "before t_start")

    outcome = _need(log, "outcome", "")
    for key in ("terminated", "truncated", "collision", "goal_reached", "out_of_bounds"):
        if not isinstance(_need(outcome, key, "outcome"), bool):
            _fail(f"outcome.{key}", "expected a bool")
    if _need(outcome, "steps", "outcome") != n_steps:
        _fail("outcome.steps", f"expected {n_steps} (the length of steps.t)")
    for key in ("return", "min_distance", "min_dcpa"):
        _check_num(_need(outcome, key, "outcome"), f"outcome.{key}", nullable=True)
