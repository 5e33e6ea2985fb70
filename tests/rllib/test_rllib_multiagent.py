"""RLlib PPO over the PettingZoo env (ParallelPettingZooEnv): the env creator, the checks of
agent groups, and short trainings with one shared policy and with one policy per group (one
with the same seed twice, which must repeat)."""

import math

import numpy as np
import pytest

pytest.importorskip("ray.rllib")

from ray.rllib.env.env_context import EnvContext
from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

from searoom.exceptions import InvalidArgumentError
from searoom.multiagent import SearoomParallelEnv, parallel_env
from searoom.rllib import (
    MULTIAGENT_ENV,
    SHARED_POLICY,
    agent_groups,
    multiagent_env_creator,
    multiagent_ppo_config,
)

SEED = 7
K = 4
GROUPS = {"even": [0, 2], "odd": [1, 3]}
# Two env runner iterations of 256 steps each: ma_circle episodes with an untrained policy end
# at the time limit, 200 steps, so the first iteration already finishes one episode.
TINY = {
    "env_runners": {
        "num_env_runners": 1,
        "num_envs_per_env_runner": 1,
        "rollout_fragment_length": 128,
    },
    "training": {"train_batch_size_per_learner": 256, "minibatch_size": 128, "num_epochs": 1},
    "rl_module": {"model_config": {"fcnet_hiddens": [16]}},
}


def test_the_env_creator_wraps_the_parallel_env():
    # RLlib passes an EnvContext (a dict with the worker's index as an attribute).
    ctx = EnvContext({"scenario": "ma_circle", "n_agents": K, "shield": "hivo"}, worker_index=1)
    env = multiagent_env_creator(ctx)
    assert isinstance(env, ParallelPettingZooEnv)
    assert isinstance(env.par_env, SearoomParallelEnv)
    assert sorted(env.observation_space) == [f"agent_{i}" for i in range(K)]
    obs, _ = env.reset(seed=SEED)
    ref = parallel_env("ma_circle", n_agents=K, shield="hivo")
    want, _ = ref.reset(seed=SEED)
    for a in want:
        np.testing.assert_array_equal(obs[a], want[a])
    actions = {a: np.array([0.5, -0.2], np.float32) for a in want}
    _, rewards, terminated, truncated, _ = env.step(actions)
    _, want_rewards, _, _, _ = ref.step(actions)
    assert rewards == want_rewards
    assert terminated["__all__"] is False and truncated["__all__"] is False


def test_agent_groups_and_config_refuse_bad_input():
    assert agent_groups(GROUPS, K) == GROUPS
    bad = [
        (None, "groups: expected a non-empty mapping"),
        ({}, "groups: expected a non-empty mapping"),
        ({"": [0, 1, 2, 3]}, "group name ''"),
        ({"a": 0}, r"groups\['a'\]: expected a non-empty list"),
        ({"a": []}, r"groups\['a'\]: expected a non-empty list"),
        ({"a": [0, 1, 2, 4]}, r"groups\['a'\]: agent index 4"),
        ({"a": [0, 1, 2, True]}, r"groups\['a'\]: agent index True"),
        ({"a": [0, 1], "b": [1, 2, 3]}, r"groups\['b'\]: agent 1 \(agent_1\) is already"),
        ({"a": [0, 1], "b": [3]}, r"agents \[2\] are in no group"),
    ]
    for groups, match in bad:
        with pytest.raises(InvalidArgumentError, match=match):
            agent_groups(groups, K)
        if groups is not None:  # None is the shared policy in the config
            with pytest.raises(InvalidArgumentError, match=match):
                multiagent_ppo_config("ma_circle", K, groups=groups)
    for kwargs, match in [
        ({"env_config": {"n_agents": 3}}, "'n_agents' is an argument of its own"),
        ({"env_config": {"no_such_arg": 1}}, "no_such_arg"),
        ({"env_config": {"render_mode": "human"}}, "render_mode"),
        ({"sections": {"env_runners": {"gym_env_vectorize_mode": "sync"}}}, "set by searoom"),
        ({"sections": {"rl_module": {"rl_module_spec": None}}}, "set by searoom"),
        ({"sections": {"training": {"no_such_arg": 1}}}, "no_such_arg"),
        ({"seed": -3}, "seed=-3"),
    ]:
        with pytest.raises(InvalidArgumentError, match=match):
            multiagent_ppo_config("ma_circle", K, **kwargs)
    with pytest.raises(InvalidArgumentError, match="n_agents"):
        multiagent_ppo_config("ma_head_on", 3)


def train(groups, seed=SEED, iterations=2):
    """`iterations` of PPO; the remote env runner's first observations, the results."""
    config = multiagent_ppo_config(
        "ma_circle", K, seed=seed, env_config={"shield": "hivo"}, groups=groups, sections=TINY
    )
    assert config.env == MULTIAGENT_ENV
    algo = config.build_algo()
    try:
        # The first observations of the remote env runner's first episode.
        first = algo.env_runner_group.foreach_env_runner(
            lambda r: r.sample(num_timesteps=8)[0].get_observations(0),
            local_env_runner=False,
        )
        results = [algo.train() for _ in range(iterations)]
    finally:
        algo.stop()
    return first, results


def losses(result):
    return {
        pid: {k: m[k] for k in ("total_loss", "policy_loss", "vf_loss")}
        for pid, m in result["learners"].items()
        if pid != "__all_modules__"
    }


def test_ppo_trains_one_shared_policy_and_repeats_with_the_same_seed(ray_address):
    first, results = train(None)
    # Remote env runner 1 seeds its world with SEED + 1, as config.debugging promises.
    want, _ = parallel_env("ma_circle", n_agents=K, shield="hivo").reset(seed=SEED + 1)
    assert sorted(first[0]) == sorted(want)
    for a in want:
        np.testing.assert_array_equal(first[0][a], want[a])
    last = results[-1]
    assert sorted(last["learners"]) == ["__all_modules__", SHARED_POLICY]
    runners = last["env_runners"]
    assert math.isfinite(runners["episode_return_mean"])
    assert sorted(runners["module_episode_returns_mean"]) == [SHARED_POLICY]
    assert sorted(runners["agent_episode_returns_mean"]) == [f"agent_{i}" for i in range(K)]
    # The first iteration reports the 8 steps sampled before it too.
    assert [r["env_runners"]["num_env_steps_sampled"] for r in results] == [8 + 256, 256]
    assert all(math.isfinite(v) for m in losses(last).values() for v in m.values())

    _, again = train(None)
    assert [losses(r) for r in again] == [losses(r) for r in results]
    assert again[-1]["env_runners"]["episode_return_mean"] == runners["episode_return_mean"]


def test_ppo_trains_one_policy_per_group(ray_address):
    _, results = train(GROUPS, iterations=1)
    result = results[0]
    assert sorted(result["learners"]) == ["__all_modules__", "even", "odd"]
    modules = result["env_runners"]["module_episode_returns_mean"]
    assert sorted(modules) == ["even", "odd"]
    assert all(math.isfinite(v) for v in modules.values())
    agents = result["env_runners"]["agent_episode_returns_mean"]
    # A policy's episode return is the sum of its agents' (every episode has all four).
    for name, members in GROUPS.items():
        total = sum(agents[f"agent_{i}"] for i in members)
        assert modules[name] == pytest.approx(total), (name, modules, agents)
