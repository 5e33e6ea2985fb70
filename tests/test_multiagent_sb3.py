"""searoom.sb3.SearoomMultiAgentVecEnv: equal slot for slot to SuperSuit's chain over the
PettingZoo env (black_death_v3, pettingzoo_env_to_vec_env_v1, concat_vec_envs_v1 for
stable-baselines3), and trainable by PPO."""

from __future__ import annotations

import numpy as np
import pytest
import supersuit as ss

import searoom
from searoom.multiagent import parallel_env
from searoom.sb3 import SearoomMultiAgentVecEnv


def supersuit_chain(n_worlds, family, k, **kwargs):
    par = parallel_env(family, n_agents=k, **kwargs)
    venv = ss.pettingzoo_env_to_vec_env_v1(ss.black_death_v3(par))
    return ss.concat_vec_envs_v1(venv, n_worlds, num_cpus=0, base_class="stable_baselines3")


@pytest.mark.parametrize(
    ("family", "k", "kwargs"),
    [
        ("ma_head_on", 2, {"shield": "hivo"}),
        ("ma_crossing", 3, {"shield": "ivo", "reward_weights": {"progress": 2.0}}),
        ("ma_circle", 4, {"shield": "hivo"}),
    ],
)
def test_the_native_batch_equals_the_supersuit_chain_slot_for_slot(family, k, kwargs):
    w, seed = 3, 17
    chain = supersuit_chain(w, family, k, **kwargs)
    native = SearoomMultiAgentVecEnv(w, family, n_agents=k, **kwargs)
    # The chain's SB3 wrapper drops the seed; its inner ConcatVecEnv takes it as seed + w.
    chain_obs, _ = chain.venv.reset(seed=seed)
    native.seed(seed)
    obs = native.reset()
    assert np.array_equal(obs, chain_obs)
    rng = np.random.default_rng(0)
    closings = 0
    for step in range(450):
        # Mostly full ahead on course, which the families point at the goals (every world
        # ends within the run), sometimes at random.
        actions = rng.uniform(-1, 1, (w * k, 2)).astype(np.float32)
        steady = rng.random(w * k) < 0.8
        actions[steady] = (1.0, 0.0)
        c_obs, c_rew, c_done, c_infos = chain.step(actions)
        n_obs, n_rew, n_done, n_infos = native.step(actions)
        assert np.array_equal(n_obs, c_obs), step
        assert n_rew.dtype == c_rew.dtype == np.float32
        assert np.array_equal(n_rew, c_rew), step
        assert np.array_equal(n_done, c_done), step
        for n_info, c_info in zip(n_infos, c_infos, strict=True):
            assert ("terminal_observation" in n_info) == ("terminal_observation" in c_info)
            if "terminal_observation" in n_info:
                assert np.array_equal(
                    n_info["terminal_observation"], c_info["terminal_observation"]
                )
        closings += int(n_done.sum())
    assert closings >= w * k, "every world should close at least once"


def test_the_batch_checks_its_input():
    with pytest.raises(searoom.InvalidArgumentError, match="n_worlds"):
        SearoomMultiAgentVecEnv(0, "ma_circle", n_agents=2)
    with pytest.raises(searoom.InvalidArgumentError, match="n_worlds"):
        SearoomMultiAgentVecEnv(1 << 14, "ma_circle", n_agents=8)
    with pytest.raises(searoom.InvalidArgumentError, match="n_agents"):
        SearoomMultiAgentVecEnv(2, "ma_head_on", n_agents=4)
    for bad in (-1, 2**80, 2.0, True):
        with pytest.raises(searoom.InvalidArgumentError, match="n_worlds"):
            SearoomMultiAgentVecEnv(bad, "ma_circle", n_agents=2)
    with pytest.raises(searoom.InvalidArgumentError, match="threads"):
        SearoomMultiAgentVecEnv(2, "ma_circle", n_agents=2, threads=0)
    venv = SearoomMultiAgentVecEnv(2, "ma_circle", n_agents=2)
    venv.seed(0)
    venv.reset()
    bad = np.zeros((4, 2))
    bad[3, 1] = np.inf
    with pytest.raises(searoom.InvalidArgumentError, match="agent_3"):
        venv.step(bad)
    with pytest.raises(searoom.InvalidArgumentError, match="shape"):
        venv.step(np.zeros((3, 2)))
    obs, rewards, dones, infos = venv.step(np.zeros((4, 2)))
    assert obs.shape == (4, venv.observation_space.shape[0]) and len(infos) == 4
    assert rewards.shape == (4,) and dones.dtype == np.bool_ and not dones.any()


def test_ppo_trains_one_shared_policy_on_the_native_batch():
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    venv = VecMonitor(SearoomMultiAgentVecEnv(2, "ma_circle", n_agents=4, shield="hivo"))
    venv.seed(0)
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=512)
    assert model.num_timesteps >= 512
