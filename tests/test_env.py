"""The Gymnasium environment: API checks, seeding, pickling, info contents, bad input."""

import json
import pathlib
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import searoom
from searoom import InvalidArgumentError, ResetNeededError, SearoomEnv
from searoom.env import DISCRETE_ACTIONS, generate_scenario

IDS = sorted(searoom.ENV_IDS)
ACTION_TYPES = ["continuous", "discrete"]
TRAFFICGEN = (
    pathlib.Path(__file__).parents[1] / "crates/searoom-sim/tests/fixtures/trafficgen/generated"
)


def rollout(env, seed, n_steps=10_000, action_seed=0):
    """(obs, reward, terminated, truncated, info) of every step of one episode."""
    env.action_space.seed(action_seed)
    obs, _ = env.reset(seed=seed)
    out = [(obs, 0.0, False, False, {})]
    for _ in range(n_steps):
        step = env.step(env.action_space.sample())
        out.append(step)
        if step[2] or step[3]:
            break
    return out


def assert_same(a, b):
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            assert_same(a[k], b[k])
    elif isinstance(a, tuple | list):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            assert_same(x, y)
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype
        np.testing.assert_array_equal(a, b)
    else:
        assert a == b or (a != a and b != b), (a, b)


@pytest.mark.parametrize("action_type", ACTION_TYPES)
@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env(env_id, action_type):
    env = gym.make(env_id, action_type=action_type)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("action_type", ACTION_TYPES)
@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env(env_id, action_type):
    sb3_checker = pytest.importorskip(
        "stable_baselines3.common.env_checker",
        reason="stable-baselines3 (and torch) not installed: pip install 'searoom[train]'",
    )
    env = gym.make(env_id, action_type=action_type)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_checker.check_env(env.unwrapped, warn=True)


def test_registered_ids_and_spaces():
    assert IDS == sorted(
        f"searoom/{n}-v0"
        for n in (
            "HeadOn",
            "CrossingGiveWay",
            "CrossingStandOn",
            "Overtaking",
            "MultiShip",
            "Harbour",
            "Imazu",
            "Mixed",
        )
    )
    for env_id in IDS:
        spec = gym.spec(env_id)
        assert spec.vector_entry_point is not None
        assert spec.max_episode_steps is None  # the env truncates at the scenario's limit
    env = gym.make("searoom/HeadOn-v0")
    assert env.action_space == gym.spaces.Box(-1, 1, (2,), np.float32)
    assert env.observation_space == gym.spaces.Box(-1, 1, (12 + 15 * 8,), np.float32)
    env = gym.make("searoom/HeadOn-v0", action_type="discrete", k_obstacles=3)
    assert env.action_space == gym.spaces.Discrete(len(DISCRETE_ACTIONS))
    assert env.observation_space.shape == (12 + 15 * 3,)
    assert len(env.unwrapped.feature_names) == 12 + 15 * 3


def test_multi_ship_has_eight_targets_by_default_and_n_ships_sets_them():
    env = gym.make("searoom/MultiShip-v0")
    env.reset(seed=0)
    assert env.unwrapped.state()["ids"].shape == (9,)
    env = gym.make("searoom/MultiShip-v0", n_ships=3)
    env.reset(seed=0)
    assert env.unwrapped.state()["ids"].shape == (4,)


def test_vector_entry_point():
    envs = gym.make_vec("searoom/HeadOn-v0", num_envs=2, vectorization_mode="vector_entry_point")
    obs, _ = envs.reset(seed=3)
    assert obs.shape == (2, 132) and obs.dtype == np.float32
    obs, rewards, *_ = envs.step(envs.action_space.sample())
    assert obs.shape == (2, 132) and rewards.shape == (2,)
    envs.close()


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_same_seed_same_episode(env_id, action_type):
    a = rollout(gym.make(env_id, action_type=action_type).unwrapped, seed=7, n_steps=300)
    b = rollout(gym.make(env_id, action_type=action_type).unwrapped, seed=7, n_steps=300)
    assert len(a) > 1
    assert_same(a, b)
    c = rollout(gym.make(env_id, action_type=action_type).unwrapped, seed=8, n_steps=300)
    assert not np.array_equal(a[0][0], c[0][0])


