"""Batched rollouts: the episodes of a case run together, and the whole evaluation of
policies over cases.

Episodes run in batches through ``gymnasium.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point")``: the policy acts on the whole observation batch and
metrics accumulate with numpy over the batch axis. Episode ``i`` of a batch is seeded with
``seeds[i]`` and runs until its first end; sub-environments that finished early keep
stepping (their results are masked) until the batch is done. The metrics of an episode are
those of `searoom.evaluation` (its docstring lists them).
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from searoom import colregs
from searoom.env import SearoomEnv
from searoom.episode_log import RULES, EpisodeRecorder
from searoom.evaluation.suite import Case
from searoom.exceptions import InvalidArgumentError
from searoom.policies import BUILTIN_POLICIES, Policy, load_policy

__all__ = [
    "MAX_BATCH",
    "RECORD_BATCH",
    "EpisodeResult",
    "check_case",
    "evaluate",
    "load_policies",
    "parse_policy_spec",
    "policy_label",
    "run_episodes",
    "video_available",
]

MAX_BATCH = 256
"""Episodes stepped together in one batch at most (a run of more is split; an episode is the
same in any batch)."""
RECORD_BATCH = 32
"""Recorded episodes per batch: each log holds up to about a megabyte until it is written."""


@dataclass
class EpisodeResult:
    """One episode's metrics (see the module docstring), its log and video frames if asked."""

    policy: str
    family: str
    seed: int
    metrics: dict[str, float | bool | int | None]
    log: dict[str, Any] | None = None
    frames: list[np.ndarray] = field(default_factory=list)
    encounters: list[dict[str, Any]] = field(default_factory=list)
    scenario: str | None = None  # the family name or the scenario file it ran


def _get(info: Mapping[str, Any], *path: str) -> np.ndarray:
    for key in path:
        info = info[key]
    return np.asarray(info)


def _info_at(info: Mapping[str, Any], i: int) -> dict[str, Any]:
    """Sub-environment `i`'s info dict out of the vector env's dict of arrays."""
    out: dict[str, Any] = {}
    for key, value in info.items():
        if key.startswith("_"):
            continue
        out[key] = _info_at(value, i) if isinstance(value, Mapping) else value[i]
    return out


def video_available() -> bool:
    """Whether this build renders frames (`render_mode="rgb_array"`) and writes videos."""
    try:
        from searoom import render
    except ImportError:
        return False
    return "rgb_array" in SearoomEnv.metadata.get("render_modes", []) and hasattr(
        render, "write_video"
    )


def run_episodes(
    case: Case,
    policy: Policy,
    *,
    label: str | None = None,
    record: bool = False,
    video: bool = False,
    audit: bool = True,
) -> list[EpisodeResult]:
    """Runs one episode per seed of `case`, in batches of at most `MAX_BATCH` episodes
    (`RECORD_BATCH` with `record`); `record` builds episode logs, `video` keeps rendered
    frames (needs `video_available()`), `audit` judges every encounter (`searoom.colregs`).
    An episode is the same in any batch."""
    if video and not video_available():
        raise InvalidArgumentError(
            "--video is not available: this build of searoom has no rgb_array render mode "
            "and no searoom.render.write_video"
        )
    size = RECORD_BATCH if record or video else MAX_BATCH
    results: list[EpisodeResult] = []
    for first in range(0, len(case.seeds), size):
        part = Case(
            case.family,
            case.env_id,
            case.env_kwargs,
            case.seeds[first : first + size],
            case.scenario,
        )
        results += _run_batch(part, policy, label=label, record=record, video=video, audit=audit)
    return results


def check_case(case: Case, policy: Policy) -> None:
    """Builds and resets the first environment of `case` as `policy` runs it, so a bad
    scenario file or argument is rejected before a command starts writing."""
    try:
        env = gym.make(case.env_id, **{**case.env_kwargs, **policy.env_kwargs})
        try:
            env.reset(seed=int(case.seeds[0]))
        finally:
            env.close()
    except InvalidArgumentError as e:
        if case.scenario is None or not os.path.isfile(case.scenario):
            raise
        # A folder of files: say which one.
        raise InvalidArgumentError(f"scenario file {case.scenario}: {e}") from None


