"""The multi-agent environment (searoom.multiagent) against PettingZoo's own checks and the
single-agent env, and its stable-baselines3 batch against SuperSuit's chain over it."""

from __future__ import annotations

import json

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

import searoom
from searoom.multiagent import MULTI_FAMILIES, parallel_env

FAMILIES = [("ma_head_on", 2), ("ma_crossing", 3), ("ma_imazu", 4), ("ma_circle", 8)]


@pytest.mark.parametrize(("family", "k"), FAMILIES)
def test_the_parallel_env_passes_pettingzoo_api_test(family, k):
    parallel_api_test(parallel_env(family, n_agents=k), num_cycles=400)


def test_a_discrete_parallel_env_passes_pettingzoo_api_test():
    parallel_api_test(parallel_env("ma_crossing", n_agents=2, action_type="discrete"), 200)


@pytest.mark.parametrize(("family", "k"), FAMILIES[:2])
def test_the_parallel_env_passes_pettingzoo_seed_test(family, k):
    parallel_seed_test(lambda: parallel_env(family, n_agents=k), num_cycles=300)


def rollout(env, seed, steps=10_000):
    """Every step's dicts of an episode with a fixed pseudo-random action stream."""
    rng = np.random.default_rng(7)
    obs, _ = env.reset(seed=seed)
    trace = [obs]
    for _ in range(steps):
        if not env.agents:
            break
        actions = {a: rng.uniform(-1, 1, 2) for a in env.agents}
        trace.append(env.step(actions))
    return trace


def same(a, b):
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b)
    return a == b or (a != a and b != b)  # NaN in infos (bearings) equal to themselves


def test_a_seed_fixes_the_episode_and_another_seed_changes_it():
    a = rollout(parallel_env("ma_circle", n_agents=5), 3)
    assert same(a, rollout(parallel_env("ma_circle", n_agents=5), 3))
    assert not same(a, rollout(parallel_env("ma_circle", n_agents=5), 4))


def test_one_agent_is_the_single_agent_env():
    multi = parallel_env("head_on", n_agents=1, shield="ivo")
    single = searoom.SearoomEnv("head_on", shield="ivo")
    obs_m, _ = multi.reset(seed=9)
    obs_s, _ = single.reset(seed=9)
    rng = np.random.default_rng(0)
    assert np.array_equal(obs_m["agent_0"], obs_s)
    while multi.agents:
        a = rng.uniform(-1, 1, 2)
        o, r, te, tr, info = multi.step({"agent_0": a})
        o_s, r_s, te_s, tr_s, info_s = single.step(a)
        assert np.array_equal(o["agent_0"], o_s)
        assert (r["agent_0"], te["agent_0"], tr["agent_0"]) == (r_s, te_s, tr_s)
        assert same(info["agent_0"], info_s)


def test_each_agent_reports_its_own_shield_and_agents_leave():
    env = parallel_env("ma_crossing", n_agents=4, shield="hivo")
    env.reset(seed=1)
    left, steps = set(), 0
    while env.agents:
        present = list(env.agents)
        _, rewards, term, trunc, infos = env.step({a: np.array([1.0, 0.0]) for a in present})
        assert set(infos) == set(present) == set(rewards)
        for a in present:
            assert {"shield", "cost", "reward_terms", "goal_reached"} <= infos[a].keys()
            assert isinstance(infos[a]["shield"]["infeasible"], bool)
            if term[a] or trunc[a]:
                left.add(a)
                assert a not in env.agents
        steps += 1
    assert left == set(env.possible_agents) and steps > 10
    assert env.step({}) == ({}, {}, {}, {}, {})