def test_reset_without_seed_continues_the_generator():
    env = gym.make("searoom/HeadOn-v0").unwrapped
    first, _ = env.reset(seed=1)
    second, _ = env.reset()
    assert not np.array_equal(first, second)
    again, _ = env.reset(seed=1)
    np.testing.assert_array_equal(first, again)


def test_pickle_round_trip():
    env = gym.make("searoom/MultiShip-v0", n_ships=4, shield="vo", k_obstacles=5).unwrapped
    env.reset(seed=2)
    env.step(env.action_space.sample())
    clone = pickle.loads(pickle.dumps(env))
    assert clone.observation_space == env.observation_space
    assert_same(rollout(clone, seed=5, n_steps=50), rollout(env, seed=5, n_steps=50))
    wrapped = pickle.loads(pickle.dumps(gym.make("searoom/Harbour-v0", action_type="discrete")))
    wrapped.reset(seed=0)
    wrapped.step(0)


def test_reward_terms_sum_to_the_reward_and_cost_follows_the_events():
    env = gym.make("searoom/Mixed-v0").unwrapped
    names = set(searoom._native.reward_term_names())
    costs = 0
    for seed in range(3):
        for obs, reward, _, _, info in rollout(env, seed=seed, n_steps=400)[1:]:
            assert env.observation_space.contains(obs)
            terms = info["reward_terms"]
            assert set(terms) == names == set(info["reward_terms_raw"])
            assert reward == pytest.approx(sum(terms.values()), abs=1e-9)
            expected = info["collision"] or info["near_miss"] or any(info["violations"].values())
            assert info["cost"] == (1.0 if expected else 0.0)
            costs += info["cost"]
            shield = info["shield"]
            for key in ("commanded", "executed"):
                assert shield[key].shape == (2,) and shield[key].dtype == np.float64
            assert shield["correction"] == pytest.approx(
                np.linalg.norm(shield["executed"] - shield["commanded"]), abs=1e-9
            )
    assert costs > 0  # a random policy meets some near miss or rule violation


def test_reward_weights_scale_the_terms():
    base = rollout(gym.make("searoom/HeadOn-v0").unwrapped, seed=4, n_steps=20)
    heavy = rollout(
        gym.make("searoom/HeadOn-v0", reward_weights={"progress": 3.0}).unwrapped,
        seed=4,
        n_steps=20,
    )
    for b, h in zip(base[1:], heavy[1:], strict=True):
        assert h[4]["reward_terms"]["progress"] == pytest.approx(
            3 * b[4]["reward_terms"]["progress"]
        )


def hold_course(shield, seeds=range(20)):
    """Collisions, infeasible steps and interventions of full speed on the initial course."""
    env = gym.make("searoom/HeadOn-v0", shield=shield).unwrapped
    collisions = infeasible = interventions = 0
    for seed in seeds:
        env.reset(seed=seed)
        while True:
            _, _, terminated, truncated, info = env.step(np.array([1.0, 0.0], np.float32))
            collisions += info["collision"]
            infeasible += info["shield"]["infeasible"]
            interventions += info["shield"]["intervened"]
            if terminated or truncated:
                break
    return collisions, infeasible, interventions


def test_unshielded_holding_course_head_on_collides():
    collisions, _, interventions = hold_course("off")
    assert collisions > 0 and interventions == 0


@pytest.mark.parametrize("mode", ["vo", "ivo", "hivo"])
def test_the_shield_prevents_the_collisions_of_holding_course_head_on(mode):
    collisions, infeasible, interventions = hold_course(mode)
    assert interventions > 0
    assert collisions == 0 or infeasible > 0


