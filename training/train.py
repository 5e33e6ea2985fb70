"""Train a stable-baselines3 agent on a searoom environment.

    python training/train.py --algo ppo --env searoom/Mixed-v0 --shield hivo --seed 0

Hyperparameters come from ``training/hyperparams/{algo}.yml`` in the rl-baselines3-zoo
format: a mapping from env id to ``n_envs``, ``n_timesteps``, ``policy``, ``policy_kwargs``
(a string such as ``"dict(net_arch=[64, 64])"``), ``normalize`` (bool or a string of
VecNormalize arguments), schedules such as ``lin_3e-4``, and any other argument of the
algorithm's constructor. ``--hp key=value`` overrides one entry (YAML syntax).

A run folder (``--out``/``RUN_NAME``) receives ``model.zip``, ``config.yml`` (everything
resolved: algorithm, env id and arguments, seed, hyperparameters), ``checkpoints/``,
TensorBoard logs in ``tb/``, the final evaluation (``evaluation.md``, ``evaluation.json``) on
seeds disjoint from training, and when normalising the statistics twice: ``vecnormalize.json``
(plain data, which ``searoom.policies`` applies) and stable-baselines3's ``vecnormalize.pkl``
(for resuming training with ``VecNormalize.load``; searoom loads it only when named, as
unpickling runs code).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import yaml

import searoom
from searoom import evaluation as ev
from searoom.exceptions import InvalidArgumentError
from searoom.outputs import OutputFolder
from searoom.policies import (
    OBS_NORMALIZATION,
    SHIELD_MODES,
    load_policy,
    shield_kwargs,
    write_obs_normalization,
)
from searoom.vector import make_sb3_vec_env

HERE = Path(__file__).resolve().parent
ALGOS = ("ppo", "sac", "dqn")
SHIELDS = SHIELD_MODES
# What a run folder receives (tb/ and checkpoints/ filled by stable-baselines3).
RUN_FILES = (
    "config.yml",
    "model.zip",
    "vecnormalize.pkl",
    "vecnormalize.json",
    "evaluation.md",
    "evaluation.json",
    "tb",
    "checkpoints",
)
# Evaluation seeds start far from the training seeds (training uses seed + env index).
EVAL_SEED_OFFSET = 1_000_000


def linear_schedule(initial: float):
    """Decays linearly from `initial` to 0 over training (SB3 passes the remaining fraction)."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    schedule.initial = initial  # type: ignore[attr-defined]
    return schedule


def load_hyperparams(algo: str, env_id: str, path: Path | None) -> dict[str, Any]:
    """The entry for `env_id` (else `default`) of the algorithm's YAML file."""
    path = path or HERE / "hyperparams" / f"{algo}.yml"
    table = yaml.safe_load(path.read_text()) or {}
    if env_id in table:
        return dict(table[env_id])
    if "default" in table:
        return dict(table["default"])
    raise InvalidArgumentError(f"{path}: no entry for {env_id!r} and no 'default' entry")


