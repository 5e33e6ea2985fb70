"""Batches of environments stepped together in Rust, for Gymnasium and stable-baselines3.

Both classes hold one native batch (`searoom._native.Batch`): N worlds stepped in parallel
(rayon, above a work threshold) with the GIL released, observations written into one
contiguous array. Environment `i` of a batch reset with `seed` runs exactly the episodes of a
`SearoomEnv` reset with `seed + i` and then reset without a seed after each episode (the seed
chain of `SearoomEnv.reset`), so a batch reproduces N independent environments.

- `SearoomVectorEnv`: a `gymnasium.vector.VectorEnv`, the `vector_entry_point` of every
  registered id: `gymnasium.make_vec(id, num_envs=N)` builds it. Autoreset NEXT_STEP by
  default (`autoreset_mode=AutoresetMode.SAME_STEP` and `DISABLED` are supported); infos are
  dicts of arrays with `_key` masks, the single environment's keys nested the same way.
- `SearoomVecEnv`: a stable-baselines3 `VecEnv`, defined in `searoom.sb3` (imported, and
  stable-baselines3 with torch, on the first use of the name here; same-step autoreset,
  `infos[i]["terminal_observation"]`, `infos[i]["TimeLimit.truncated"]`, `is_success`);
  `make_sb3_vec_env(id, num_envs, seed)` builds it for a registered id.

Nothing returned is overwritten by a later step while anything holds it: a batch fills the
arrays and dicts of an earlier step again only once no one holds any of them (no reference, no
weak reference, the arrays' shapes and flags as made), else it makes new ones.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from searoom._batch import EnvView, as_actions, fill_unstarted, native_batch
from searoom.env import SearoomEnv, _mapping, _scenario_source, episode_seed, spaces_for
from searoom.exceptions import InvalidArgumentError, ResetNeededError

# SearoomVecEnv is imported from searoom.sb3 on first use (the module's __getattr__): it
# imports torch.
__all__ = ["SearoomVecEnv", "SearoomVectorEnv", "make_sb3_vec_env", "make_vector_env"]  # noqa: F822

_AUTORESET_NAMES = {
    AutoresetMode.NEXT_STEP: "next_step",
    AutoresetMode.SAME_STEP: "same_step",
    AutoresetMode.DISABLED: "disabled",
}


def _seed_list(seed: int | Sequence[int | None] | None, n: int) -> list[int | None]:
    """Per-environment seeds as Gymnasium's vector reset takes them: None, an int (env i gets
    seed + i) or one entry per environment."""
    if seed is None:
        return [None] * n
    if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
        return [episode_seed(int(seed) + i) for i in range(n)]
    seeds = list(seed)
    if len(seeds) != n:
        raise InvalidArgumentError(f"seed has {len(seeds)} entries, expected num_envs={n}")
    return [None if s is None else episode_seed(s) for s in seeds]


class SearoomVectorEnv(VectorEnv):
    """
    N searoom environments stepped together in Rust: a Gymnasium `VectorEnv`.

    `SearoomVectorEnv(num_envs, scenario, **kwargs)` takes the arguments of `SearoomEnv`
    (`shield`, `action_type`, `k_obstacles`, ... except `render_mode`, which must be None:
    `gymnasium.make_vec(id, num_envs=N, render_mode="rgb_array")` gives a `SyncVectorEnv` of
    rendering environments instead),
    plus `autoreset_mode` (`AutoresetMode.NEXT_STEP`, the default, `SAME_STEP` or `DISABLED`)
    and `threads` (worker threads, 0 = one per core). `gymnasium.make_vec(id, num_envs=N)`
    builds it for a registered id.

    - Spaces: `single_observation_space`/`single_action_space` are `SearoomEnv`'s; the batched
      spaces have a leading axis N.
    - `reset(seed=None | int | list, options=None)`: an int seeds environment i with `seed + i`;
      `None` continues each environment's seed chain (environments that never ran draw from
      `np_random`). Options: `scenario` (a family name, scenario dict or file path, for every
      environment from this reset on) and `reset_mask` (a bool array: reset only those).
    - `step(actions)`: actions of shape (N, 2) float32/float64 in [-1, 1], or (N,) integers for
      discrete ids. Returns `(obs (N, D) float32, rewards (N,) float64, terminations,
      truncations, infos)`.
    - Infos: `SearoomEnv`'s keys, each an array over the batch with a boolean `_key` mask
      (nested for `reward_terms`, `reward_terms_raw`, `violations`, `shield`; the masks of one
      dict are one shared read-only array). NEXT_STEP: an
      environment reset in this step has no info (mask False), reward 0 and both flags False.
      SAME_STEP: an environment that ended has its last observation in `infos["final_obs"]`
      (an object array) and its info in `infos["final_info"]`, under `_final_obs` /
      `_final_info` masks.
    - `call("state")` gives every environment's true state (`state(i)` one), `call`,
      `get_attr` and `set_attr` reach per-environment views (`seed`, `sensing_range`, the
      single spaces, attributes set on them). No rendering: use `SearoomEnv` or a
      `vectorization_mode="sync"` batch for pictures.
    """

    metadata: dict[str, Any] = {  # noqa: RUF012 - Gymnasium's class attribute
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_modes": [],
    }

    def __init__(
        self,
        num_envs: int = 1,
        scenario: str | os.PathLike[str] | Mapping[str, Any] = "head_on",
        *,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        threads: int = 0,
        render_mode: str | None = None,
        max_episode_steps: int | None = None,
        **kwargs: Any,
    ) -> None:
        if render_mode is not None:
            raise InvalidArgumentError(
                f"render_mode={render_mode!r}: a vector env does not render; use None "
                "(render single environments with SearoomEnv)"
            )
        if max_episode_steps is not None:
            raise InvalidArgumentError(
                "max_episode_steps: searoom truncates at the scenario's own time limit; "
                "set the scenario's time_limit instead"
            )
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise InvalidArgumentError(
                f"autoreset_mode={autoreset_mode!r}: expected one of "
                f"{[m.value for m in AutoresetMode]}"
            ) from None
        self._native, action_type = native_batch(
            num_envs, scenario, _AUTORESET_NAMES[mode], threads, kwargs
        )
        self._kwargs = {"scenario": scenario, **kwargs}
        self.num_envs = int(num_envs)
        self.render_mode = None
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.single_observation_space, self.single_action_space = spaces_for(
            self._native.observation_len, action_type
        )
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._started = np.zeros(self.num_envs, dtype=np.bool_)
        self._ready = False
        self._views = [
            EnvView(self, i, self.single_observation_space, self.single_action_space)
            for i in range(self.num_envs)
        ]

    @property
    def threads(self) -> int:
        """Worker threads used above the work threshold."""
        return self._native.threads

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Resets every environment (or those of `options["reset_mask"]`); see the class
        docs for seeds and options. Returns `(obs, {})`."""
        seeds = _seed_list(seed, self.num_envs)
        if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            super().reset(seed=int(seed))
        options = _mapping("options", options, nesting=False)
        unknown = set(options) - {"scenario", "reset_mask"}
        if unknown:
            raise InvalidArgumentError(
                f"unknown reset option(s) {sorted(unknown)}; valid: ['reset_mask', 'scenario']"
            )
        if "scenario" in options:
            self._native.set_scenario(_scenario_source(options["scenario"]))
        mask = options.get("reset_mask")
        if mask is not None:
            if not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_):
                raise InvalidArgumentError(
                    f"reset_mask must be a numpy bool array of shape ({self.num_envs},)"
                )
            if not self._ready and not mask.all():
                raise InvalidArgumentError("the first reset must reset every environment")
            seeds = fill_unstarted(seeds, self._started, self.np_random)
            obs = self._native.reset_masked(mask, seeds)
            self._started |= mask
        else:
            seeds = fill_unstarted(seeds, self._started, self.np_random)
            obs = self._native.reset(seeds)
            self._started[:] = True
        self._ready = True
        return obs, {}

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One decision interval of every environment (see the class docs)."""
        obs, rewards, terminated, truncated, infos, final_info = self._native.step_gym(
            as_actions(actions)
        )
        if final_info is not None:  # same-step autoreset: the ended episodes' last step
            ended = self._native.ended()
            final_obs = np.full(self.num_envs, None, dtype=object)
            rows = self._native.final_obs()
            for i in np.flatnonzero(ended):  # only the few that ended
                final_obs[i] = rows[i]
            infos["final_obs"], infos["_final_obs"] = final_obs, ended
            infos["final_info"], infos["_final_info"] = final_info, ended.copy()
        return obs, rewards, terminated, truncated, infos

    def state(self, index: int) -> dict[str, Any]:
        """The true state of environment `index` (as `SearoomEnv.state()`)."""
        return self._native.state(index)

    def seeds(self) -> list[int]:
        """The episode seed of each environment's present episode; raises
        `ResetNeededError` before the first `reset`."""
        if not self._ready:
            raise ResetNeededError("seeds: call reset first; no episode has begun")
        return self._native.seeds()

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Per environment: the method `name` called with the arguments, or the attribute
        `name` (`state`, `seed`, `sensing_range`, `render_mode`, the single spaces, or any
        attribute set with `set_attr`). The native batch does not render: `call("render")`
        raises; render single environments (`SearoomEnv(render_mode="rgb_array")`) or a
        `vectorization_mode="sync"` batch."""
        if name == "render":
            raise InvalidArgumentError(
                "the native batch does not render; use SearoomEnv(render_mode='rgb_array') or "
                "gymnasium.make_vec(..., vectorization_mode='sync', render_mode='rgb_array')"
            )
        out = []
        for view in self._views:
            value = getattr(view, name)
            out.append(value(*args, **kwargs) if callable(value) else value)
        return tuple(out)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """The attribute `name` of every environment (see `call`)."""
        return tuple(getattr(view, name) for view in self._views)

    def set_attr(self, name: str, values: list[Any] | tuple[Any, ...] | Any) -> None:
        """Sets the attribute `name` of every environment: one value each, or one for all."""
        if not isinstance(values, list | tuple):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise InvalidArgumentError(
                f"set_attr: {len(values)} values for num_envs={self.num_envs}"
            )
        for view, value in zip(self._views, values, strict=True):
            setattr(view, name, value)

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release: the native batch is freed with the object."""

    def __repr__(self) -> str:
        return f"SearoomVectorEnv({self._kwargs.get('scenario')!r}, num_envs={self.num_envs})"


def make_vector_env(
    num_envs: int = 1, *, render_mode: str | None = None, **kwargs: Any
) -> VectorEnv:
    """The `vector_entry_point` of every registered id: the native `SearoomVectorEnv`, or,
    when a `render_mode` is asked for (the native batch does not render), Gymnasium's
    `SyncVectorEnv` of rendering `SearoomEnv`s stepped in turn (the same episodes, slower)."""
    if render_mode is None:
        return SearoomVectorEnv(num_envs, **kwargs)
    kwargs.pop("max_episode_steps", None)  # the environment truncates itself
    mode = kwargs.pop("autoreset_mode", AutoresetMode.NEXT_STEP)
    return gym.vector.SyncVectorEnv(
        [lambda: SearoomEnv(render_mode=render_mode, **kwargs) for _ in range(num_envs)],
        autoreset_mode=mode,
    )


def _registered_kwargs(env_id: str) -> dict[str, Any] | None:
    """The registered kwargs of a searoom id (None for other ids)."""
    spec = gym.spec(env_id)
    entry = spec.entry_point
    if entry is SearoomEnv or entry == "searoom.env:SearoomEnv":
        return dict(spec.kwargs)
    return None


def make_sb3_vec_env(
    env_id: str, num_envs: int = 1, seed: int | None = None, **env_kwargs: Any
) -> Any:
    """A stable-baselines3 `VecEnv` of `num_envs` copies of the registered `env_id` built
    with `env_kwargs`: the native `SearoomVecEnv` for searoom ids, SB3's `DummyVecEnv` for any
    other id (for comparisons). `seed` seeds copy `i` with `seed + i`."""
    kwargs = _registered_kwargs(env_id)
    if kwargs is None:
        from stable_baselines3.common.env_util import make_vec_env

        return make_vec_env(env_id, n_envs=num_envs, seed=seed, env_kwargs=env_kwargs)
    kwargs.update(env_kwargs)
    if kwargs.pop("render_mode", None) is not None:
        raise InvalidArgumentError("render_mode: a stable-baselines3 batch does not render")
    from searoom.sb3 import SearoomVecEnv

    venv = SearoomVecEnv(num_envs, env_id=env_id, **kwargs)
    if seed is not None:
        venv.seed(seed)
    return venv


def __getattr__(name: str) -> Any:
    if name == "SearoomVecEnv":
        from searoom.sb3 import SearoomVecEnv

        return SearoomVecEnv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