def test_bad_input_names_the_agent():
    env = parallel_env("ma_circle", n_agents=3)
    env.reset(seed=0)
    ok = {a: np.zeros(2) for a in env.agents}
    with pytest.raises(searoom.InvalidArgumentError, match="agent_2: action\\[1\\]"):
        env.step({**ok, "agent_2": np.array([0.0, np.nan])})
    with pytest.raises(searoom.InvalidArgumentError, match="agent_1: action\\[0\\] = 2"):
        env.step({**ok, "agent_1": np.array([2.0, 0.0])})
    with pytest.raises(searoom.InvalidArgumentError, match="agent_0: no action"):
        env.step({"agent_1": np.zeros(2), "agent_2": np.zeros(2)})
    with pytest.raises(searoom.InvalidArgumentError, match="agent_7: not an agent"):
        env.step({**ok, "agent_7": np.zeros(2)})
    with pytest.raises(searoom.InvalidArgumentError, match="agent_1: a continuous action"):
        env.step({**ok, "agent_1": np.zeros(3)})
    # Nothing moved: the next good step is the first.
    _, _, _, _, infos = env.step(ok)
    assert infos["agent_0"]["step"] == 1
    with pytest.raises(searoom.InvalidArgumentError, match="n_agents") as e:
        parallel_env("ma_head_on", n_agents=3)
    assert e.value.path == "scenario.params.n_agents"
    with pytest.raises(searoom.InvalidArgumentError, match="n_agents"):
        parallel_env("ma_circle", n_agents=0)
    with pytest.raises(searoom.InvalidArgumentError, match="n_agents must be an int"):
        parallel_env("ma_circle", n_agents=2.0)


def test_a_scenario_file_declares_its_agents_and_errors_name_the_field(tmp_path):
    doc = searoom.env.generate_scenario("head_on", 0)
    doc["targets"] = []
    own = doc["own_ship"]
    other = json.loads(json.dumps(own))
    other["ship"]["position"] = [own["goal"][0], own["goal"][1]]
    other["ship"]["heading"] = own["ship"]["heading"] + np.pi
    other["goal"] = own["ship"]["position"]
    doc["agents"] = [other]
    env = parallel_env(doc, n_agents=2)
    obs, _ = env.reset(seed=0)
    assert set(obs) == {"agent_0", "agent_1"}
    path = tmp_path / "two.json"
    path.write_text(json.dumps(doc))
    assert set(parallel_env(str(path), n_agents=2).reset(seed=0)[0]) == {"agent_0", "agent_1"}
    with pytest.raises(searoom.InvalidArgumentError, match="2 learning ships") as e:
        parallel_env(doc, n_agents=3).reset(seed=0)
    assert e.value.path == "scenario.agents"
    doc["agents"][0]["goal"] = other["ship"]["position"]
    with pytest.raises(searoom.InvalidArgumentError) as e:
        parallel_env(doc, n_agents=2)
    assert e.value.path == "scenario.agents[0].goal"
    doc["agents"][0]["goal"] = own["goal"]
    x, y = own["ship"]["position"]
    doc["agents"][0]["ship"]["position"] = [x + 1.0, y]
    with pytest.raises(searoom.InvalidArgumentError, match="collision with own_ship") as e:
        parallel_env(doc, n_agents=2)
    assert e.value.path == "scenario.agents[0].ship.position"


def test_the_families_are_the_native_ones():
    for family, (lo, hi) in MULTI_FAMILIES.items():
        for k in {lo, min(hi, 64)}:
            env = parallel_env(family, n_agents=k)
            assert len(env.reset(seed=0)[0]) == k
        with pytest.raises(searoom.InvalidArgumentError):
            parallel_env(family, n_agents=hi + 1)


def test_the_env_pickles_as_its_arguments():
    import pickle

    env = parallel_env("ma_circle", n_agents=3, shield="ivo")
    copy = pickle.loads(pickle.dumps(env))
    assert same(rollout(env, 2, 50), rollout(copy, 2, 50))


def test_the_single_agent_env_rejects_a_scenario_with_agents():
    doc = searoom.env.generate_scenario("head_on", 0)
    other = json.loads(json.dumps(doc["own_ship"]))
    other["ship"]["position"] = [other["ship"]["position"][0] + 50.0, other["ship"]["position"][1]]
    doc["agents"] = [other]
    with pytest.raises(searoom.InvalidArgumentError, match="multi-agent") as e:
        searoom.SearoomEnv(doc).reset(seed=0)
    assert e.value.path == "scenario.agents"
