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
- `init_ray(address, num_cpus)`: starts a local Ray instance limited to `num_cpus` (default:
  the CPUs this process may use), without the dashboard, or connects to the cluster at
  `address` (default: the ``RAY_ADDRESS`` environment variable), so one script runs
  unchanged on a laptop and on a cluster started with ``ray start --head``.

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
    "RLlibPolicy",
    "env_name",
    "init_ray",
    "local_cpus",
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
        ctx = ray.init(address=address)
    else:
        n = local_cpus() if num_cpus is None else num_cpus
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise InvalidArgumentError(f"num_cpus={num_cpus!r}: must be an int of at least 1")
        # "local": a new instance even where a `ray start` cluster runs on this machine.
        ctx = ray.init(address="local", num_cpus=n, include_dashboard=False)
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
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise InvalidArgumentError(f"seed={seed!r}: must be None or a non-negative int")
    env_config = dict(env_config or {})
    for key in ("render_mode", "autoreset_mode"):
        # RLlib renders nothing and its sampling loop assumes NEXT_STEP autoreset.
        if key in env_config:
            raise InvalidArgumentError(f"env_config: {key!r} cannot be set for RLlib")
    sections = dict(sections or {})
    unknown = sorted(set(sections) - set(CONFIG_SECTIONS))
    if unknown:
        raise InvalidArgumentError(
            f"config sections {unknown}: expected some of {list(CONFIG_SECTIONS)}"
        )
    config = PPOConfig().environment(env_name(env_id), env_config=env_config)
    for name, kwargs in sections.items():
        if not isinstance(kwargs, Mapping):
            raise InvalidArgumentError(
                f"config section {name!r}: expected a mapping of arguments, got {kwargs!r}"
            )
        fixed = sorted(set(kwargs) & set(_FIXED.get(name, ())))
        if fixed:
            raise InvalidArgumentError(f"config section {name!r}: {fixed} are set by searoom")
        try:
            config = getattr(config, name)(**kwargs)
        except TypeError as e:
            raise InvalidArgumentError(f"config section {name!r}: {e}") from None
    return config.env_runners(gym_env_vectorize_mode=vectorize_mode).debugging(seed=seed)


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