def shield_steps(**kwargs):
    env = gym.make("searoom/HeadOn-v0", **kwargs).unwrapped
    return [s[4]["shield"] for s in rollout(env, seed=3, n_steps=300)[1:]]


def test_shield_arguments_reach_the_shield():
    assert all(s["n_rules"] == 0 for s in shield_steps(colreg_constraints=False))
    assert any(s["n_rules"] > 0 for s in shield_steps(colreg_constraints=True))
    assert all(
        s["n_cones"] == 0 for s in shield_steps(shield_horizon=1e-3, shield_config={"range": 1.0})
    )
    bare = sum(s["correction"] for s in shield_steps(inflation="none"))
    inflated = sum(s["correction"] for s in shield_steps(inflation="d_safe"))
    assert bare != inflated


def test_sensing_range_argument_and_default():
    env = SearoomEnv("head_on", sensing_range=250.0)
    env.reset(seed=0)
    assert env.sensing_range == 250.0
    env = SearoomEnv("head_on")
    env.reset(seed=0)
    assert env.sensing_range == 1000.0  # the USV scenarios' COLREG release range


def test_episodes_continue_after_a_collision_when_asked():
    env = SearoomEnv("head_on", shield="off", terminate_on_collision=False)
    for seed in range(20):
        env.reset(seed=seed)
        steps = []
        while True:
            step = env.step(np.array([1.0, 0.0], np.float32))
            steps.append(step)
            if step[2] or step[3]:
                break
        hits = [i for i, s in enumerate(steps) if s[4]["collision"]]
        if hits:
            assert not steps[hits[0]][2]  # the collision did not end the episode
            assert len(steps) > hits[0] + 1
            assert steps[hits[0]][4]["reward_terms"]["collision"] == -100.0
            return
    pytest.fail("no seed collided")


def test_state_arrays():
    env = gym.make("searoom/Harbour-v0").unwrapped
    env.reset(seed=1)
    s = env.state()
    n = s["ids"].shape[0]
    for key in ("ids", "polygon_starts", "disc_obstacles", "polygon_obstacles"):
        assert s[key].dtype == np.uint32, key
    assert s["roles"].dtype == np.uint8 and s["encounters"].dtype == np.uint8
    for key in ("x", "y", "headings", "speeds", "lengths", "beams", "collision_radii"):
        assert s[key].dtype == np.float64 and s[key].shape == (n,), key
    assert s["roles"][0] == 0  # own ship first
    assert np.all(s["collision_radii"] > 0) and np.all(s["lengths"] >= s["beams"])
    assert s["disc_x"].shape == s["disc_radii"].shape and s["disc_x"].size > 0
    assert s["polygon_starts"][-1] == s["polygon_x"].size
    assert searoom._native.ship_role_names()[0] == "own"
    before = s["x"].copy()
    env.step(np.zeros(2, np.float32))
    assert not np.array_equal(env.state()["x"], before)


@pytest.mark.parametrize("path", sorted(TRAFFICGEN.glob("*.json")), ids=lambda p: p.stem)
def test_trafficgen_situation_through_options(path):
    env = gym.make("searoom/HeadOn-v0").unwrapped
    obs, _ = env.reset(seed=0, options={"scenario": path})
    assert env.observation_space.contains(obs)
    env.step(np.zeros(2, np.float32))
    obs2, _ = env.reset(seed=0, options={"scenario": str(path)})
    np.testing.assert_array_equal(obs, obs2)


def test_scenario_dict_and_file(tmp_path):
    scenario = generate_scenario("crossing_give_way", 11)
    env = SearoomEnv(scenario=scenario)
    from_dict, _ = env.reset(seed=0)
    path = tmp_path / "s.json"
    path.write_text(json.dumps(scenario))
    from_file, _ = SearoomEnv(scenario="head_on").reset(seed=0, options={"scenario": path})
    np.testing.assert_array_equal(from_dict, from_file)
    assert env.state()["ids"].shape == (2,)


