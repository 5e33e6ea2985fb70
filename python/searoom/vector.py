"""Batches of environments for Gymnasium and stable-baselines3."""

from __future__ import annotations

from typing import Any

__all__ = ["make_sb3_vec_env"]


def make_sb3_vec_env(env_id: str, num_envs: int = 1, seed: int | None = None, **env_kwargs: Any):
    """A stable-baselines3 `VecEnv` of `num_envs` copies of the registered `env_id` built with
    `env_kwargs`; `seed` seeds copy `i` with `seed + i`."""
    from stable_baselines3.common.env_util import make_vec_env

    return make_vec_env(env_id, n_envs=num_envs, seed=seed, env_kwargs=env_kwargs)
