"""Bad input at the native boundary (issue 20): sizes, file kinds, physical ranges, finite steps,
scenario files read once, and a goal at the start. Each raises the documented exception naming
the field, never aborts, hangs or returns garbage."""

import json
import math
import os
import signal
import sys
from contextlib import contextmanager

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from searoom.env import SearoomEnv, generate_scenario
from searoom.exceptions import InvalidArgumentError, ResetNeededError
from searoom.vector import SearoomVectorEnv

MAX_TRAIL = 100_000
MAX_ENVS = 1 << 16
MAX_THREADS = 1024


@contextmanager
def deadline(seconds=20):
    """Fails the test instead of hanging it (a FIFO blocks `open` until a writer comes)."""
    if sys.platform == "win32":
        yield
        return

    def fire(*_):
        raise TimeoutError("blocked")

    old = signal.signal(signal.SIGALRM, fire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


# ------------------------------------------------------------------ sizes


@pytest.mark.parametrize("trail", [10**10, 10**12, 2**64, 2**70, -1, 1, MAX_TRAIL + 1])
def test_render_trail_beyond_the_bound_names_it(trail):
    with pytest.raises(InvalidArgumentError, match=rf"render_trail={trail}.*2\.\.={MAX_TRAIL}"):
        SearoomEnv("multi_ship", render_mode="rgb_array", render_trail=trail)


def test_render_trail_at_the_bound_allocates_as_the_episode_goes():
    env = SearoomEnv("multi_ship", render_mode="rgb_array", render_trail=MAX_TRAIL)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    assert env.render().shape == (600, 600, 3)


@pytest.mark.parametrize(
    ("size", "match"),
    [
        ((16384, 16384), r"render_size\[0\]\*render_size\[1\]=268435456.*67108864"),
        ((2**64, 10), r"render_size\[0\]=18446744073709551616.*1\.\.=16384"),
        ((10, -1), r"render_size\[1\]=-1.*1\.\.=16384"),
    ],
)
def test_render_size_beyond_the_bound_names_it(size, match):
    with pytest.raises(InvalidArgumentError, match=match):
        SearoomEnv("head_on", render_mode="rgb_array", render_size=size)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"threads": 2**70}, rf"threads=1180591620717411303424.*0\.\.={MAX_THREADS}"),
        ({"threads": MAX_THREADS + 1}, rf"threads={MAX_THREADS + 1}.*0\.\.={MAX_THREADS}"),
        ({"num_envs": MAX_ENVS + 1}, rf"num_envs={MAX_ENVS + 1}.*1\.\.={MAX_ENVS}"),
        ({"num_envs": 2**64}, rf"num_envs=18446744073709551616.*1\.\.={MAX_ENVS}"),
        ({"n_ships": 10**6}, "n_ships"),
        ({"k_obstacles": 10**6}, "k_obstacles"),
    ],
)
def test_vector_sizes_beyond_the_bound_name_the_field(kwargs, match):
    args = {"num_envs": 2, **kwargs}
    with pytest.raises(InvalidArgumentError, match=match):
        SearoomVectorEnv(args.pop("num_envs"), "multi_ship", **args)


@pytest.mark.parametrize("index", [-1, 2, 2**64, -(2**70)])
def test_vector_index_out_of_range_names_it(index):
    vec = SearoomVectorEnv(2, "head_on")
    vec.reset(seed=0)
    with pytest.raises(InvalidArgumentError, match=r"index=.*0\.\.=1"):
        vec.state(index)
    with pytest.raises(InvalidArgumentError, match=r"index=.*0\.\.=1"):
        vec._native.sensing_range(index)


@settings(max_examples=60, deadline=None)
@given(st.integers(min_value=-(2**200), max_value=2**200))
def test_any_int_as_a_size_is_taken_or_refused_by_name(n):
    """Over every int: a size inside its bound is taken, anything else is an
    InvalidArgumentError naming the argument (never OverflowError or MemoryError)."""
    try:
        SearoomEnv("head_on", render_mode="rgb_array", render_trail=n)
        assert n == 0 or 2 <= n <= MAX_TRAIL
    except InvalidArgumentError as e:
        assert "render_trail" in str(e) and not (n == 0 or 2 <= n <= MAX_TRAIL)
    # In range, a crew or a batch is built only when small.
    if 0 <= n <= 2:
        SearoomVectorEnv(1, "head_on", threads=n)
    if not 0 <= n <= MAX_THREADS:
        with pytest.raises(InvalidArgumentError, match="threads"):
            SearoomVectorEnv(1, "head_on", threads=n)
    if not 1 <= n <= MAX_ENVS:
        with pytest.raises(InvalidArgumentError, match="num_envs"):
            SearoomVectorEnv(n, "head_on")


