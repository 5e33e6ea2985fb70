"""RLlib on searoom's native batch: what RLlib's env runner gets from it (NEXT_STEP autoreset,
dicts of arrays for infos), that its episodes are those of single environments, seeding
through config.debugging(seed=...), and searoom.rllib's checks."""

import numpy as np
import pytest

pytest.importorskip("ray.rllib")

from gymnasium.vector import AutoresetMode
from ray.rllib.env.single_agent_env_runner import SingleAgentEnvRunner

from searoom.env import SearoomEnv
from searoom.exceptions import InvalidArgumentError, MissingFileError
from searoom.rllib import RLlibPolicy, env_name, init_ray, ppo_config
from searoom.vector import SearoomVectorEnv

ENV = "searoom/MultiShip-v0"
SEED = 11
# A small PPO that still does a full iteration: sampling, the learner's update, metrics.
TINY = {
    "env_runners": {
        "num_env_runners": 1,
        "num_envs_per_env_runner": 2,
        "rollout_fragment_length": 32,
    },
    "training": {"train_batch_size_per_learner": 64, "minibatch_size": 32, "num_epochs": 1},
    "rl_module": {"model_config": {"fcnet_hiddens": [16]}},
}


def tag_env_index(episode, env_index, **_):
    episode.custom_data["env_index"] = env_index


def same(a, b, where):
    """`a` (what RLlib recorded) equals `b` (the single environment's), nested dicts too."""
    if isinstance(b, dict):
        assert isinstance(a, dict) and sorted(a) == sorted(b), (where, sorted(a), sorted(b))
        for k in b:
            same(a[k], b[k], f"{where}.{k}")
    else:
        assert np.array_equal(np.asarray(a), np.asarray(b)), (where, a, b)


def test_the_env_runner_steps_the_native_batch_and_its_episodes_are_single_envs():
    n = 2
    config = ppo_config(
        ENV,
        seed=SEED,
        env_config={"shield": "hivo"},
        sections={"env_runners": {"num_env_runners": 0, "num_envs_per_env_runner": n}},
    ).callbacks(on_episode_start=tag_env_index)
    runner = SingleAgentEnvRunner(config=config)
    try:
        batch = runner.env.unwrapped
        assert type(batch) is SearoomVectorEnv and batch.num_envs == n
        # What RLlib's loop assumes: it never reads final_obs, and treats the step after an
        # episode's last as that environment's reset.
        assert batch.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
        # Episodes last at most 640 steps here: 700 steps each cross a boundary in both.
        episodes = runner.sample(num_timesteps=700 * n, random_actions=True)
    finally:
        runner.stop()

    for i in range(n):
        mine = [e for e in episodes if e.custom_data["env_index"] == i]
        assert sum(e.is_done for e in mine) >= 1 and not mine[-1].is_done, [len(e) for e in mine]
        env = SearoomEnv("multi_ship", shield="hivo")
        for k, ep in enumerate(mine):
            # The local env runner (worker index 0) seeds its batch with SEED: environment i
            # starts with SEED + i and then continues its seed chain.
            obs, _ = env.reset(seed=SEED + i) if k == 0 else env.reset()
            observations, infos = ep.get_observations(), ep.get_infos()
            same(observations[0], obs, f"env {i} episode {k} reset")
            assert infos[0] == {}  # NEXT_STEP: no info for a reset, in the batch's masks too
            for t, action in enumerate(ep.get_actions()):
                obs, reward, terminated, truncated, info = env.step(action)
                same(observations[t + 1], obs, f"env {i} episode {k} step {t} obs")
                assert ep.get_rewards()[t] == reward
                same(infos[t + 1], info, f"env {i} episode {k} step {t} info")
                last = t == len(ep) - 1
                if not (last and ep.is_done):
                    assert not (terminated or truncated), (i, k, t)
            if ep.is_done:
                assert (ep.is_terminated, ep.is_truncated) == (terminated, truncated)


def first_samples_and_metrics(seed):
    algo = ppo_config(ENV, seed=seed, env_config={"shield": "hivo"}, sections=TINY).build_algo()
    try:
        envs = algo.env_runner_group.foreach_env_runner(
            lambda r: (type(r.env.unwrapped).__name__, r.env.unwrapped.metadata["autoreset_mode"]),
            local_env_runner=False,
        )
        samples = algo.env_runner_group.foreach_env_runner(
            lambda r: [
                (e.custom_data, e.get_observations(), e.get_actions(), e.get_rewards())
                for e in r.sample(num_timesteps=32)
            ],
            local_env_runner=False,
        )
        result = algo.train()
    finally:
        algo.stop()
    learner = result["learners"]["default_policy"]
    metrics = {k: learner[k] for k in ("total_loss", "policy_loss", "vf_loss", "entropy")}
    metrics["steps"] = result["env_runners"]["num_env_steps_sampled"]
    return envs, samples[0], metrics


def test_the_same_seed_gives_the_same_run(ray_address):
    envs, first, metrics = first_samples_and_metrics(SEED)
    # Remote env runners import searoom from the "searoom:" id and step the native batch.
    assert envs == [("SearoomVectorEnv", AutoresetMode.NEXT_STEP)]
    # The remote env runner is worker 1: its environment i starts with SEED + 1 + i.
    starts = sorted(np.asarray(s[1][0]).tobytes() for s in first)
    expected = sorted(
        SearoomEnv("multi_ship", shield="hivo").reset(seed=SEED + 1 + i)[0].tobytes()
        for i in range(2)
    )
    assert starts == expected
    envs2, first2, metrics2 = first_samples_and_metrics(SEED)
    assert envs2 == envs
    assert len(first2) == len(first) == 2
    for a, b in zip(first, first2, strict=True):
        for x, y in zip(a[1:], b[1:], strict=True):
            np.testing.assert_array_equal(x, y)
    assert metrics2 == metrics, (metrics, metrics2)
    # The iteration's 64 steps and the 32 sampled before it, reported together.
    assert np.isfinite(metrics["total_loss"]) and metrics["steps"] == 32 + 64


def test_searoom_rllib_refuses_bad_settings(monkeypatch):
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    assert env_name(ENV) == env_name(f"searoom:{ENV}") == f"searoom:{ENV}"
    with pytest.raises(InvalidArgumentError, match="CartPole"):
        env_name("CartPole-v1")
    bad = [
        ({"sections": {"exploration_typo": {}}}, "exploration_typo"),
        ({"sections": {"training": {"no_such_arg": 1}}}, "no_such_arg"),
        ({"sections": {"training": 3}}, "mapping"),
        ({"sections": {"env_runners": {"gym_env_vectorize_mode": "sync"}}}, "set by searoom"),
        ({"env_config": {"render_mode": "rgb_array"}}, "render_mode"),
        ({"env_config": {"autoreset_mode": "same_step"}}, "autoreset_mode"),
        ({"seed": -1}, "seed"),
        ({"seed": True}, "seed"),
        ({"vectorize_mode": "async"}, "vectorize_mode"),
    ]
    for kwargs, match in bad:
        with pytest.raises(InvalidArgumentError, match=match):
            ppo_config(ENV, **kwargs)
    with pytest.raises(InvalidArgumentError, match="cluster"):
        init_ray("127.0.0.1:1", num_cpus=2)
    with pytest.raises(InvalidArgumentError, match="num_cpus"):
        init_ray(None, num_cpus=0)


def test_an_rllib_policy_needs_a_module_checkpoint(tmp_path):
    with pytest.raises(MissingFileError, match="no single-agent module"):
        RLlibPolicy(tmp_path)
