"""Ray RLlib and Ray Tune helpers (the `rllib` extra: ``pip install 'searoom[rllib]'``).

- `env_name(env_id)`: the ``"searoom:<id>"`` form of a registered id, which makes every
  process that builds the environment (RLlib's remote env runners among them) import
  searoom, and so register its ids, first.
- `ppo_config(env_id, ...)`: an RLlib `PPOConfig` whose env runners step searoom's native
  `SearoomVectorEnv` (the id's ``vector_entry_point``, one per env runner, N environments
  stepped together in Rust) instead of RLlib's default `SyncVectorEnv` of single
  environments. The batch autoresets NEXT_STEP and returns infos as dicts of arrays with
  ``_key`` masks, which is what RLlib's sampling loop (and Gymnasium's `DictInfoToList`,
  which it wraps around every vector env) expects. `seed` goes to
  ``config.debugging(seed=...)``: env runner ``w`` resets its batch once with
  ``seed + w``, so environment ``i`` of it runs the episodes of ``SearoomEnv`` reset with
  ``seed + w + i`` and then without a seed.
- `multiagent_ppo_config(scenario, n_agents, ...)`: an RLlib `PPOConfig` for the PettingZoo
  env (`searoom.multiagent.parallel_env`) through RLlib's `ParallelPettingZooEnv`, with one
  policy shared by every agent or one per group of ``groups={name: [agent indices]}``.
- `init_ray(address, num_cpus)`: starts a local Ray instance limited to `num_cpus` (default:
  the CPUs this process may use), without the dashboard, or connects to the cluster at
  `address` (default: the ``RAY_ADDRESS`` environment variable), so one script runs
  unchanged on a laptop and on a cluster started with ``ray start --head``. Either way the
  job's workers run with ``PYTHONHASHSEED=0`` (RLlib orders agents by str hashing: without
  it, a multi-agent run does not repeat).

- `RLlibPolicy(checkpoint)`: the RLModule of a PPO checkpoint as a `searoom.policies.Policy`
  (deterministic: the action distribution's mode), so `searoom.evaluation` runs it like any
  other policy. An RLlib checkpoint is a set of pickles, and loading one runs code: load only
  your own.

Ray is imported by these functions only, so ``import searoom`` never needs it.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from searoom._registration import ENV_IDS
from searoom.exceptions import InvalidArgumentError, MissingFileError
from searoom.policies import Policy, shield_kwargs

__all__ = [
    "CONFIG_SECTIONS",
    "MULTIAGENT_ENV",
    "SHARED_POLICY",
    "PolicyMapping",
    "RLlibPolicy",
    "agent_groups",
    "env_name",
    "init_ray",
    "local_cpus",
    "multiagent_env_creator",
    "multiagent_ppo_config",
    "ppo_config",
]

#: The `AlgorithmConfig` methods a YAML entry may set, one mapping of keyword arguments each.
CONFIG_SECTIONS = (
    "env_runners",
    "training",
    "rl_module",
    "learners",
    "evaluation",
    "reporting",
    "resources",
    "fault_tolerance",
)
# Set by `ppo_config` itself (the environment and the seed have their own arguments).
_FIXED = {"env_runners": ("gym_env_vectorize_mode",)}
VECTORIZE_MODES = ("vector_entry_point", "sync")


def env_name(env_id: str) -> str:
    """``"searoom:" + env_id`` for a registered searoom id (also accepted in that form)."""
    bare = env_id.removeprefix("searoom:")
    if bare not in ENV_IDS:
        raise InvalidArgumentError(f"env {env_id!r}: expected one of {sorted(ENV_IDS)}")
    return f"searoom:{bare}"


def local_cpus() -> int:
    """The CPUs this process may run on (its affinity mask, which containers narrow)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


# RLlib keeps agent ids in sets, whose order follows str hashing, randomized per process; it
# decides which agent gets which draw of a shared policy's batch. Fixed in every Ray worker
# of the job, so that a multi-agent run repeats with its seed.
_RUNTIME_ENV = {"env_vars": {"PYTHONHASHSEED": "0"}}


