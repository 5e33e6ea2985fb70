"""What both batch classes (`searoom.vector.SearoomVectorEnv`, `searoom.sb3.SearoomVecEnv`)
share: the native batch built from `SearoomEnv`'s arguments, the seeds of environments that
never ran, the actions as an array, and the per-environment views of `call`/`get_attr`."""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np

from searoom import _native
from searoom.env import SearoomEnv, _scenario_source, native_config, unmasked
from searoom.exceptions import InvalidArgumentError, ResetNeededError

# Arguments of SearoomEnv that configure the native environment, with their defaults (the
# scenario and the render arguments excepted: a native batch does not render).
_ENV_DEFAULTS: dict[str, Any] = {
    name: p.default
    for name, p in inspect.signature(SearoomEnv.__init__).parameters.items()
    if p.kind is inspect.Parameter.KEYWORD_ONLY and not name.startswith("render_")
}


def native_batch(
    num_envs: Any, scenario: Any, autoreset: str, threads: Any, kwargs: dict[str, Any]
) -> tuple[_native.Batch, str]:
    """The native batch of `num_envs` environments of `SearoomEnv`'s arguments `kwargs`
    (checked), and its action type."""
    unknown = set(kwargs) - set(_ENV_DEFAULTS)
    if unknown:
        valid = ["num_envs", "scenario", *_ENV_DEFAULTS, "threads"]
        raise TypeError(f"unknown argument(s) {sorted(unknown)}; valid: {valid}")
    if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) or num_envs < 1:
        raise InvalidArgumentError(f"num_envs must be an int >= 1, got {num_envs!r}")
    if isinstance(threads, bool) or not isinstance(threads, int | np.integer) or threads < 0:
        raise InvalidArgumentError(
            f"threads must be an int >= 0 (0: one per core), got {threads!r}"
        )
    args = {**_ENV_DEFAULTS, **kwargs}
    source = _scenario_source(scenario)
    config, shield, params = native_config(**args)
    batch = _native.Batch(int(num_envs), config, shield, params, source, autoreset, int(threads))
    return batch, args["action_type"]


def fill_unstarted(
    seeds: list[int | None], started: np.ndarray, rng: np.random.Generator
) -> list[int | None]:
    """A seed drawn from `rng` for each environment that has no seed and has never run."""
    missing = [i for i, s in enumerate(seeds) if s is None and not started[i]]
    if missing:
        draws = rng.integers(0, 2**63 - 1, size=len(missing))
        for i, d in zip(missing, draws, strict=True):
            seeds[i] = int(d)
    return seeds


def as_actions(actions: Any) -> np.ndarray:
    """`actions` as a numpy array (a masked one only without masked entries)."""
    actions = unmasked("actions", actions)
    if isinstance(actions, np.ndarray):
        return actions
    try:
        return np.asarray(actions)
    except (ValueError, TypeError) as e:
        raise InvalidArgumentError(f"actions cannot be read as an array: {e}") from None


class EnvView:
    """What the per-environment calls of a batch (`call`, `get_attr`, `set_attr`,
    `env_method`) reach for environment `index`: its episode seed, sensing range, true state,
    the single spaces, and attributes set on it."""

    def __init__(self, batch: Any, index: int, observation_space: Any, action_space: Any) -> None:
        self._batch = batch
        self._index = index
        self.render_mode = None
        self.observation_space = observation_space
        self.action_space = action_space
        self.spec = getattr(batch, "spec", None)

    @property
    def unwrapped(self) -> EnvView:
        return self

    def _need_episode(self, what: str) -> None:
        # Both batch classes keep which environments have begun an episode.
        if not self._batch._started[self._index]:
            raise ResetNeededError(
                f"{what} of environment {self._index}: call reset first; no episode has begun"
            )

    @property
    def seed(self) -> int:
        self._need_episode("seed")
        return self._batch._native.seeds()[self._index]

    @property
    def sensing_range(self) -> float:
        self._need_episode("sensing_range")
        return self._batch._native.sensing_range(self._index)

    def state(self) -> dict[str, Any]:
        return self._batch._native.state(self._index)