def test_docstring_documents_every_feature_term_and_manoeuvre():
    doc = SearoomEnv.__doc__
    for section in (
        "Description",
        "Action Space",
        "Observation Space",
        "Rewards",
        "Starting State",
        "Episode End",
        "Arguments",
        "Version History",
    ):
        assert f"## {section}" in doc, section
    own, slot = searoom._native.feature_table()
    for name, *_ in own + slot:
        assert f"`{name}`" in doc, name
    for name, weight in searoom._native.default_reward_weights().items():
        assert f"| `{name}` |" in doc and f"| {weight:g} |" in doc, name
    for name in DISCRETE_ACTIONS:
        assert f"`{name}`" in doc, name
    assert "port" in doc and "starboard" in doc
    # Every row of every Markdown table has as many cells as its header.
    tables, current = [], []
    for line in (raw.strip() for raw in doc.splitlines()):
        if line.startswith("|"):
            current.append(line)
        elif current:
            tables.append(current)
            current = []
    assert len(tables) == 4
    for table in tables:
        assert {row.count("|") for row in table} == {table[0].count("|")}, table[0]


def test_unknown_ids_raise():
    with pytest.raises(gym.error.NameNotFound):
        gym.make("searoom/HeadOnn-v0")
    with pytest.raises(gym.error.VersionNotFound):
        gym.make("searoom/HeadOn-v9")


def test_numpy_scalars_are_accepted_as_arguments():
    env = SearoomEnv(
        "multi_ship", k_obstacles=np.int64(4), n_ships=np.int32(3), shield_horizon=np.float32(60)
    )
    assert env.observation_space.shape == (12 + 15 * 4,)
    with pytest.raises(InvalidArgumentError, match="not a number"):
        SearoomEnv(reward_weights={"goal": object()})


# --- bad input ---------------------------------------------------------------------------------


@pytest.fixture
def continuous():
    env = gym.make("searoom/HeadOn-v0").unwrapped
    env.reset(seed=0)
    return env


@pytest.mark.parametrize(
    ("action", "match"),
    [
        (np.zeros(3, np.float32), "shape"),
        (np.zeros((2, 1), np.float32), "shape"),
        (np.zeros((1, 2), np.float64), "shape"),
        (np.array([np.nan, 0.0], np.float32), r"action\[0\].*NaN"),
        (np.array([0.0, np.inf]), r"action\[1\].*infinite"),
        (np.array([0.0, -np.inf]), r"action\[1\]"),
        (np.array([1.5, 0.0], np.float32), r"outside \[-1, 1\]"),
        (np.array([0.0, -1.0001]), r"outside \[-1, 1\]"),
        (np.array([0, 1]), "dtype"),
        (np.array([0.0, 0.5], np.float16), "dtype"),
        ([0.0, 0.5], "numpy array"),
        (3, "numpy array"),
    ],
)
def test_bad_continuous_actions(continuous, action, match):
    obs_before = continuous.state()
    with pytest.raises(InvalidArgumentError, match=match):
        continuous.step(action)
    assert_same(continuous.state(), obs_before)  # a rejected action does not advance


@pytest.mark.parametrize("action", [-1, 9, 100, 1.0, True, np.array([1]), np.float64(2.0), "1"])
def test_bad_discrete_actions(action):
    env = gym.make("searoom/HeadOn-v0", action_type="discrete").unwrapped
    env.reset(seed=0)
    with pytest.raises(InvalidArgumentError, match="discrete action"):
        env.step(action)


def test_discrete_actions_accept_ints_and_numpy_integers():
    env = gym.make("searoom/HeadOn-v0", action_type="discrete").unwrapped
    env.reset(seed=0)
    for a in (0, np.int64(1), np.uint8(2), np.array(3), np.int32(8)):
        env.step(a)