def init_ray(address: str | None = None, num_cpus: int | None = None) -> dict[str, Any]:
    """Starts or joins Ray (see the module docs); returns ``ray.init``'s address info.
    `num_cpus` applies to a local instance only: a cluster's resources are its nodes'."""
    import ray

    address = address or os.environ.get("RAY_ADDRESS") or None
    if address:
        if num_cpus is not None:
            raise InvalidArgumentError(
                f"num_cpus={num_cpus} with a cluster address ({address}): a cluster's CPUs "
                "are set where its nodes start (ray start --num-cpus N); leave it out"
            )
        ctx = ray.init(address=address, runtime_env=_RUNTIME_ENV)
    else:
        n = local_cpus() if num_cpus is None else num_cpus
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise InvalidArgumentError(f"num_cpus={num_cpus!r}: must be an int of at least 1")
        # "local": a new instance even where a `ray start` cluster runs on this machine.
        ctx = ray.init(
            address="local", num_cpus=n, include_dashboard=False, runtime_env=_RUNTIME_ENV
        )
    return dict(ctx.address_info)


def ppo_config(
    env_id: str = "searoom/MultiShip-v0",
    *,
    seed: int | None = 0,
    env_config: Mapping[str, Any] | None = None,
    sections: Mapping[str, Mapping[str, Any]] | None = None,
    vectorize_mode: str = "vector_entry_point",
) -> Any:
    """An RLlib `PPOConfig` for `env_id` (see the module docs). `env_config`: the
    environment's arguments (`SearoomEnv`'s, e.g. ``{"shield": "hivo"}``); `sections`: keyword
    arguments of the `AlgorithmConfig` methods of `CONFIG_SECTIONS`, e.g. ``{"training":
    {"lr": 3e-4}}``. `vectorize_mode` ``"sync"`` gives RLlib's default wrapping instead (for
    comparisons)."""
    from ray.rllib.algorithms.ppo import PPOConfig

    if vectorize_mode not in VECTORIZE_MODES:
        raise InvalidArgumentError(
            f"vectorize_mode={vectorize_mode!r}: expected one of {VECTORIZE_MODES}"
        )
    _check_seed(seed)
    env_config = dict(env_config or {})
    for key in ("render_mode", "autoreset_mode"):
        # RLlib renders nothing and its sampling loop assumes NEXT_STEP autoreset.
        if key in env_config:
            raise InvalidArgumentError(f"env_config: {key!r} cannot be set for RLlib")
    config = PPOConfig().environment(env_name(env_id), env_config=env_config)
    config = _apply_sections(config, sections, _FIXED)
    return config.env_runners(gym_env_vectorize_mode=vectorize_mode).debugging(seed=seed)


def _check_seed(seed: Any) -> None:
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise InvalidArgumentError(f"seed={seed!r}: must be None or a non-negative int")


def _apply_sections(
    config: Any, sections: Mapping[str, Any] | None, fixed: Mapping[str, tuple[str, ...]]
) -> Any:
    """`config` with each section's method called with its keyword arguments (checked)."""
    sections = dict(sections or {})
    unknown = sorted(set(sections) - set(CONFIG_SECTIONS))
    if unknown:
        raise InvalidArgumentError(
            f"config sections {unknown}: expected some of {list(CONFIG_SECTIONS)}"
        )
    for name, kwargs in sections.items():
        if not isinstance(kwargs, Mapping):
            raise InvalidArgumentError(
                f"config section {name!r}: expected a mapping of arguments, got {kwargs!r}"
            )
        taken = sorted(set(kwargs) & set(fixed.get(name, ())))
        if taken:
            raise InvalidArgumentError(f"config section {name!r}: {taken} are set by searoom")
        try:
            config = getattr(config, name)(**kwargs)
        except TypeError as e:
            raise InvalidArgumentError(f"config section {name!r}: {e}") from None
    return config


