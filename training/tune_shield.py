"""Sweep the shield's parameters with Ray Tune, each trial scored by searoom's evaluation.

    python training/tune_shield.py --out runs/tune-shield [--config training/rllib/tune_shield.yml]

Needs the ``rllib`` extra (``pip install 'searoom[rllib]'``). The YAML file names a policy
(``goal``, ``random`` or a stable-baselines3 ``model.zip``), the shield's cones, the families,
episodes per family, the first seed, the search ``space`` (every combination of
``inflation``, ``shield_horizon`` and ``colreg`` is a trial: a grid) and the score's
``weights``. ``colreg`` is the shield's COLREG setting: ``off`` (no COLREG constraints),
``constraints`` (the passing-side wedges and the stand-on hold, the environment's default)
or ``manoeuvre`` (those and the COLREG manoeuvre setting, as ``searoom.policies``' ``colreg``
deployment).

A trial runs the policy through that shield with ``searoom.evaluation.run_episodes`` (every
encounter audited by ``searoom.colregs``) and reports the collision and goal rates over all
episodes, the share of COLREG-compliant encounters, near misses, shield interventions, and
``score = sum of weight * metric`` (compliance counts as 1 for a trial without encounters).
The same seeds run in every trial, so trials differ by the shield alone.

The run folder ``--out`` (new or empty; never overwritten) receives ``config.yml``, Tune's
experiment under ``tune/`` (a folder per trial with ``result.json`` and TensorBoard files),
and ``results.md`` / ``results.csv``: every trial, best score first.

Ray: a local instance on this machine's CPUs (``--num-cpus``), or the cluster at
``--address`` / ``RAY_ADDRESS`` (``ray start --head`` on one node, ``ray start
--address HEAD:6379`` on the others); every node needs searoom installed (and the model file
at the same path). One trial takes one CPU.
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
from pathlib import Path
from typing import Any

import yaml

import searoom
from searoom import colregs
from searoom import evaluation as ev
from searoom.exceptions import InvalidArgumentError
from searoom.outputs import OutputFolder
from searoom.policies import load_policy
from searoom.rllib import init_ray

HERE = Path(__file__).resolve().parent
RUN_FILES = ("config.yml", "results.md", "results.csv", "tune")
KEYS = ("policy", "shield", "families", "episodes", "seed", "space", "weights")
SPACE = {
    "inflation": ("d_safe", "adaptive", "none"),
    "shield_horizon": None,  # positive numbers (s)
    "colreg": ("off", "constraints", "manoeuvre"),
}
CONES = ("vo", "ivo", "hivo")
WEIGHTS = ("goal", "collision", "compliance")
METRICS = ("score", "goal", "collision", "compliance", "encounters", "near_miss", "intervened")


def shield_kwargs(shield: str, inflation: str, horizon: float, colreg: str) -> dict[str, Any]:
    """The environment arguments of one trial's shield."""
    kwargs: dict[str, Any] = {
        "shield": shield,
        "inflation": inflation,
        "shield_horizon": float(horizon),
        "colreg_constraints": colreg != "off",
    }
    if colreg == "manoeuvre":
        kwargs["shield_config"] = {"colreg_manoeuvre": {}}
    return kwargs


def load_settings(path: Path | None) -> dict[str, Any]:
    """The sweep's settings, checked (so bad values fail before Ray starts)."""
    path = path or HERE / "rllib" / "tune_shield.yml"
    try:
        s = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as e:
        raise InvalidArgumentError(f"{path}: not valid YAML ({e})") from None
    if not isinstance(s, dict):
        raise InvalidArgumentError(f"{path}: expected a mapping")
    unknown = sorted(set(s) - set(KEYS))
    if unknown:
        raise InvalidArgumentError(f"{path}: unknown keys {unknown}; valid: {list(KEYS)}")
    missing = sorted(set(KEYS) - set(s))
    if missing:
        raise InvalidArgumentError(f"{path}: missing keys {missing}")
    if s["policy"] == "vo":
        raise InvalidArgumentError(
            f"{path}: policy 'vo' brings its own COLREG setting; use 'goal' (the same "
            "goal-seeking command) and sweep `colreg`"
        )
    if s["shield"] not in CONES:
        raise InvalidArgumentError(f"{path}: shield {s['shield']!r}: expected one of {CONES}")
    for key in ("episodes", "seed"):
        v = s[key]
        if isinstance(v, bool) or not isinstance(v, int) or v < (1 if key == "episodes" else 0):
            raise InvalidArgumentError(f"{path}: {key}={v!r}: must be a non-negative int")
    families = s["families"]
    if not isinstance(families, list) or not families:
        raise InvalidArgumentError(f"{path}: families must be a non-empty list")
    for f in families:
        ev.scenario_case(str(f), [0])  # raises for an unknown family
    space = s["space"]
    if not isinstance(space, dict) or sorted(space) != sorted(SPACE):
        raise InvalidArgumentError(f"{path}: space must give lists for {sorted(SPACE)}")
    for key, allowed in SPACE.items():
        values = space[key]
        if not isinstance(values, list) or not values:
            raise InvalidArgumentError(f"{path}: space.{key} must be a non-empty list")
        for v in values:
            ok = (
                v in allowed
                if allowed
                else isinstance(v, int | float) and not isinstance(v, bool) and v > 0
            )
            if not ok:
                what = f"one of {allowed}" if allowed else "a positive number (s)"
                raise InvalidArgumentError(f"{path}: space.{key}: {v!r} is not {what}")
    weights = s["weights"]
    if not isinstance(weights, dict) or not set(weights) <= set(WEIGHTS):
        raise InvalidArgumentError(f"{path}: weights: a mapping with keys among {WEIGHTS}")
    for k, w in weights.items():
        if isinstance(w, bool) or not isinstance(w, int | float):
            raise InvalidArgumentError(f"{path}: weights.{k}={w!r}: must be a number")
    return s