# ------------------------------------------------------------------ file kinds


def _kinds(tmp_path):
    fifo = tmp_path / "f.json"
    os.mkfifo(fifo)
    kinds = [(fifo, "a FIFO"), (tmp_path, "a directory")]
    if os.path.exists("/dev/null"):
        kinds.append(("/dev/null", "a device"))
    return kinds


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_non_regular_files_are_refused_without_blocking(tmp_path):
    for path, kind in _kinds(tmp_path):
        with deadline():
            with pytest.raises(InvalidArgumentError, match=f"not a regular file but {kind}"):
                SearoomEnv("head_on").reset(seed=0, options={"scenario": path})
            with pytest.raises(InvalidArgumentError, match=f"not a regular file but {kind}"):
                SearoomEnv(path)
            with pytest.raises(InvalidArgumentError, match=f"not a regular file but {kind}"):
                SearoomVectorEnv(2, path)


def test_a_missing_scenario_file_is_file_not_found(tmp_path):
    missing = tmp_path / "no_such.json"
    with pytest.raises(FileNotFoundError, match=r"no_such\.json"):
        SearoomEnv(missing)
    with pytest.raises(FileNotFoundError, match=r"no_such\.json"):
        SearoomEnv("head_on").reset(seed=0, options={"scenario": str(missing)})
    with pytest.raises(FileNotFoundError, match=r"no_such\.json"):
        SearoomVectorEnv(2, missing)
    # A bare word is a misspelt family name, not a file.
    with pytest.raises(InvalidArgumentError, match="unknown scenario"):
        SearoomEnv("head_onn")


def test_a_scenario_file_is_read_once_by_both_envs(tmp_path):
    path = tmp_path / "s.json"
    first = generate_scenario("head_on", 1)
    path.write_text(json.dumps(first))
    env, vec = SearoomEnv(path), SearoomVectorEnv(1, path)
    edited = json.loads(json.dumps(first))
    edited["own_ship"]["ship"]["position"][0] += 50.0
    edited["own_ship"]["goal"][0] += 50.0
    path.write_text(json.dumps(edited))
    x0 = first["own_ship"]["ship"]["position"][0]
    for seed in (0, 1):
        env.reset(seed=seed)
        vec.reset(seed=seed)
        assert env.state()["x"][0] == x0
        assert vec.state(0)["x"][0] == x0
    # Naming the file again reads it again.
    env.reset(seed=0, options={"scenario": path})
    assert env.state()["x"][0] == x0 + 50.0
    path.unlink()
    env.reset(seed=1)
    assert env.state()["x"][0] == x0 + 50.0


# ------------------------------------------------------------------ physical ranges


def _scenario(**edits):
    s = generate_scenario("head_on", 1)
    wind = {"velocity": [0.0, 0.0], "leeway": 0.03, "gust_sigma": 0.0, "gust_time_constant": 10.0}
    for key, value in edits.items():
        if key.startswith("wind."):
            wind[key[5:]] = value
            s.setdefault("disturbances", {})["wind"] = wind
        elif key == "current":
            s.setdefault("disturbances", {})["current"] = {"velocity": value}
            s.pop("bounds", None)
        elif key.startswith("sensor."):
            s.setdefault("sensor", {})[key[7:]] = value
        elif key == "goal_at_start":
            s["own_ship"]["goal"] = list(s["own_ship"]["ship"]["position"])
    return s


@pytest.mark.parametrize(
    ("edits", "field", "bound"),
    [
        ({"wind.gust_sigma": 1e300}, "disturbances.wind.gust_sigma", "150 m/s"),
        ({"wind.velocity": [1e200, 0.0]}, r"disturbances.wind.velocity\[0\]", "150 m/s"),
        ({"sensor.velocity_sigma": 1e200}, "sensor.velocity_sigma", "100 m/s"),
        ({"current": [1e200, 0.0]}, r"disturbances.current.velocity\[0\]", "100 m/s"),
        ({"goal_at_start": True}, "own_ship.goal", "goal_radius"),
    ],
)
def test_physically_meaningless_scenarios_are_rejected_by_field(edits, field, bound):
    with pytest.raises(InvalidArgumentError, match=f"{field}.*{bound}"):
        SearoomEnv(_scenario(**edits))
    env = SearoomEnv("head_on")
    with pytest.raises(InvalidArgumentError, match=field):
        env.reset(seed=0, options={"scenario": _scenario(**edits)})
    # The failed reset left no episode, and the old scenario still works.
    with pytest.raises(ResetNeededError):
        env.step(env.action_space.sample())
    env.reset(seed=0)