#: The name `multiagent_ppo_config` registers its environment creator under (`ray.tune`).
MULTIAGENT_ENV = "searoom_multiagent"
#: The policy id of the one policy every agent shares (no `groups`).
SHARED_POLICY = "shared"
# Set by `multiagent_ppo_config`: RLlib steps multi-agent envs one by one (sync only), and the
# modules are one per policy.
_MA_FIXED = {"env_runners": ("gym_env_vectorize_mode",), "rl_module": ("rl_module_spec",)}


def multiagent_env_creator(env_config: Mapping[str, Any]) -> Any:
    """RLlib's `ParallelPettingZooEnv` around ``searoom.multiagent.parallel_env(**env_config)``.
    A module-level function, so that remote env runners unpickle it by importing searoom."""
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    from searoom.multiagent import parallel_env

    # An EnvContext is a dict: its worker index and the like are attributes, not arguments.
    return ParallelPettingZooEnv(parallel_env(**dict(env_config)))


class PolicyMapping:
    """RLlib's `policy_mapping_fn`: agent name -> policy id, from a fixed table."""

    def __init__(self, table: Mapping[str, str]) -> None:
        self.table = dict(table)

    def __call__(self, agent_id: str, episode: Any = None, **kwargs: Any) -> str:
        try:
            return self.table[agent_id]
        except KeyError:
            raise InvalidArgumentError(
                f"agent {agent_id!r}: in no policy's group (agents: {sorted(self.table)})"
            ) from None


def agent_groups(groups: Any, n_agents: int) -> dict[str, list[int]]:
    """`groups` checked: a mapping from group name (the policy id) to a list of agent indices,
    every agent ``0 .. n_agents - 1`` in exactly one group. Errors name the field."""
    from searoom.multiagent import agent_name

    if not isinstance(groups, Mapping) or not groups:
        raise InvalidArgumentError(
            f"groups: expected a non-empty mapping from group name to agent indices, got {groups!r}"
        )
    owner: dict[int, str] = {}
    out: dict[str, list[int]] = {}
    for name, members in groups.items():
        if not isinstance(name, str) or not name or name == "__all__":
            raise InvalidArgumentError(f"groups: group name {name!r} must be a non-empty string")
        if isinstance(members, str | bytes) or not isinstance(members, list | tuple) or not members:
            raise InvalidArgumentError(
                f"groups[{name!r}]: expected a non-empty list of agent indices, got {members!r}"
            )
        for i in members:
            if isinstance(i, bool) or not isinstance(i, int) or not 0 <= i < n_agents:
                raise InvalidArgumentError(
                    f"groups[{name!r}]: agent index {i!r} is not an int in 0..{n_agents - 1} "
                    f"(n_agents={n_agents})"
                )
            if i in owner:
                raise InvalidArgumentError(
                    f"groups[{name!r}]: agent {i} ({agent_name(i)}) is already in group "
                    f"{owner[i]!r}"
                )
            owner[i] = name
        out[name] = list(members)
    missing = [i for i in range(n_agents) if i not in owner]
    if missing:
        raise InvalidArgumentError(
            f"groups: agents {missing} are in no group (every agent 0..{n_agents - 1} needs one)"
        )
    return out


