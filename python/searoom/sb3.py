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

__all__ = ["SearoomMultiAgentVecEnv", "SearoomVecEnv"]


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


class SearoomMultiAgentVecEnv(VecEnv):  # type: ignore[misc]
    """
    W multi-agent searoom worlds of K agents each as one stable-baselines3 `VecEnv` of
    `W * K` slots (slot `w * K + i` is agent `i` of world `w`), stepped in Rust with the GIL
    released: one shared policy trains every vessel at once.

    Takes `searoom.multiagent.parallel_env`'s arguments (`scenario`, `n_agents`, `shield`,
    `action_type`, ...) plus `n_worlds` and `threads`. Slots follow PettingZoo's black-death
    convention exactly as SuperSuit's `black_death_v3` + `pettingzoo_env_to_vec_env_v1` +
    `concat_vec_envs_v1(..., base_class="stable_baselines3")` chain gives it (and equal to
    it slot for slot for the same seeds): a present agent's slot gets its observation and
    reward and is not done on its own; an agent that has left gets zero observations and
    reward 0; once a world's episode is over (every agent has left, or the time limit
    truncated it), its next step is its closing step: actions ignored, every slot of the
    world done with reward 0, `infos[i]["terminal_observation"]` zeros and
    `infos[i]["TimeLimit.truncated"]` False, and `obs[i]` the next episode's first
    observation. Other infos are empty (`searoom.multiagent` gives the per-agent reports).
    `seed(s)` seeds world `w` with `s + w` at the next reset (the chain's `reset(seed=s)`);
    an unseeded first reset draws the worlds' seeds from an entropy-seeded generator, later
    ones continue each world's chain.
    """

    def __init__(
        self,
        n_worlds: int = 1,
        scenario: str | os.PathLike[str] | Mapping[str, Any] = "ma_circle",
        n_agents: int = 2,
        *,
        threads: int = 2,
        **kwargs: Any,
    ) -> None:
        from searoom import _native
        from searoom.multiagent import native_multi_config

        config, shield = native_multi_config(kwargs)
        self._native = _native.MultiBatch(
            _scenario_source(scenario), n_worlds, n_agents, config, shield, threads
        )
        self._kwargs = {"scenario": scenario, "n_agents": n_agents, **kwargs}
        obs_space, act_space = spaces_for(self._native.observation_len, config["action"])
        self.render_mode = None
        self.n_worlds, self.n_agents = self._native.n_worlds, self._native.n_agents
        super().__init__(self._native.n_slots, obs_space, act_space)
        self._discrete = config["action"] == "discrete"
        self._started = False
        self._actions: np.ndarray | None = None
        self._zeros = np.zeros(obs_space.shape, np.float32)

    def reset(self) -> np.ndarray:
        base = self._seeds[0] if self._seeds else None
        if base is None and not self._started:
            base = int(np.random.default_rng().integers(2**63))
        obs = self._native.reset(None if base is None else episode_seed(base))
        self._started = True
        self.reset_infos = [{} for _ in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        if self._discrete:
            a = np.asarray(actions)
            if a.dtype.kind not in "iu":
                raise InvalidArgumentError(f"actions: expected integers, got {a.dtype}")
            self._actions = np.ascontiguousarray(a.reshape(-1), dtype=np.int64)
        else:
            a = as_actions(actions)
            if a.dtype.kind not in "fiu":
                raise InvalidArgumentError(f"actions: expected numbers, got {a.dtype}")
            self._actions = np.ascontiguousarray(a, dtype=np.float64)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        if self._actions is None:
            raise InvalidArgumentError("step_wait called without step_async")
        actions, self._actions = self._actions, None
        obs, rewards, dones, closed = self._native.step(actions)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        k = self.n_agents
        for w in np.flatnonzero(closed):
            for slot in range(w * k, (w + 1) * k):
                infos[slot] = {
                    "terminal_observation": self._zeros.copy(),
                    "TimeLimit.truncated": False,
                }
        return obs, rewards, dones, infos

    def close(self) -> None:
        """Nothing to release: the native batch is freed with the object."""

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        if attr_name == "render_mode":
            return [None] * len(self._get_indices(indices))
        raise AttributeError(attr_name)

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        raise AttributeError(f"{attr_name}: the slots of a multi-agent batch have no attributes")

    def env_method(
        self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any
    ) -> list[Any]:
        raise AttributeError(f"{method_name}: the slots of a multi-agent batch have no methods")

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False] * len(self._get_indices(indices))

    def __repr__(self) -> str:
        return (
            f"SearoomMultiAgentVecEnv({self._kwargs.get('scenario')!r}, "
            f"n_worlds={self.n_worlds}, n_agents={self.n_agents})"
        )