def resolve(hp: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Splits the zoo entry into (algorithm kwargs, run settings) and evaluates its strings."""
    import torch.nn as nn

    hp = dict(hp)
    run = {
        "n_envs": int(hp.pop("n_envs", 1)),
        "n_timesteps": int(float(hp.pop("n_timesteps"))),
        "normalize": hp.pop("normalize", False),
        "env_kwargs": dict(hp.pop("env_kwargs", {}) or {}),
    }
    kwargs: dict[str, Any] = {"policy": hp.pop("policy", "MlpPolicy")}
    if "policy_kwargs" in hp:
        # The zoo's convention: a Python expression over dict and torch.nn.
        text = hp.pop("policy_kwargs")
        kwargs["policy_kwargs"] = (
            eval(text, {"__builtins__": {}}, {"dict": dict, "nn": nn})
            if isinstance(text, str)
            else text
        )
    for key, value in hp.items():
        if isinstance(value, str) and value.startswith("lin_"):
            value = linear_schedule(float(value[4:]))
        kwargs[key] = value
    return kwargs, run


def make_env(env_id: str, n_envs: int, seed: int, env_kwargs: dict[str, Any], normalize: Any):
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    # make_vec_env adds a Monitor per env; VecMonitor's statistics are the ones kept.
    warnings.filterwarnings("ignore", message="The environment is already wrapped with a")

    # SB3's make_vec_env asks for render_mode="rgb_array" unless told otherwise.
    env_kwargs = {"render_mode": None, **env_kwargs}
    venv = VecMonitor(make_sb3_vec_env(env_id, n_envs, seed=seed, **env_kwargs))
    if normalize:
        args = {} if normalize is True else eval(normalize, {"__builtins__": {}}, {"dict": dict})
        venv = VecNormalize(venv, **args)
    return venv


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", choices=ALGOS, default="ppo")
    p.add_argument("--env", default="searoom/Mixed-v0", help="any registered searoom id")
    p.add_argument("--shield", choices=SHIELDS, default="hivo")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--hyperparams", type=Path, default=None, help="YAML file (zoo format)")
    p.add_argument(
        "--hp",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one hyperparameter, e.g. --hp n_timesteps=20000",
    )
    p.add_argument("--env-kwargs", default="{}", help="JSON dict of extra env arguments")
    p.add_argument(
        "--out", type=Path, default=None, help="run folder, new or empty (default runs/NAME)"
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="reuse a non-empty run folder: replace the files an earlier run wrote there "
        "(unchanged since), keep every other file",
    )
    p.add_argument("--eval-episodes", type=int, default=20, help="final evaluation episodes")
    p.add_argument("--checkpoint-freq", type=int, default=50_000, help="steps between saves")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--device", default="cpu")
    args = p.parse_args(argv)

    if args.env not in searoom.ENV_IDS:
        p.error(f"--env {args.env!r}: expected one of {sorted(searoom.ENV_IDS)}")
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.callbacks import CheckpointCallback

    hp = load_hyperparams(args.algo, args.env, args.hyperparams)
    for item in args.hp:
        key, sep, value = item.partition("=")
        if not sep:
            p.error(f"--hp {item!r}: expected KEY=VALUE")
        hp[key] = yaml.safe_load(value)
    kwargs, run = resolve(hp)
    env_kwargs = {
        **run["env_kwargs"],
        **json.loads(args.env_kwargs),
        **shield_kwargs(args.shield),
    }
    if args.algo == "dqn":
        env_kwargs["action_type"] = "discrete"

    name = f"{args.algo}-{args.env.split('/')[-1]}-{args.shield}-s{args.seed}"
    # The folder is refused before any work if it holds anything but an earlier run's
    # unchanged outputs (and those only with --overwrite).
    folder = OutputFolder(
        args.out or Path("runs") / name, overwrite=args.overwrite, command="training/train.py"
    )
    folder.refuse_existing(RUN_FILES)
    out = folder.path
    config = {
        "algo": args.algo,
        "env_id": args.env,
        "env_kwargs": env_kwargs,
        "seed": args.seed,
        "hyperparams": hp,
        "n_envs": run["n_envs"],
        "n_timesteps": run["n_timesteps"],
        "normalize": run["normalize"],
        "versions": {"searoom": searoom.__version__, "stable_baselines3": sb3.__version__},
    }
    folder.write_text("config.yml", yaml.safe_dump(config, sort_keys=False))

    torch.set_num_threads(1)  # small MLPs: threads only add overhead, and keep runs repeatable
    env = make_env(args.env, run["n_envs"], args.seed, env_kwargs, run["normalize"])
    cls = {"ppo": sb3.PPO, "sac": sb3.SAC, "dqn": sb3.DQN}[args.algo]
    model = cls(
        env=env,
        seed=args.seed,
        verbose=0,
        tensorboard_log=str(folder.folder("tb")),
        device=args.device,
        **kwargs,
    )
    checkpoints = CheckpointCallback(
        save_freq=max(args.checkpoint_freq // run["n_envs"], 1),
        save_path=str(folder.folder("checkpoints")),
        name_prefix="model",
        save_vecnormalize=bool(run["normalize"]),
    )
    t0 = time.time()
    try:
        model.learn(
            run["n_timesteps"],
            callback=checkpoints,
            progress_bar=not args.no_progress,
            tb_log_name=name,
        )
    finally:
        # Recorded even when training stops early, so that --overwrite can replace them.
        folder.adopt("tb")
        folder.adopt("checkpoints")
    train_seconds = time.time() - t0
    with folder.create("model.zip") as path:
        model.save(path)
    if run["normalize"]:
        with folder.create("vecnormalize.pkl") as path:
            env.save(str(path))
        with folder.create(OBS_NORMALIZATION) as path:
            write_obs_normalization(env, path)
    env.close()
    print(f"trained {run['n_timesteps']} steps in {train_seconds:.0f} s -> {out / 'model.zip'}")

    # Final evaluation on the training id with unseen seeds, with the training shield.
    if args.eval_episodes > 0:
        family = searoom.ENV_IDS[args.env]
        seeds = list(
            range(EVAL_SEED_OFFSET + args.seed, EVAL_SEED_OFFSET + args.seed + args.eval_episodes)
        )
        base = {k: v for k, v in env_kwargs.items() if k not in ("shield", "action_type")}
        case = ev.Case(family, args.env, base, seeds, family)
        policy = load_policy(str(out / "model.zip"), args.shield)
        results = ev.run_episodes(case, policy, label=f"{name}@{args.shield}")
        rows = ev.summarize(results)
        table = ev.markdown_table(rows)
        folder.write_text("evaluation.md", table + "\n")
        doc = {
            "train_seconds": train_seconds,
            "rows": rows,
            "episodes": [{"seed": r.seed, **r.metrics} for r in results],
        }
        folder.write_text("evaluation.json", json.dumps(doc, indent=1, allow_nan=False) + "\n")
        print(table)
        goal = rows[0]["goal"]
        print(
            f"goal rate {goal['value']:.0%} [{goal['lo']:.0%}, {goal['hi']:.0%}] "
            f"over {args.eval_episodes} episodes"
        )
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except (InvalidArgumentError, OSError) as e:
        print(f"train.py: error: {e}", file=sys.stderr)
        sys.exit(2)
