"""Several learning vessels in one world, as a PettingZoo `ParallelEnv`.

``parallel_env(scenario="ma_circle", n_agents=8, shield="hivo")`` builds K agents named
``agent_0`` ... ``agent_{K-1}``. Each has its own goal, observation (the single-agent
features from its own point of view: the other agents are contacts like any target), action
space, reward terms, cost and shield; ``infos[agent]`` is the single-agent env's info dict
(``shield``, ``reward_terms``, ``cost``, ...). The world, the shields, rewards and
observations all run in Rust (``searoom._native.MultiEnv``); this class converts.

- Scenarios: a multi-agent family (``ma_head_on``: 2 agents; ``ma_crossing`` and
  ``ma_imazu``: 2-4; ``ma_circle``: 1-256, the classic benchmark of agents on a circle with
  antipodal goals), a scenario dict, JSON text or file with an ``agents`` list beside
  ``own_ship`` (agent 0), or a single-agent family for ``n_agents=1``.
- Episode end: an agent that reaches its goal, leaves the bounds or collides is terminated
  and leaves ``agents`` (it stops and disappears: no longer sensed, no longer colliding);
  at the time limit every agent left is truncated. A step with an empty action dict once no
  agent is left returns empty dicts (what SuperSuit's ``black_death_v3`` sends).
- ``reset(options=...)`` accepts a dict (PettingZoo's API test passes one) and reads none of
  it: the scenario is the constructor's.
- Seeds: ``reset(seed=s)`` fixes the scenario, the disturbances and every agent's sensor
  noise, bit for bit; ``reset()`` continues the chain of the last seed (or starts at 0).
- Bad input raises ``searoom.InvalidArgumentError`` naming the agent: a missing or unknown
  agent, an action of the wrong shape, NaN or out of range.

``searoom.sb3.SearoomMultiAgentVecEnv`` steps many such worlds as one stable-baselines3
``VecEnv``, one slot per (world, agent).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from searoom import _native
from searoom._batch import _ENV_DEFAULTS
from searoom.env import _scenario_source, episode_seed, native_config, spaces_for
from searoom.exceptions import InvalidArgumentError

try:
    from pettingzoo import ParallelEnv
except ImportError:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        "searoom.multiagent needs PettingZoo: pip install 'searoom[multiagent]'"
    ) from None

__all__ = ["MULTI_FAMILIES", "SearoomParallelEnv", "agent_name", "parallel_env"]

#: The multi-agent families and the numbers of agents each takes.
MULTI_FAMILIES = {
    "ma_head_on": (2, 2),
    "ma_crossing": (2, 4),
    "ma_imazu": (2, 4),
    "ma_circle": (1, 256),
}


def agent_name(i: int) -> str:
    """The PettingZoo name of agent `i`."""
    return f"agent_{i}"


def native_multi_config(kwargs: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """The native (config, shield) dicts of the environment arguments (as `SearoomEnv` takes
    them: `shield`, `action_type`, `k_obstacles`, ...)."""
    # The single environment's defaults, so that every argument it takes is taken here too.
    args = dict(_ENV_DEFAULTS)
    unknown = sorted(set(kwargs) - set(args) - {"n_ships", "family_params"})
    if unknown:
        raise TypeError(f"unknown argument(s) {unknown}; valid: {sorted(args)}")
    args.update(kwargs)
    config, shield, _ = native_config(**args)
    return config, shield


class SearoomParallelEnv(ParallelEnv):  # type: ignore[misc]
    """K learning vessels in one searoom world (see the module docs)."""

    metadata: ClassVar[dict[str, Any]] = {"name": "searoom_multiagent_v0", "render_modes": []}

    def __init__(
        self,
        scenario: str | os.PathLike[str] | Mapping[str, Any] = "ma_circle",
        n_agents: int = 2,
        **kwargs: Any,
    ) -> None:
        if isinstance(n_agents, bool) or not isinstance(n_agents, int | np.integer):
            raise InvalidArgumentError(f"n_agents must be an int, got {type(n_agents).__name__}")
        config, shield = native_multi_config(kwargs)
        self._init_args = {"scenario": scenario, "n_agents": int(n_agents), **kwargs}
        self._native = _native.MultiEnv(_scenario_source(scenario), int(n_agents), config, shield)
        self.possible_agents = [agent_name(i) for i in range(int(n_agents))]
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.agents: list[str] = []
        self.render_mode = None
        self._discrete = config["action"] == "discrete"
        obs_space, act_space = spaces_for(self._native.observation_len, config["action"])
        self.observation_spaces = {a: obs_space for a in self.possible_agents}
        self.action_spaces = {a: act_space for a in self.possible_agents}

    def __reduce__(self) -> tuple[Any, ...]:
        # Rebuilt from its arguments (the native object does not pickle), as SearoomEnv is.
        return (_rebuild, (self._init_args,))

    def observation_space(self, agent: str) -> spaces.Space[Any]:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space[Any]:
        return self.action_spaces[agent]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        # PettingZoo's API test resets with options of its own making, so they are accepted;
        # none are read (the scenario is the constructor's).
        if options is not None and not isinstance(options, Mapping):
            raise InvalidArgumentError(f"options must be a dict, got {type(options).__name__}")
        obs = self._native.reset(None if seed is None else episode_seed(seed))
        self.agents = list(self.possible_agents)
        observations = {a: obs[i] for i, a in enumerate(self.agents)}
        return observations, {a: {} for a in self.agents}

    def _action_array(self, actions: Mapping[str, Any]) -> np.ndarray:
        """One row per agent (zeros for agents not present), each present agent's action
        checked for its shape here and for its values in Rust."""
        if not isinstance(actions, Mapping):
            raise InvalidArgumentError(
                f"actions must be a dict keyed by agent, got {type(actions).__name__}"
            )
        unknown = [a for a in actions if a not in self.agents]
        if unknown:
            raise InvalidArgumentError(
                f"{unknown[0]}: not an agent present in the world (present: {self.agents})"
            )
        k = len(self.possible_agents)
        out = np.zeros(k, np.int64) if self._discrete else np.zeros((k, 2), np.float64)
        for agent in self.agents:
            if agent not in actions:
                raise InvalidArgumentError(f"{agent}: no action given for a present agent")
            a = actions[agent]
            i = self._index[agent]
            if self._discrete:
                if isinstance(a, bool) or (
                    not isinstance(a, int | np.integer)
                    and not (isinstance(a, np.ndarray) and a.shape == () and a.dtype.kind in "iu")
                ):
                    raise InvalidArgumentError(
                        f"{agent}: a discrete action must be an int, got {type(a).__name__}"
                    )
                out[i] = int(a)
            else:
                arr = np.asarray(a)
                if arr.shape != (2,) or arr.dtype.kind not in "fiu":
                    raise InvalidArgumentError(
                        f"{agent}: a continuous action must be 2 numbers, got shape "
                        f"{arr.shape} of {arr.dtype}"
                    )
                out[i] = arr
        return out

    def step(
        self, actions: Mapping[str, Any]
    ) -> tuple[
        dict[str, np.ndarray],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        if not self.agents and not actions:
            return {}, {}, {}, {}, {}
        array = self._action_array(actions)
        if self._discrete:
            obs, rew, term, trunc, info = self._native.step(discrete=array)
        else:
            obs, rew, term, trunc, info = self._native.step(continuous=array)
        stepped = self.agents
        observations = {a: obs[self._index[a]] for a in stepped}
        rewards = {a: float(rew[self._index[a]]) for a in stepped}
        terminations = {a: bool(term[self._index[a]]) for a in stepped}
        truncations = {a: bool(trunc[self._index[a]]) for a in stepped}
        infos = {a: info[self._index[a]] for a in stepped}
        self.agents = [a for a in stepped if not (terminations[a] or truncations[a])]
        return observations, rewards, terminations, truncations, infos

    def render(self) -> None:
        return None

    def close(self) -> None:
        return None


def _rebuild(args: dict[str, Any]) -> SearoomParallelEnv:
    return SearoomParallelEnv(**args)


def parallel_env(
    scenario: str | os.PathLike[str] | Mapping[str, Any] = "ma_circle",
    n_agents: int = 2,
    **kwargs: Any,
) -> SearoomParallelEnv:
    """A `SearoomParallelEnv` (see the module docs); `kwargs` as `SearoomEnv` takes them
    (`shield`, `action_type`, `k_obstacles`, `reward_weights`, ...)."""
    return SearoomParallelEnv(scenario, n_agents, **kwargs)