def test_step_before_reset_and_after_the_end():
    env = SearoomEnv("head_on")
    with pytest.raises(ResetNeededError, match="reset"):
        env.step(np.zeros(2, np.float32))
    with pytest.raises(gym.error.ResetNeeded):
        gym.make("searoom/HeadOn-v0").step(np.zeros(2, np.float32))
    env.reset(seed=0)
    while True:
        *_, terminated, truncated, _ = env.step(np.array([1.0, 0.0], np.float32))
        if terminated or truncated:
            break
    with pytest.raises(ResetNeededError, match="ended"):
        env.step(np.zeros(2, np.float32))
    assert issubclass(ResetNeededError, RuntimeError)


def test_unknown_kwargs_list_the_valid_names():
    with pytest.raises(TypeError, match="shield_horizon"):
        gym.make("searoom/HeadOn-v0", shield_horizn=60.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"shield": "vo2"}, "shield"),
        ({"action_type": "box"}, "action_type"),
        ({"inflation": "big"}, "inflation"),
        ({"k_obstacles": 2000}, "k_obstacles"),
        ({"k_obstacles": -1}, "invalid value"),
        ({"sensing_range": -5.0}, "sensing_range"),
        ({"sensing_range": float("nan")}, r"config.sensing_range. is NaN"),
        ({"reward_weights": {"goal": float("inf")}}, r"config.rewards.goal. is NaN or infinite"),
        ({"reward_weights": {"progres": 1.0}}, "progres"),
        ({"reward_weights": {"goal": -1.0}}, "goal"),
        ({"colreg_rewards": {"clear_turn_deg": 0.0}}, "clear_turn_deg"),
        ({"shield_horizon": 0.0}, "horizon"),
        ({"shield_config": {"rnage": 1.0}}, "rnage"),
        ({"n_ships": 0}, "n_ships"),
        ({"family_params": {"behavior": "colreg"}}, "behavior"),
        ({"render_mode": "humans"}, "render_mode"),
        ({"scenario": 3}, "scenario"),
    ],
)
def test_bad_arguments(kwargs, match):
    with pytest.raises(InvalidArgumentError, match=match):
        SearoomEnv(**kwargs)


def test_unknown_scenario_names_and_malformed_files(tmp_path):
    env = SearoomEnv("head_on")
    with pytest.raises(InvalidArgumentError, match=r"unknown scenario.*head_on"):
        env.reset(seed=0, options={"scenario": "head_onn"})
    with pytest.raises(InvalidArgumentError, match="unknown scenario"):
        SearoomEnv("nowhere").reset(seed=0)
    bad = tmp_path / "bad.json"
    bad.write_text("{ not json")
    with pytest.raises(InvalidArgumentError, match="JSON"):
        env.reset(seed=0, options={"scenario": bad})
    scenario = generate_scenario("head_on", 1)
    scenario["own_shipp"] = scenario.pop("own_ship", {})
    with pytest.raises(InvalidArgumentError, match="own_ship"):
        env.reset(seed=0, options={"scenario": scenario})
    toml = tmp_path / "bad.toml"
    toml.write_text("dt = [")
    with pytest.raises(InvalidArgumentError, match="TOML"):
        env.reset(seed=0, options={"scenario": toml})
    # A failed reset leaves no episode to step.
    with pytest.raises(ResetNeededError):
        env.step(np.zeros(2, np.float32))


def test_returned_observations_are_fresh_arrays():
    env = gym.make("searoom/MultiShip-v0").unwrapped
    obs0, _ = env.reset(seed=0)
    kept = obs0.copy()
    obs1, *_ = env.step(np.zeros(2, np.float32))
    assert obs1 is not obs0 and not np.shares_memory(obs0, obs1)
    np.testing.assert_array_equal(obs0, kept)