def evaluate_shield(config: dict[str, Any]) -> dict[str, Any]:
    """One trial (runs in a Ray worker): the policy through the trial's shield on every
    family's seeds; the metrics of the module docs."""
    policy = load_policy(config["policy"])
    policy.env_kwargs.update(
        shield_kwargs(
            config["shield"], config["inflation"], config["shield_horizon"], config["colreg"]
        )
    )
    # The trial's CPU: the native batch would otherwise start a thread per core.
    policy.env_kwargs["threads"] = 1
    seeds = range(config["seed"], config["seed"] + config["episodes"])
    results = []
    for family in config["families"]:
        results += ev.run_episodes(ev.scenario_case(family, seeds), policy, label="trial")
    n = len(results)
    rate = {k: sum(bool(r.metrics[k]) for r in results) / n for k in ("goal", "collision")}
    audit = colregs.summarize(v for r in results for v in r.encounters)["overall"]
    compliance = audit["value"]
    w = config["weights"]
    score = (
        w.get("goal", 0.0) * rate["goal"]
        + w.get("collision", 0.0) * rate["collision"]
        + w.get("compliance", 0.0) * (1.0 if compliance is None else compliance)
    )
    return {
        "score": score,
        **rate,
        "compliance": compliance,
        "encounters": audit["n"],
        "near_miss": sum(bool(r.metrics["near_miss"]) for r in results) / n,
        "intervened": sum(r.metrics["intervened"] or 0.0 for r in results) / n,
        "episodes": n,
    }


def trial(config: dict[str, Any]) -> None:
    from ray import tune

    tune.report(evaluate_shield(config))


def table(rows: list[dict[str, Any]]) -> tuple[str, str]:
    """(Markdown, CSV) of the trials, best score first."""
    cols = ["inflation", "shield_horizon", "colreg", *METRICS]
    md = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        cells = []
        for c in cols:
            v = r.get(c)
            cells.append("-" if v is None else f"{v:.3f}" if isinstance(v, float) else str(v))
        md.append("| " + " | ".join(cells) + " |")
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return "\n".join(md) + "\n", buf.getvalue()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--config", type=Path, default=None, help="YAML (rllib/tune_shield.yml)")
    p.add_argument("--out", type=Path, required=True, help="run folder, new or empty")
    p.add_argument("--episodes", type=int, default=None, help="override the file's episodes")
    p.add_argument("--seed", type=int, default=None, help="override the file's first seed")
    p.add_argument("--address", default=None, help="Ray cluster address (default $RAY_ADDRESS)")
    p.add_argument("--num-cpus", type=int, default=None, help="CPUs of a local Ray instance")
    args = p.parse_args(argv)

    settings = load_settings(args.config)
    for key in ("episodes", "seed"):
        value = getattr(args, key)
        if value is not None:
            if value < (1 if key == "episodes" else 0):
                p.error(f"--{key} {value}: too small")
            settings[key] = value
    load_policy(settings["policy"])  # a missing model file fails here, before Ray starts
    folder = OutputFolder(args.out, command="training/tune_shield.py")
    folder.refuse_existing(RUN_FILES)

    import ray
    from ray import tune

    init_ray(args.address, args.num_cpus)
    try:
        folder.write_text(
            "config.yml",
            yaml.safe_dump(
                {
                    **settings,
                    "versions": {"searoom": searoom.__version__, "ray": ray.__version__},
                },
                sort_keys=False,
            ),
        )
        folder.folder("tune")
        fixed = {k: settings[k] for k in ("policy", "shield", "families", "episodes", "seed")}
        space = {k: tune.grid_search(list(v)) for k, v in settings["space"].items()}
        tuner = tune.Tuner(
            tune.with_resources(trial, {"cpu": 1}),
            param_space={**fixed, "weights": settings["weights"], **space},
            # One worker process per CPU for the whole sweep, not one per trial.
            tune_config=tune.TuneConfig(metric="score", mode="max", reuse_actors=True),
            run_config=tune.RunConfig(
                name="tune", storage_path=str(folder.path.resolve()), verbose=1
            ),
        )
        grid = tuner.fit()
        folder.adopt("tune")
        errors = [r.error for r in grid if r.error is not None]
        if errors:
            raise RuntimeError(f"{len(errors)} trial(s) failed; the first: {errors[0]}")
        rows = [
            {**{k: r.config[k] for k in SPACE}, **{m: r.metrics.get(m) for m in METRICS}}
            for r in grid
        ]
    finally:
        ray.shutdown()
    rows.sort(key=lambda r: -r["score"])
    md, text = table(rows)
    folder.write_text("results.md", md)
    folder.write_text("results.csv", text)
    print(md, end="")
    best = rows[0]
    print(
        f"best: inflation={best['inflation']} shield_horizon={best['shield_horizon']} "
        f"colreg={best['colreg']} (score {best['score']:.3f})"
    )
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except (InvalidArgumentError, OSError) as e:
        print(f"tune_shield.py: error: {e}", file=sys.stderr)
        sys.exit(2)