def _run_batch(
    case: Case,
    policy: Policy,
    *,
    label: str | None,
    record: bool,
    video: bool,
    audit: bool,
) -> list[EpisodeResult]:
    kwargs = {**case.env_kwargs, **policy.env_kwargs}
    if video:
        kwargs["render_mode"] = "rgb_array"
    shield = kwargs.get("shield", "hivo")
    seeds = np.asarray(case.seeds, dtype=np.uint64)
    n = len(seeds)
    # With a render mode the entry point gives a synchronous batch of rendering environments
    # (the native batch does not render): the same episodes, step for step.
    envs = gym.make_vec(case.env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    try:
        obs, _ = envs.reset(seed=[int(s) for s in seeds])
        states = envs.call("state")
        start = np.array([[s["x"][0], s["y"][0]] for s in states])
        goal = np.array([s["goal"] for s in states])
        goal_radius = np.array([s["goal_radius"] for s in states])
        # own_speed (observation entry 0) is speed / speed_max, so this is the top speed.
        v0 = np.array([s["speeds"][0] for s in states])
        v_top = np.where(obs[:, 0] > 0, v0 / np.maximum(obs[:, 0], 1e-9), np.nan)
        straight = np.maximum(np.hypot(*(goal - start).T) - goal_radius, 1e-9)
        recorders: list[EpisodeRecorder] = []
        frames: list[list[np.ndarray]] = [[] for _ in range(n)]
        if record:
            for i in range(n):
                rec = EpisodeRecorder(
                    dt=1.0,
                    env_id=case.env_id,
                    scenario=case.scenario,
                    seed=int(seeds[i]),
                    policy=policy.name,
                    shield=shield,
                )
                rec.start(states[i])
                recorders.append(rec)
        tracks = [colregs.TrackRecorder() for _ in range(n)] if audit else []
        for i, tr in enumerate(tracks):
            tr.start(states[i])
        if video:
            for i, frame in enumerate(envs.call("render")):
                frames[i].append(np.asarray(frame))

        active = np.ones(n, bool)
        ret = np.zeros(n)
        steps = np.zeros(n, np.int64)
        zeros = {
            k: np.zeros(n, bool)
            for k in (
                "collision",
                "near_miss",
                "goal",
                "out_of_bounds",
                "timeout",
                "terminated",
                *RULES,
            )
        }
        flags = dict(zeros)
        min_dist = np.full(n, np.inf)
        min_dcpa = np.full(n, np.inf)
        n_intervened = np.zeros(n)
        n_infeasible = np.zeros(n)
        path = np.zeros(n)
        dt = np.ones(n)
        k = 0
        while active.any():
            actions = policy.act(obs, seeds, k)
            obs, reward, terminated, truncated, info = envs.step(actions)
            a = active
            ret[a] += reward[a]
            steps[a] += 1
            flags["collision"][a] |= _get(info, "collision")[a]
            flags["near_miss"][a] |= _get(info, "near_miss")[a]
            for r in RULES:
                flags[r][a] |= _get(info, "violations", r)[a]
            min_dist[a] = np.minimum(min_dist[a], _get(info, "min_clearance")[a])
            min_dcpa[a] = np.minimum(min_dcpa[a], _get(info, "min_dcpa")[a])
            n_intervened[a] += _get(info, "shield", "intervened")[a]
            n_infeasible[a] += _get(info, "shield", "infeasible")[a]
            executed = _get(info, "shield", "executed")
            dt[a] = (_get(info, "time") / np.maximum(_get(info, "step"), 1))[a]
            path[a] += np.hypot(executed[a, 0], executed[a, 1]) * dt[a]
            if record or video or audit:
                live = np.flatnonzero(a)
                if record or audit:
                    states = envs.call("state")
                for i in live:
                    if record:
                        recorders[i].add(states[i], float(reward[i]), _info_at(info, i))
                    if audit:
                        tracks[i].add(states[i])
                if video:
                    rendered = envs.call("render")
                    for i in live:
                        frames[i].append(np.asarray(rendered[i]))
            done = a & (terminated | truncated)
            flags["goal"][done] = _get(info, "goal_reached")[done]
            flags["out_of_bounds"][done] = _get(info, "out_of_bounds")[done]
            flags["timeout"][done] = truncated[done]
            flags["terminated"][done] = terminated[done]
            active = a & ~done
            k += 1
    finally:
        envs.close()

    results = []
    t_straight = straight / v_top
    for i in range(n):
        goal_i = bool(flags["goal"][i])
        m: dict[str, Any] = {key: bool(flags[key][i]) for key in zeros}
        m.update(
            steps=int(steps[i]),
            time=float(steps[i] * dt[i]),
            min_distance=_finite(min_dist[i]),
            min_dcpa=_finite(min_dcpa[i]),
            path_ratio=float(path[i] / straight[i]) if goal_i else None,
            time_ratio=_finite(steps[i] * dt[i] / t_straight[i]) if goal_i else None,
            intervened=float(n_intervened[i] / steps[i]),
            infeasible=float(n_infeasible[i] / steps[i]),
            **{"return": float(ret[i])},
        )
        log = None
        if record:
            rec = recorders[i]
            rec.meta["dt"] = float(dt[i])
            rec.finish(
                {
                    "terminated": m["terminated"],
                    "truncated": m["timeout"],
                    "collision": m["collision"],
                    "goal_reached": goal_i,
                    "out_of_bounds": m["out_of_bounds"],
                    "steps": m["steps"],
                    "return": m["return"],
                    "min_distance": m["min_distance"],
                    "min_dcpa": m["min_dcpa"],
                }
            )
            log = rec.log()
        result = EpisodeResult(label or policy.name, case.family, int(seeds[i]), m, log, frames[i])
        result.scenario = case.scenario
        if audit:
            result.encounters = tracks[i].verdicts()
        results.append(result)
    return results


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


# The whole evaluation ----------------------------------------------------------------------


def parse_policy_spec(spec: str, shield: str | None = None) -> tuple[str, str | None]:
    """``NAME_OR_MODEL[@SHIELD]`` into (name, shield); the suffix wins over `shield`."""
    if "@" in spec:
        name, _, mode = spec.rpartition("@")
        return name, mode
    return spec, shield


def policy_label(name: str, policy: Policy) -> str:
    """``NAME@SHIELD``; a model is named by its run folder (or file stem)."""
    if name not in BUILTIN_POLICIES:
        path = Path(name)
        name = path.parent.name if path.stem == "model" and path.parent.name else path.stem
    return f"{name}@{policy.shield_name or policy.env_kwargs.get('shield', 'hivo')}"


def load_policies(
    specs: Sequence[str], *, shield: str | None = None, vecnormalize: str | None = None
) -> list[tuple[str, Policy]]:
    """(label, policy) of every ``NAME[@SHIELD]`` spec. Two specs of one label are rejected:
    their episodes would merge into one row (a narrower interval from duplicated data)."""
    if not specs:
        raise InvalidArgumentError("policies: none given")
    models = [s for s in specs if parse_policy_spec(s)[0] not in BUILTIN_POLICIES]
    if vecnormalize is not None and len(models) != 1:
        raise InvalidArgumentError(
            f"--vecnormalize {vecnormalize}: one model's statistics, but {len(models)} model "
            "policies are given; put each model's vecnormalize.json beside its model.zip"
        )
    loaded: list[tuple[str, Policy]] = []
    first: dict[str, str] = {}
    for spec in specs:
        name, mode = parse_policy_spec(spec, shield)
        stats = vecnormalize if name not in BUILTIN_POLICIES else None
        policy = load_policy(name, mode, vecnormalize=stats)
        label = policy_label(name, policy)
        if label in first:
            raise InvalidArgumentError(
                f"--policy {first[label]!r} and --policy {spec!r} are both {label!r}: each "
                "policy must be given once (rename a model's run folder to compare two "
                "models of one name)"
            )
        first[label] = spec
        loaded.append((label, policy))
    return loaded


def evaluate(
    policies: Sequence[str] | Sequence[tuple[str, Policy]],
    cases: Sequence[Case],
    *,
    shield: str | None = None,
    trajectories: bool = True,
    progress: bool = True,
) -> list[EpisodeResult]:
    """Every policy (``NAME[@SHIELD]``, or the (label, policy) pairs of `load_policies`) on
    every case; the first seed of each family is also recorded as an episode log (trajectory
    plots) when `trajectories`."""
    if all(isinstance(p, str) for p in policies):
        loaded = load_policies(policies, shield=shield)  # type: ignore[arg-type]
    else:
        loaded = list(policies)  # type: ignore[arg-type]
    total = len(loaded) * sum(len(c.seeds) for c in cases)
    bar = _progress(total, progress)
    results: list[EpisodeResult] = []
    try:
        for label, policy in loaded:
            seen: set[str] = set()
            for case in cases:
                record = trajectories and case.family not in seen
                seen.add(case.family)
                if record and len(case.seeds) > 1:
                    # One logged episode (the first seed), the rest unrecorded in one batch.
                    first = Case(
                        case.family, case.env_id, case.env_kwargs, case.seeds[:1], case.scenario
                    )
                    rest = Case(
                        case.family, case.env_id, case.env_kwargs, case.seeds[1:], case.scenario
                    )
                    results += run_episodes(first, policy, label=label, record=True)
                    results += run_episodes(rest, policy, label=label)
                else:
                    results += run_episodes(case, policy, label=label, record=record)
                if bar is not None:
                    bar.update(len(case.seeds))
    finally:
        if bar is not None:
            bar.close()
    return results


def _progress(total: int, enabled: bool) -> Any:
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, unit="episode", file=sys.stderr, dynamic_ncols=True)
