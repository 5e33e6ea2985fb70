"""Train RLlib PPO on a searoom environment, each env runner stepping searoom's native batch.

    python training/train_rllib.py --env searoom/MultiShip-v0 --iterations 100 --seed 0 \\
        --out runs/rllib-ppo

    python training/train_rllib.py --multiagent --iterations 100 --seed 0 --out runs/rllib-ma

Needs the ``rllib`` extra (``pip install 'searoom[rllib]'``). Single agent: settings come from
``training/rllib/ppo.yml``: a mapping from env id (else ``default``) to ``iterations``,
``checkpoint_frequency``, ``env_config`` (the environment's arguments) and sections of RLlib's
``AlgorithmConfig`` (``env_runners``, ``training``, ``rl_module``, ...; each a mapping of that
method's keyword arguments). ``--set SECTION.KEY=VALUE`` overrides one entry (YAML syntax).

Multi-agent (``--multiagent``): RLlib's ``ParallelPettingZooEnv`` over
``searoom.multiagent.parallel_env``, by ``searoom.rllib.multiagent_ppo_config``. Settings come
from ``training/rllib/ppo_multiagent.yml``, one mapping: ``scenario``, ``n_agents``,
``policies`` (``shared``: one policy for every agent; ``groups``: one per group of
``groups``, ``{name: [agent indices]}``), ``groups``, and the keys above; ``--set
n_agents=8`` and the like override them. There is no final evaluation (``searoom.evaluation``
runs single-agent episodes); ``summary.json`` gives each policy's mean episode return.

The run goes through Ray Tune (one trial), so the run folder ``--out`` (new or empty; it is
never overwritten) receives ``config.yml`` (everything resolved), and under ``ppo/`` Tune's
trial folder: ``result.json``, ``progress.csv``, TensorBoard event files
(``tensorboard --logdir OUT``) and ``checkpoint_*`` folders (``Algorithm.from_checkpoint``);
``summary.json`` names the last checkpoint and the final metrics; ``evaluation.md`` and
``evaluation.json`` hold the final module's evaluation (deterministic actions, the training
environment and shield) on ``--eval-episodes`` unseen seeds from 1,000,000 + seed, by
``searoom.evaluation`` as for ``training/train.py``.

Ray: a local instance on this machine's CPUs (``--num-cpus``), or the cluster at
``--address`` / ``RAY_ADDRESS`` (started with ``ray start --head``); every node needs searoom
installed. The environment is named ``"searoom:<id>"`` so that remote env runners import
searoom before they build it.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

import yaml

import searoom
from searoom import evaluation as ev
from searoom.exceptions import InvalidArgumentError
from searoom.outputs import OutputFolder
from searoom.rllib import (
    CONFIG_SECTIONS,
    MULTIAGENT_ENV,
    RLlibPolicy,
    env_name,
    init_ray,
    local_cpus,
    multiagent_ppo_config,
    ppo_config,
)

HERE = Path(__file__).resolve().parent
RUN_FILES = ("config.yml", "summary.json", "evaluation.md", "evaluation.json", "ppo")
# Evaluation seeds start far from the training seeds (env runner w, environment i: seed + w + i).
EVAL_SEED_OFFSET = 1_000_000
RUN_KEYS = ("iterations", "checkpoint_frequency", "env_config", *CONFIG_SECTIONS)
# Keys of their own in multi-agent mode, each set whole (``--set n_agents=8``).
MA_KEYS = ("scenario", "n_agents", "policies", "groups")
SCALAR_KEYS = ("iterations", "checkpoint_frequency", *MA_KEYS)
POLICIES = ("shared", "groups")


def read_yaml(path: Path) -> Any:
    try:
        return yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as e:
        raise InvalidArgumentError(f"{path}: not valid YAML ({e})") from None


def load_settings(env_id: str, path: Path | None) -> dict[str, Any]:
    """The entry for `env_id` (else `default`) of the YAML file, checked for unknown keys."""
    path = path or HERE / "rllib" / "ppo.yml"
    table = read_yaml(path)
    if not isinstance(table, dict):
        raise InvalidArgumentError(f"{path}: expected a mapping from env id to settings")
    entry = table.get(env_id, table.get("default"))
    if entry is None:
        raise InvalidArgumentError(f"{path}: no entry for {env_id!r} and no 'default' entry")
    if not isinstance(entry, dict):
        raise InvalidArgumentError(f"{path}: the entry for {env_id!r} is not a mapping")
    unknown = sorted(set(entry) - set(RUN_KEYS))
    if unknown:
        raise InvalidArgumentError(f"{path}: unknown keys {unknown}; valid: {list(RUN_KEYS)}")
    return {k: (dict(v) if isinstance(v, dict) else v) for k, v in entry.items()}


def load_multiagent_settings(path: Path | None) -> dict[str, Any]:
    """The multi-agent YAML file: one mapping, checked for unknown keys."""
    path = path or HERE / "rllib" / "ppo_multiagent.yml"
    entry = read_yaml(path)
    if not isinstance(entry, dict):
        raise InvalidArgumentError(f"{path}: expected a mapping of settings")
    valid = [*MA_KEYS, *RUN_KEYS]
    unknown = sorted(set(entry) - set(valid))
    if unknown:
        raise InvalidArgumentError(f"{path}: unknown keys {unknown}; valid: {valid}")
    return {k: (dict(v) if isinstance(v, dict) else v) for k, v in entry.items()}


def multiagent_config(settings: dict[str, Any], seed: int) -> Any:
    """The PPO config of the multi-agent settings (`policies` chooses whether `groups` is
    used)."""
    policies = settings.get("policies", "shared")
    if policies not in POLICIES:
        raise InvalidArgumentError(f"policies={policies!r}: expected one of {list(POLICIES)}")
    if policies == "groups" and "groups" not in settings:
        raise InvalidArgumentError("policies=groups needs a groups mapping {name: [agents]}")
    return multiagent_ppo_config(
        settings.get("scenario", "ma_circle"),
        settings.get("n_agents", 4),
        seed=seed,
        env_config=settings.get("env_config"),
        groups=settings["groups"] if policies == "groups" else None,
        sections={k: settings[k] for k in CONFIG_SECTIONS if k in settings},
    )


def apply_override(settings: dict[str, Any], item: str, keys: tuple[str, ...] = RUN_KEYS) -> None:
    """``SECTION.KEY=VALUE`` (or ``iterations=N``), the value in YAML syntax."""
    key, sep, text = item.partition("=")
    if not sep or not key:
        raise InvalidArgumentError(f"--set {item!r}: expected SECTION.KEY=VALUE")
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise InvalidArgumentError(f"--set {item!r}: not a YAML value ({e})") from None
    section, dot, name = key.partition(".")
    if section not in keys:
        raise InvalidArgumentError(f"--set {item!r}: {section!r} is not one of {list(keys)}")
    if section in SCALAR_KEYS:
        if dot:
            raise InvalidArgumentError(f"--set {item!r}: {section} takes no .KEY")
        settings[section] = value
    elif not dot or not name:
        raise InvalidArgumentError(f"--set {item!r}: expected {section}.KEY=VALUE")
    else:
        settings.setdefault(section, {})[name] = value


def positive_int(settings: dict[str, Any], key: str) -> int:
    value = settings.get(key)
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise InvalidArgumentError(f"{key}={value!r}: must be an int of at least 1")
    return value


def finite(x: Any) -> float | None:
    """A metric for JSON: None when missing or NaN (no episode finished yet)."""
    return None if x is None or x != x else float(x)


def check_cpus(need: float, have: float, config: Any) -> None:
    """A trial that needs more CPUs than Ray has would wait for them forever."""
    if need > have:
        raise InvalidArgumentError(
            f"the run needs {need:g} CPUs (1 + num_env_runners={config.num_env_runners}) "
            f"and Ray has {have:g}; lower env_runners.num_env_runners"
        )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default=None, help="any registered searoom id (searoom/MultiShip-v0)")
    p.add_argument(
        "--multiagent", action="store_true", help="PettingZoo env, shared/group policies"
    )
    p.add_argument("--config", type=Path, default=None, help="YAML file (training/rllib/ppo.yml)")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE")
    p.add_argument("--iterations", type=int, default=None, help="training iterations")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, required=True, help="run folder, new or empty")
    p.add_argument("--address", default=None, help="Ray cluster address (default $RAY_ADDRESS)")
    p.add_argument("--num-cpus", type=int, default=None, help="CPUs of a local Ray instance")
    p.add_argument("--eval-episodes", type=int, default=None, help="final evaluation (20; 0: none)")
    args = p.parse_args(argv)

    if args.multiagent:
        if args.env is not None:
            p.error("--env: not with --multiagent (the scenario is the YAML's `scenario`)")
        if args.eval_episodes:
            p.error("--eval-episodes: no evaluation of multi-agent runs (leave it out)")
        args.eval_episodes = 0
    args.env = args.env or "searoom/MultiShip-v0"
    if args.eval_episodes is None:
        args.eval_episodes = 20
    if not args.multiagent and args.env not in searoom.ENV_IDS:
        p.error(f"--env {args.env!r}: expected one of {sorted(searoom.ENV_IDS)}")
    if args.seed < 0:
        p.error(f"--seed {args.seed}: must be non-negative")
    if args.eval_episodes < 0:
        p.error(f"--eval-episodes {args.eval_episodes}: must be non-negative")
    if args.multiagent:
        settings = load_multiagent_settings(args.config)
    else:
        settings = load_settings(args.env, args.config)
    for item in args.set:
        apply_override(settings, item, (*MA_KEYS, *RUN_KEYS) if args.multiagent else RUN_KEYS)
    if args.iterations is not None:
        settings["iterations"] = args.iterations
    iterations = positive_int(settings, "iterations")
    settings.setdefault("checkpoint_frequency", iterations)
    every = positive_int(settings, "checkpoint_frequency")
    sections = {k: settings[k] for k in CONFIG_SECTIONS if k in settings}
    OutputFolder.check(args.out)  # a used folder is refused before RLlib is even imported
    # Built (and so checked) before Ray starts or the folder is made.
    if args.multiagent:
        config = multiagent_config(settings, args.seed)
    else:
        config = ppo_config(
            args.env, seed=args.seed, env_config=settings.get("env_config"), sections=sections
        )
    need = config.num_cpus_for_main_process + config.num_env_runners * (
        config.num_cpus_per_env_runner
    )
    cluster = args.address or os.environ.get("RAY_ADDRESS")
    if not cluster:
        check_cpus(need, args.num_cpus or local_cpus(), config)  # before Ray starts
    folder = OutputFolder(args.out, command="training/train_rllib.py")
    folder.refuse_existing(RUN_FILES)

    import ray
    from ray import tune

    init_ray(args.address, args.num_cpus)
    try:
        if cluster:
            check_cpus(need, ray.cluster_resources().get("CPU", 0), config)
        resolved = {
            "env": MULTIAGENT_ENV if args.multiagent else env_name(args.env),
            "seed": args.seed,
            **settings,
            "versions": {"searoom": searoom.__version__, "ray": ray.__version__},
        }
        folder.write_text("config.yml", yaml.safe_dump(resolved, sort_keys=False))
        folder.folder("ppo")
        tuner = tune.Tuner(
            config.algo_class,
            param_space=config,
            run_config=tune.RunConfig(
                name="ppo",
                storage_path=str(folder.path.resolve()),
                stop={"training_iteration": iterations},
                checkpoint_config=tune.CheckpointConfig(
                    checkpoint_frequency=every, checkpoint_at_end=True
                ),
                verbose=1,
            ),
        )
        result = tuner.fit()[0]
        folder.adopt("ppo")
        if result.error is not None:
            raise RuntimeError(f"training failed: {result.error}")
        runners = result.metrics.get("env_runners", {})
        summary = {
            "iterations": result.metrics.get("training_iteration"),
            "checkpoint": result.checkpoint.path if result.checkpoint else None,
            "trial_dir": result.path,
            "env_steps_sampled": finite(runners.get("num_env_steps_sampled_lifetime")),
            "episode_return_mean": finite(runners.get("episode_return_mean")),
            "episode_len_mean": finite(runners.get("episode_len_mean")),
        }
        if args.multiagent:
            summary["policies"] = sorted(config.policies)
            modules = runners.get("module_episode_returns_mean", {})
            summary["policy_episode_return_mean"] = {
                pid: finite(modules.get(pid)) for pid in sorted(config.policies)
            }
    finally:
        ray.shutdown()
    folder.write_text("summary.json", json.dumps(summary, indent=1) + "\n")
    print(f"trained {summary['iterations']} iterations -> {summary['checkpoint']}")
    if args.eval_episodes > 0:
        evaluate(folder, summary["checkpoint"], args, settings.get("env_config") or {})
    return 0


def evaluate(folder: OutputFolder, checkpoint: str, args: Any, env_config: dict) -> None:
    """The final module, deterministic, on unseen seeds of the training id and environment
    (its shield included), with searoom.evaluation; as training/train.py does."""
    family = searoom.ENV_IDS[args.env]
    first = EVAL_SEED_OFFSET + args.seed
    case = ev.Case(
        family, args.env, dict(env_config), range(first, first + args.eval_episodes), family
    )
    results = ev.run_episodes(case, RLlibPolicy(checkpoint), label=f"rllib-ppo-s{args.seed}")
    rows = ev.summarize(results)
    table = ev.markdown_table(rows)
    folder.write_text("evaluation.md", table + "\n")
    doc = {"rows": rows, "episodes": [{"seed": r.seed, **r.metrics} for r in results]}
    folder.write_text("evaluation.json", json.dumps(doc, indent=1, allow_nan=False) + "\n")
    print(table)


if __name__ == "__main__":
    try:
        sys.exit(main())
    except (InvalidArgumentError, OSError) as e:
        print(f"train_rllib.py: error: {e}", file=sys.stderr)
        sys.exit(2)
