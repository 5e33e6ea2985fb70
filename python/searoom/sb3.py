"""The stable-baselines3 `VecEnv` of searoom: N environments stepped together in Rust.

A module of its own because stable-baselines3 imports torch (seconds and hundreds of MiB):
`searoom` and `searoom.vector` import it only when `searoom.vector.SearoomVecEnv` or
`searoom.vector.make_sb3_vec_env` is first used for a searoom id.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np

from searoom._batch import EnvView, as_actions, fill_unstarted, native_batch
from searoom.env import _mapping, _scenario_source, episode_seed, spaces_for
from searoom.exceptions import InvalidArgumentError

try:
    from stable_baselines3.common.vec_env import VecEnv
except ImportError:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        "searoom.sb3.SearoomVecEnv needs stable-baselines3: pip install 'searoom[train]'"
    ) from None

__all__ = ["SearoomVecEnv"]


class SearoomVecEnv(VecEnv):  # type: ignore[misc]
    """
    N searoom environments stepped together in Rust: a stable-baselines3 `VecEnv`.

    Takes `SearoomEnv`'s arguments (`scenario`, `shield`, `action_type`, ...) plus
    `num_envs` and `threads` (0 = one per core). Same-step autoreset: when `dones[i]`,
    `obs[i]` is already the next episode's first observation and `infos[i]` holds
    `terminal_observation`, `TimeLimit.truncated` (truncated and not terminated) and
    `is_success` (goal reached); other `infos[i]` are empty. `seed(s)` seeds environment i
    with `s + i` at the next reset; unseeded environments draw from an entropy-seeded
    generator the first time and then continue their seed chains. Works under
    `VecMonitor`, `VecNormalize` and `evaluate_policy`; `env_is_wrapped` answers False
    (wrap in `VecMonitor` for episode statistics). `get_attr`, `set_attr` and `env_method`
    reach per-environment views with `seed`, `sensing_range`, `state()`, the spaces,
    `render_mode` and any attribute set on them.
    """

    def __init__(
        self,
        num_envs: int = 1,
        scenario: str | os.PathLike[str] | Mapping[str, Any] = "head_on",
        *,
        threads: int = 0,
        env_id: str | None = None,
        **kwargs: Any,
    ) -> None:
        self._native, action_type = native_batch(num_envs, scenario, "same_step", threads, kwargs)
        self._kwargs = {"scenario": scenario, **kwargs}
        self.spec = gym.spec(env_id) if env_id is not None else None
        obs_space, act_space = spaces_for(self._native.observation_len, action_type)
        self.render_mode = None
        self._views: list[EnvView] = []
        super().__init__(int(num_envs), obs_space, act_space)
        self._views = [
            EnvView(self, i, self.observation_space, self.action_space)
            for i in range(self.num_envs)
        ]
        self._started = np.zeros(self.num_envs, dtype=np.bool_)
        self._rng = np.random.default_rng()
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        seeds: list[int | None] = [None if s is None else episode_seed(s) for s in self._seeds]
        self._options = [_mapping("options", o, nesting=False) for o in self._options]
        scenarios = {repr(o.get("scenario")) for o in self._options if "scenario" in o}
        unknown = {k for o in self._options for k in o} - {"scenario"}
        if unknown:
            raise InvalidArgumentError(
                f"unknown reset option(s) {sorted(unknown)}; valid: ['scenario']"
            )
        if scenarios:
            if len(scenarios) != 1 or any("scenario" not in o for o in self._options):
                raise InvalidArgumentError(
                    "set_options: a batch takes one scenario for every environment"
                )
            self._native.set_scenario(_scenario_source(self._options[0]["scenario"]))
        seeds = fill_unstarted(seeds, self._started, self._rng)
        obs = self._native.reset(seeds)
        self._started[:] = True
        self.reset_infos = self._native.sb3_infos()
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = as_actions(actions)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        if self._actions is None:
            raise InvalidArgumentError("step_wait called without step_async")
        actions, self._actions = self._actions, None
        return self._native.step_sb3(actions)

    def close(self) -> None:
        """Nothing to release: the native batch is freed with the object."""

    def _views_at(self, indices: Any) -> list[EnvView]:
        return [self._views[i] for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        if not self._views:  # during VecEnv.__init__, which asks for render_mode
            if attr_name == "render_mode":
                return [None] * self._native.num_envs
            raise AttributeError(attr_name)
        return [getattr(v, attr_name) for v in self._views_at(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        for v in self._views_at(indices):
            setattr(v, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any
    ) -> list[Any]:
        return [
            getattr(v, method_name)(*method_args, **method_kwargs) for v in self._views_at(indices)
        ]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False] * len(self._get_indices(indices))

    def state(self, index: int) -> dict[str, Any]:
        """The true state of environment `index` (as `SearoomEnv.state()`)."""
        return self._native.state(index)

    def __repr__(self) -> str:
        return f"SearoomVecEnv({self._kwargs.get('scenario')!r}, num_envs={self.num_envs})"