def multiagent_ppo_config(
    scenario: str | os.PathLike[str] | Mapping[str, Any] = "ma_circle",
    n_agents: int = 4,
    *,
    seed: int | None = 0,
    env_config: Mapping[str, Any] | None = None,
    groups: Mapping[str, Any] | None = None,
    sections: Mapping[str, Mapping[str, Any]] | None = None,
) -> Any:
    """An RLlib `PPOConfig` for `searoom.multiagent.parallel_env(scenario, n_agents,
    **env_config)` through RLlib's `ParallelPettingZooEnv`, registered as `MULTIAGENT_ENV`.

    `groups` None: one policy, `SHARED_POLICY`, for every agent. Otherwise
    ``{group_name: [agent indices]}``, every agent in exactly one group: one policy per group,
    named after it (the scenarios declare no groups; this is where they are chosen).
    `sections` as for `ppo_config` (``rl_module.model_config`` applies to every policy).
    `seed` goes to ``config.debugging(seed=...)``: environment ``i`` of env runner ``w`` is
    reset once with ``seed + w + i``, then continues that seed chain."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec
    from ray.tune.registry import register_env

    from searoom.multiagent import parallel_env

    _check_seed(seed)
    env_config = dict(env_config or {})
    for key in ("scenario", "n_agents"):
        if key in env_config:
            raise InvalidArgumentError(f"env_config: {key!r} is an argument of its own")
    if "render_mode" in env_config:
        raise InvalidArgumentError("env_config: 'render_mode' cannot be set for RLlib")
    if isinstance(scenario, os.PathLike):
        scenario = os.fspath(scenario)
    full = {"scenario": scenario, "n_agents": n_agents, **env_config}
    try:
        # Built once here, so that bad arguments fail before Ray builds any env runner.
        agents = parallel_env(**full).possible_agents
    except TypeError as e:
        raise InvalidArgumentError(f"env_config: {e}") from None
    if groups is None:
        table = {a: SHARED_POLICY for a in agents}
    else:
        checked = agent_groups(groups, len(agents))
        table = {agents[i]: name for name, members in checked.items() for i in members}
    policies = sorted(set(table.values()))

    register_env(MULTIAGENT_ENV, multiagent_env_creator)
    config = PPOConfig().environment(MULTIAGENT_ENV, env_config=full)
    config = _apply_sections(config, sections, _MA_FIXED)
    return (
        config.multi_agent(policies=set(policies), policy_mapping_fn=PolicyMapping(table))
        .rl_module(
            rl_module_spec=MultiRLModuleSpec(
                rl_module_specs={pid: RLModuleSpec() for pid in policies}
            )
        )
        .env_runners(gym_env_vectorize_mode="sync")
        .debugging(seed=seed)
    )


# Where an Algorithm checkpoint keeps the single-agent module.
_MODULE_PATH = ("learner_group", "learner", "rl_module", "default_policy")


class RLlibPolicy(Policy):
    """The RLModule of an RLlib checkpoint (an `Algorithm` checkpoint folder, or the module's
    own folder inside it), acting deterministically; `shield` as `searoom.policies`' deployment
    shields (None: the environment's)."""

    name = "rllib"

    def __init__(self, checkpoint: str | os.PathLike[str], shield: str | None = None) -> None:
        import gymnasium as gym
        from ray.rllib.core.rl_module.rl_module import RLModule

        path = Path(checkpoint)
        if path.joinpath(*_MODULE_PATH).is_dir():
            path = path.joinpath(*_MODULE_PATH)
        if not (path / "module_state.pkl").is_file():
            raise MissingFileError(
                f"RLlib checkpoint {checkpoint}: no single-agent module there (expected "
                f"{'/'.join(_MODULE_PATH)}/module_state.pkl)"
            )
        self.module = RLModule.from_checkpoint(path)
        discrete = isinstance(self.module.action_space, gym.spaces.Discrete)
        super().__init__("discrete" if discrete else "continuous")
        self._dist = self.module.get_inference_action_dist_cls()
        if shield is not None:
            self.env_kwargs.update(shield_kwargs(shield))
            self.shield_name = shield

    def act(self, obs: np.ndarray, seeds: np.ndarray, step: int) -> np.ndarray:
        import torch

        with torch.no_grad():
            out = self.module.forward_inference({"obs": torch.as_tensor(obs, dtype=torch.float32)})
            action = self._dist.from_logits(out["action_dist_inputs"]).to_deterministic().sample()
        a = action.numpy()
        if self.action_type == "discrete":
            return a.astype(np.int64)
        # PPO's actions are normalised to the space, [-1, 1]; a Gaussian's mean can lie beyond.
        return np.clip(a, -1.0, 1.0).astype(np.float32)
