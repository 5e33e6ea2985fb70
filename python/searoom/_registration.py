"""Registers the searoom environment ids with Gymnasium (done on ``import searoom``)."""

from __future__ import annotations

import gymnasium as gym

# id -> scenario family. The environment truncates at the scenario's own time limit (it varies
# with the seed), so no TimeLimit wrapper is added.
ENV_IDS: dict[str, str] = {
    "searoom/HeadOn-v0": "head_on",
    "searoom/CrossingGiveWay-v0": "crossing_give_way",
    "searoom/CrossingStandOn-v0": "crossing_stand_on",
    "searoom/Overtaking-v0": "overtaking",
    "searoom/MultiShip-v0": "multi_ship",
    "searoom/Harbour-v0": "harbour",
    "searoom/Imazu-v0": "imazu",
    "searoom/Mixed-v0": "mixed",
}


def register_envs() -> None:
    for env_id, family in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="searoom.env:SearoomEnv",
            vector_entry_point="searoom.vector:make_vector_env",
            max_episode_steps=None,
            kwargs={"scenario": family},
        )