@pytest.mark.parametrize(
    ("config", "field", "bound"),
    [
        ({"action_period": 1e200}, "shield.action_period", "3600 s"),
        ({"obstacle_accel_max": 1e300}, "shield.obstacle_accel_max", "100 m/s"),
        ({"rule17": {"tcpa": 1e300}}, "shield.rule17.tcpa", "1e6 s"),
    ],
)
def test_shield_periods_and_horizons_are_bounded(config, field, bound):
    with pytest.raises(InvalidArgumentError, match=f"{field}.*{bound}"):
        SearoomEnv("head_on", shield_config=config)


def test_shield_horizon_is_bounded():
    with pytest.raises(InvalidArgumentError, match=r"shield.horizon.*1e6 s"):
        SearoomEnv("head_on", shield_horizon=1e300)


def test_steps_at_the_bounds_emit_only_finite_values():
    """Everything at its bound at once: the steps succeed and every value is finite (the
    property over random scenarios in range is the Rust test `physical_bounds`)."""
    s = generate_scenario("multi_ship", 4)
    s["disturbances"] = {
        "current": {"velocity": [100.0, -100.0]},
        "wind": {
            "velocity": [150.0, 150.0],
            "leeway": 1.0,
            "gust_sigma": 150.0,
            "gust_time_constant": 1e-3,
        },
    }
    s["sensor"] = {"range": 1e8, "position_sigma": 1e4, "velocity_sigma": 100.0, "dropout": 1.0}
    s.pop("bounds", None)
    env = SearoomEnv(s, shield_config={"action_period": 3600.0, "obstacle_accel_max": 100.0})
    obs, info = env.reset(seed=3)
    assert np.isfinite(obs).all()
    for _ in range(20):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert np.isfinite(obs).all() and math.isfinite(reward)
        assert math.isfinite(info["goal_distance"])
        _assert_no_nan(info)
        if terminated or truncated:
            break


def _assert_no_nan(value, path="info"):
    if isinstance(value, dict):
        for k, v in value.items():
            _assert_no_nan(v, f"{path}.{k}")
    elif isinstance(value, float | np.floating):
        assert not math.isnan(value) and value != -math.inf, path
    elif isinstance(value, np.ndarray) and value.dtype.kind == "f":
        assert not np.isnan(value).any() and not (value == -np.inf).any(), path


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda v: v.grid(10**6, 10**6), r"n_speed\*n_heading=1000000000000.*4194304"),
        (lambda v: v.grid(-1, 3), r"n_speed=-1"),
        (lambda v: v.boundary(2**64), r"n=18446744073709551616"),
        (lambda v: v.sample(np.random.default_rng(0), 10**12), r"n=1000000000000"),
    ],
)
def test_vcs_point_counts_are_bounded(call, match):
    """A grid of 10**12 velocities was built in full before (an abort on allocation)."""
    from searoom import geometry as g

    with pytest.raises(InvalidArgumentError, match=match):
        call(g.Vcs(0.0, math.pi, 0.0, 5.0))


@pytest.mark.parametrize("seed", [-1, 2**64, 2**200])
def test_seeds_outside_u64_are_named_at_the_native_boundary(seed):
    from searoom import _native

    with pytest.raises(InvalidArgumentError, match=r"seed=.*\[0, 2\*\*64\)"):
        generate_scenario("head_on", seed)
    with pytest.raises(InvalidArgumentError, match=r"seed=.*\[0, 2\*\*64\)"):
        _native.Env().reset("head_on", seed)
    with pytest.raises(InvalidArgumentError, match=r"seeds\[1\]=.*\[0, 2\*\*64\)"):
        _native.Batch(2).reset([0, seed])


def test_the_largest_seed_is_a_seed():
    # Written as a decimal string above i64::MAX (TOML cannot hold it).
    assert int(generate_scenario("head_on", 2**64 - 1)["seed"]) == 2**64 - 1
    SearoomEnv("head_on").reset(seed=2**64 - 1)