def test_a_failed_reset_keeps_the_previous_scenario():
    env = SearoomEnv("crossing_stand_on")
    first, _ = env.reset(seed=0)
    with pytest.raises(InvalidArgumentError):
        env.reset(seed=0, options={"scenario": "no_such_family"})
    again, _ = env.reset(seed=0)
    np.testing.assert_array_equal(first, again)


def test_unknown_reset_options_are_rejected():
    with pytest.raises(InvalidArgumentError, match="scenarios"):
        SearoomEnv().reset(seed=0, options={"scenarios": "head_on"})


def test_runs_in_worker_processes():
    # AsyncVectorEnv pickles the factories into subprocesses, as SB3's SubprocVecEnv does.
    envs = gym.make_vec("searoom/MultiShip-v0", num_envs=2, vectorization_mode="async")
    try:
        obs, _ = envs.reset(seed=0)
        local = gym.make("searoom/MultiShip-v0").unwrapped
        first, _ = local.reset(seed=0)
        np.testing.assert_array_equal(obs[0], first)
        obs, rewards, *_ = envs.step(envs.action_space.sample())
        assert obs.shape == (2, 132) and np.all(np.isfinite(rewards))
    finally:
        envs.close()


def test_an_unpickled_env_needs_a_reset():
    env = SearoomEnv("overtaking")
    env.reset(seed=0)
    clone = pickle.loads(pickle.dumps(env))
    with pytest.raises(ResetNeededError):
        clone.step(np.zeros(2, np.float32))


def test_pickle_keeps_the_arguments_as_given(tmp_path):
    """A pickled environment is its constructor's arguments (Gymnasium's EzPickle): a copy
    rebuilds itself from them, a scenario file included."""
    path = tmp_path / "head_on.json"
    path.write_text(json.dumps(generate_scenario("head_on", 3)))
    env = SearoomEnv(path, shield="vo", reward_weights={"goal": 2.0})
    state = env.__getstate__()
    assert state["_ezpickle_args"] == ()
    assert state["_ezpickle_kwargs"]["scenario"] == path
    assert state["_ezpickle_kwargs"]["shield"] == "vo"
    assert state["_ezpickle_kwargs"]["reward_weights"] == {"goal": 2.0}
    clone = pickle.loads(pickle.dumps(env))
    np.testing.assert_array_equal(clone.reset(seed=4)[0], env.reset(seed=4)[0])


def test_tracked_inflation_and_rogue_traffic_reach_the_simulation():
    # Exact sensing: the tracked bound is zero, so the shield acts as with d_safe.
    exact = shield_steps(inflation="tracked")
    assert [s["correction"] for s in exact] == [
        s["correction"] for s in shield_steps(inflation="d_safe")
    ]
    assert all(s["max_inflation"] == 0.0 for s in exact)
    rough = gym.make(
        "searoom/HeadOn-v0",
        family_params={"rough": True, "behaviour": "rogue"},
        inflation="tracked",
        shield_config={"tracked_confidence": 0.9, "tracked_lookahead": 5.0},
    ).unwrapped
    steps = rollout(rough, seed=1, n_steps=50)
    assert len(steps) > 1
    # The tracks' confidence bound, in metres: positive on noisy tracks, and only with tracked.
    bounds = [info["shield"]["max_inflation"] for *_, info in steps[1:]]
    assert all(b >= 0.0 for b in bounds) and max(bounds) > 0.0
    d_safe = gym.make(
        "searoom/HeadOn-v0", family_params={"rough": True}, inflation="d_safe"
    ).unwrapped
    assert all(info["shield"]["max_inflation"] == 0.0 for *_, info in rollout(d_safe, 1, 50)[1:])
    with pytest.raises(InvalidArgumentError, match="tracked_confidence"):
        gym.make("searoom/HeadOn-v0", shield_config={"tracked_confidence": 1.0}).reset(seed=0)
