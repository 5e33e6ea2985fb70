"""The native batches against N independent environments, and their contracts."""

from __future__ import annotations

import subprocess
import sys
import weakref
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

import searoom
from searoom import InternalError, InvalidArgumentError, ResetNeededError, SearoomEnv
from searoom.env import generate_scenario
from searoom.vector import SearoomVecEnv, SearoomVectorEnv, make_sb3_vec_env


def short_scenario(family: str, seed: int, time_limit: float) -> dict[str, Any]:
    """A generated scenario cut to `time_limit` seconds, so that episodes truncate quickly."""
    sc = generate_scenario(family, seed)
    sc["time_limit"] = time_limit
    return sc


def near_goal_scenario(family: str, seed: int) -> dict[str, Any]:
    """A generated scenario with the goal 40 m ahead (radius 25 m): episodes terminate by
    reaching it within a few steps, or truncate at 60 s."""
    sc = short_scenario(family, seed, 60.0)
    own = sc["own_ship"]
    x, y = own["ship"]["position"]
    h = own["ship"]["heading"]
    own["goal"] = [x + 40.0 * np.cos(h), y + 40.0 * np.sin(h)]
    own["goal_radius"] = 25.0
    return sc


# Ends by truncation (a 25 s limit) and by termination (a goal just ahead).
CASES = [
    pytest.param({"scenario": short_scenario("crossing_give_way", 3, 25.0)}, id="truncations"),
    pytest.param({"scenario": near_goal_scenario("harbour", 1), "shield": "off"}, id="goals"),
    pytest.param({"scenario": "mixed", "action_type": "discrete"}, id="discrete-mixed"),
]


def actions_for(space: gym.Space, steps: int, seed: int) -> list[np.ndarray]:
    space.seed(seed)
    return [space.sample() for _ in range(steps)]


def assert_same(a: Any, b: Any, path: str = "info") -> None:
    """Recursive equality of infos: same keys, same dtypes and values (NaN equal to NaN)."""
    if isinstance(a, dict):
        assert isinstance(b, dict), path
        assert sorted(a) == sorted(b), f"{path}: {sorted(a)} != {sorted(b)}"
        for k in a:
            assert_same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert b.dtype == object and a.shape == b.shape, path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert (x is None) == (y is None), f"{path}[{i}]"
            if x is not None:
                np.testing.assert_array_equal(x, y, err_msg=f"{path}[{i}]")
    else:
        a, b = np.asarray(a), np.asarray(b)
        assert a.dtype == b.dtype, f"{path}: {a.dtype} != {b.dtype}"
        np.testing.assert_array_equal(a, b, err_msg=path)


@pytest.mark.parametrize("kwargs", CASES)
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_env_matches_sync_vector_env_of_single_envs(kwargs, mode):
    n, steps = 6, 600 if kwargs["scenario"] == "mixed" else 160
    native = SearoomVectorEnv(n, autoreset_mode=mode, **kwargs)
    sync = SyncVectorEnv([lambda: SearoomEnv(**kwargs) for _ in range(n)], autoreset_mode=mode)
    assert native.single_observation_space == sync.single_observation_space
    assert native.single_action_space == sync.single_action_space
    assert native.observation_space == sync.observation_space
    assert native.action_space == sync.action_space
    o1, i1 = native.reset(seed=11)
    o2, i2 = sync.reset(seed=11)
    np.testing.assert_array_equal(o1, o2)
    assert_same(i1, i2)
    ends = 0
    for t, a in enumerate(actions_for(native.action_space, steps, 5)):
        r1 = native.step(a)
        r2 = sync.step(a)
        for k, (x, y) in enumerate(zip(r1[:4], r2[:4], strict=True)):
            assert x.dtype == y.dtype, (t, k)
            np.testing.assert_array_equal(x, y, err_msg=f"step {t}, output {k}")
        assert_same(r1[4], r2[4], f"step {t} info")
        ends += int(np.sum(r1[2] | r1[3]))
    assert ends >= 3, "the run must cross autoresets"


def test_batch_infos_carry_the_tracked_bound_of_single_envs():
    kwargs = {"scenario": "head_on", "family_params": {"rough": True}, "inflation": "tracked"}
    n = 4
    native = SearoomVectorEnv(n, **kwargs)
    sync = SyncVectorEnv([lambda: SearoomEnv(**kwargs) for _ in range(n)])
    native.reset(seed=2)
    sync.reset(seed=2)
    largest = 0.0
    for t, a in enumerate(actions_for(native.action_space, 40, 1)):
        got = native.step(a)[4]["shield"]["max_inflation"]
        want = sync.step(a)[4]["shield"]["max_inflation"]
        assert got.dtype == np.float64
        np.testing.assert_array_equal(got, want, err_msg=f"step {t}")
        largest = max(largest, float(got.max()))
    assert largest > 0.0, "noisy tracks widen the cones"


def test_make_vec_builds_the_native_batch_for_every_id():
    for env_id in searoom.ENV_IDS:
        envs = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
        assert isinstance(envs, SearoomVectorEnv)
        assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
        obs, _ = envs.reset(seed=0)
        assert obs.shape == (3, *envs.single_observation_space.shape)
        assert obs.dtype == np.float32
        envs.step(envs.action_space.sample())
    envs = gym.make_vec("searoom/HeadOn-v0", num_envs=2, autoreset_mode=AutoresetMode.SAME_STEP)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP


def test_serial_and_parallel_batches_agree_bit_for_bit():
    runs = []
    for threads in (1, 2):
        envs = SearoomVectorEnv(96, "mixed", threads=threads)
        obs = [envs.reset(seed=3)[0]]
        assert envs._native.parallel == (threads > 1)
        for a in actions_for(envs.action_space, 60, 1):
            obs.append(envs.step(a)[0])
        runs.append(np.stack(obs))
    assert runs[0].tobytes() == runs[1].tobytes()


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_one_call_steps_match_the_separate_calls(mode):
    """`step_gym` and `step_sb3` (objects made while the helpers step) give what `step`,
    `gym_infos` and `sb3_infos` give, across endings; their infos are not overwritten later."""
    kwargs = {"scenario": short_scenario("crossing_give_way", 3, 25.0), "autoreset_mode": mode}
    one, apart = SearoomVectorEnv(72, **kwargs), SearoomVectorEnv(72, **kwargs)
    one.reset(seed=5)
    apart.reset(seed=5)
    assert one._native.parallel
    kept = None
    ends = 0
    for k, a in enumerate(actions_for(one.action_space, 40, 2)):
        *tup, infos, final_info = one._native.step_gym(a)
        ref = apart._native.step(a)
        ref_infos, ref_final = apart._native.gym_infos()
        for x, y in zip(tup, ref, strict=True):
            assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), k
        assert_same(infos, ref_infos, f"infos@{k}")
        assert (final_info is None) == (ref_final is None), k
        if final_info is not None:
            assert_same(final_info, ref_final, f"final_info@{k}")
        ends += int(tup[2].sum() + tup[3].sum())
        if k == 1:
            kept = (infos, {key: np.copy(v) for key, v in infos["shield"].items()})
    assert ends > 0, "no episode ended: the test saw no ending"
    infos, shield = kept
    assert_same(infos["shield"], shield, "infos of step 1 after later steps")

    kwargs["autoreset_mode"] = AutoresetMode.SAME_STEP
    one, apart = SearoomVectorEnv(72, **kwargs), SearoomVectorEnv(72, **kwargs)
    one.reset(seed=6)
    apart.reset(seed=6)
    for k, a in enumerate(actions_for(one.action_space, 40, 3)):
        obs, rewards, dones, infos = one._native.step_sb3(a)
        r_obs, r_rewards, r_term, r_trunc = apart._native.step(a)
        ref_infos = apart._native.sb3_infos()
        assert obs.tobytes() == r_obs.tobytes(), k
        assert rewards.dtype == np.float32
        np.testing.assert_array_equal(rewards, r_rewards.astype(np.float32))
        np.testing.assert_array_equal(dones, r_term | r_trunc)
        assert len(infos) == len(ref_infos) == 72
        for i, (x, y) in enumerate(zip(infos, ref_infos, strict=True)):
            assert_same(x, y, f"sb3 infos[{i}]@{k}")


def test_returned_arrays_are_not_overwritten_by_later_steps():
    envs = SearoomVectorEnv(4, "head_on")
    obs, _ = envs.reset(seed=0)
    keep = obs.copy()
    out = envs.step(envs.action_space.sample())
    kept_out = [x.copy() for x in out[:4]]
    for _ in range(3):
        envs.step(envs.action_space.sample())
    np.testing.assert_array_equal(obs, keep)
    for x, y in zip(out[:4], kept_out, strict=True):
        np.testing.assert_array_equal(x, y)


def deep_copy(out: tuple) -> tuple:
    """Copies of a step's arrays and infos, sharing nothing with them."""

    def copy(x: Any) -> Any:
        return {k: copy(v) for k, v in x.items()} if isinstance(x, dict) else np.copy(x)

    return tuple(copy(x) for x in out)


def test_kept_step_objects_are_filled_again_only_when_no_one_holds_them():
    """A step hands out again the arrays and dicts of an earlier step that no one holds any
    longer (the same objects, filled with this step's values), and never those that something
    still holds: the results, a nested dict, a derived view, a block (`.base`), a weak
    reference, or an array whose header was changed."""
    envs = SearoomVectorEnv(8, "multi_ship", threads=1)
    envs.reset(seed=4)
    act = actions_for(envs.action_space, 200, 3)
    ids = lambda out: (id(out[0]), id(out[1]), id(out[4]["cost"]), id(out[4]["shield"]["executed"]))  # noqa: E731
    first = envs.step(act[0])
    seen = ids(first)
    del first
    again = envs.step(act[1])
    assert ids(again) == seen, "a free set is filled again"
    del again

    def held(keep: Any, k: int, held_ids: set[int]) -> None:
        """Steps while `keep` (something of a step's results) is held: no later step may
        change it, and none hands out the objects of `held_ids`."""
        snapshot = deep_copy(keep) if isinstance(keep, tuple) else deep_copy((keep,))
        for j in range(k, k + 4):
            out = envs.step(act[j])
            assert held_ids.isdisjoint(ids(out)), j
            del out
        after = deep_copy(keep) if isinstance(keep, tuple) else deep_copy((keep,))
        for x, y in zip(snapshot, after, strict=True):
            assert_same(x, y, "held")

    out = envs.step(act[2])
    held(out, 3, set(ids(out)))  # the whole results

    for k, (pick, of_infos) in enumerate(
        [
            (lambda o: o[4]["shield"], True),  # a nested dict only
            (lambda o: o[4]["cost"][2:5], True),  # a view of an info array
            (lambda o: o[4]["time"].base, True),  # the block the float infos are rows of
            (lambda o: o[0][1:], False),  # a view of the observations
        ]
    ):
        out = envs.step(act[10 + 10 * k])
        step_ids, info_ids = set(ids(out)[:2]), set(ids(out)[2:])
        keep = pick(out)
        del out
        held(keep, 11 + 10 * k, info_ids if of_infos else step_ids)
        del keep

    out = envs.step(act[60])
    holders = {id(out[0])}
    obs_ref = weakref.ref(out[0])
    obs_copy = out[0].copy()
    del out
    for j in range(61, 65):
        assert id(envs.step(act[j])[0]) not in holders
    np.testing.assert_array_equal(obs_ref(), obs_copy)
    del obs_ref

    # A caller that keeps every step's results gets new objects each step; once it lets go
    # of them, kept sets come back within a few dozen steps.
    every = [envs.step(act[100 + j]) for j in range(40)]
    assert len({id(o[0]) for o in every}) == len({id(o[4]["cost"]) for o in every}) == 40
    del every
    again = []
    for j in range(70):
        out = envs.step(act[j])
        again.append(ids(out))
        del out
    assert len(set(again[-10:])) == 1, "kept sets are back"

    out = envs.step(act[70])
    out[0].shape = (-1,)  # a header changed in place
    holders = {id(out[0])}
    del out
    for j in range(71, 75):
        out = envs.step(act[j])
        assert out[0].shape == (8, envs.single_observation_space.shape[0])
        assert id(out[0]) not in holders
        del out


def test_kept_objects_hold_the_values_of_fresh_ones():
    """A batch whose results are dropped at once (its sets filled again and again) gives what
    one whose results are all kept (a new set every step) gives, across autoresets."""
    kwargs = {"scenario": short_scenario("crossing_give_way", 3, 25.0), "threads": 1}
    for mode in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
        drop = SearoomVectorEnv(5, autoreset_mode=mode, **kwargs)
        keep = SearoomVectorEnv(5, autoreset_mode=mode, **kwargs)
        drop.reset(seed=2)
        keep.reset(seed=2)
        kept, ids, ends = [], set(), 0
        for k, a in enumerate(actions_for(drop.action_space, 150, 4)):
            r1, r2 = drop.step(a), keep.step(a)
            for x, y in zip(r1[:4], r2[:4], strict=True):
                assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), k
            assert_same(r1[4], r2[4], f"infos@{k}")
            ids.add(id(r1[0]))
            ends += int(np.sum(r1[2] | r1[3]))
            kept.append(r2)
            del r1
        assert len(ids) <= 2, "the dropped results' sets are filled again"
        assert len({id(r[0]) for r in kept}) == len(kept)
        assert ends >= 3


def test_reset_seeds_options_and_masks():
    envs = SearoomVectorEnv(3, "head_on", autoreset_mode=AutoresetMode.DISABLED)
    a, _ = envs.reset(seed=[5, 6, 7])
    b, _ = envs.reset(seed=5)
    np.testing.assert_array_equal(a, b)
    assert envs.seeds() == [5, 6, 7]
    c, _ = envs.reset()  # unseeded: every chain moves on
    assert envs.seeds() != [5, 6, 7]
    assert not np.array_equal(c, a)
    mask = np.array([True, False, False])
    d, _ = envs.reset(seed=[9, None, None], options={"reset_mask": mask})
    np.testing.assert_array_equal(d[1:], c[1:])
    assert envs.seeds()[0] == 9
    e, _ = envs.reset(seed=0, options={"scenario": "overtaking"})
    single = SearoomEnv("overtaking")
    np.testing.assert_array_equal(e[2], single.reset(seed=2)[0])
    with pytest.raises(InvalidArgumentError, match="unknown reset option"):
        envs.reset(options={"bogus": 1})
    with pytest.raises(InvalidArgumentError, match="reset_mask"):
        envs.reset(options={"reset_mask": [True, False, True]})
    with pytest.raises(InvalidArgumentError, match="2 entries"):
        envs.reset(seed=[1, 2])
    with pytest.raises(InvalidArgumentError, match=r"2\*\*64"):
        envs.reset(seed=-1)


def test_disabled_autoreset_refuses_to_step_an_ended_environment():
    envs = SearoomVectorEnv(
        2, short_scenario("head_on", 1, 4.0), autoreset_mode=AutoresetMode.DISABLED
    )
    envs.reset(seed=0)
    hold = np.zeros((2, 2), np.float32)
    for _ in range(4):
        _, _, term, trunc, _ = envs.step(hold)
    assert (term | trunc).all()
    with pytest.raises(ResetNeededError, match="environment 0"):
        envs.step(hold)
    envs.reset(options={"reset_mask": np.array([True, True])})
    envs.step(hold)


@pytest.mark.parametrize(
    ("actions", "match"),
    [
        (np.zeros((3, 2), np.float32), r"shape \(4, 2\)"),
        (np.zeros((4,), np.float32), r"shape \(4, 2\)"),
        (np.zeros((4, 2), np.int64), "float32 or float64"),
        (np.array([[0.0, "a"]] * 4, dtype=object), "float32 or float64"),
        (np.full((4, 2), np.nan), r"environment 0: action\[0\] is NaN"),
        (np.array([[0, 0], [0, 0], [0, 2.0], [0, 0]]), r"environment 2: action\[1\] = 2"),
        ([[0.0, 0.0]] * 3, r"shape \(4, 2\)"),
        ("fast", "float32 or float64"),
    ],
)
def test_bad_actions_raise_and_step_nothing(actions, match):
    envs = SearoomVectorEnv(4, "crossing_stand_on")
    envs.reset(seed=0)
    before = [envs.state(i)["time"] for i in range(4)]
    with pytest.raises(InvalidArgumentError, match=match):
        envs.step(actions)
    assert [envs.state(i)["time"] for i in range(4)] == before
    envs.step(np.zeros((4, 2)))


def test_bad_discrete_actions_and_batch_arguments():
    envs = SearoomVectorEnv(2, "head_on", action_type="discrete")
    envs.reset(seed=0)
    for bad, match in [
        (np.array([0, 9]), r"actions\[1\] = 9"),
        (np.array([0.0, 1.0]), "integer array"),
        (np.array([-1, 0]), r"actions\[0\] = -1"),
    ]:
        with pytest.raises(InvalidArgumentError, match=match):
            envs.step(bad)
    envs.step(np.array([0, 8], dtype=np.uint8))
    for n in (0, -3, 1.5, True):
        with pytest.raises(InvalidArgumentError, match="num_envs"):
            SearoomVectorEnv(n, "head_on")
    with pytest.raises(InvalidArgumentError, match="unknown scenario"):
        SearoomVectorEnv(2, "atlantis")
    with pytest.raises(InvalidArgumentError, match="autoreset_mode"):
        SearoomVectorEnv(2, "head_on", autoreset_mode="sometimes")
    with pytest.raises(InvalidArgumentError, match="threads"):
        SearoomVectorEnv(2, "head_on", threads=-1)
    with pytest.raises(TypeError, match="unknown argument"):
        SearoomVectorEnv(2, "head_on", colour="red")
    with pytest.raises(ResetNeededError):
        SearoomVectorEnv(2, "head_on").step(np.zeros((2, 2)))


@pytest.mark.parametrize("threads", [1, 2])
def test_a_panic_in_one_world_is_an_exception_and_poisons_the_batch(threads):
    envs = SearoomVectorEnv(256, "multi_ship", threads=threads)
    envs.reset(seed=0)
    assert envs._native.parallel == (threads > 1)  # the panic happens on a pool worker
    zeros = np.zeros((256, 2), np.float32)
    envs.step(zeros)
    envs._native._inject_panic(137)
    with pytest.raises(InternalError, match="deliberate panic"):
        envs.step(zeros)
    with pytest.raises(ResetNeededError, match="interrupted"):
        envs.step(zeros)
    envs.reset(seed=0)
    envs.step(zeros)


# stable-baselines3 --------------------------------------------------------------------------


@pytest.mark.parametrize("kwargs", CASES)
def test_sb3_vec_env_matches_dummy_vec_env_of_single_envs(kwargs):
    n, steps = 5, 600 if kwargs["scenario"] == "mixed" else 160
    native = SearoomVecEnv(n, **kwargs)
    dummy = DummyVecEnv([lambda: SearoomEnv(**kwargs) for _ in range(n)])
    native.seed(21)
    dummy.seed(21)
    np.testing.assert_array_equal(native.reset(), dummy.reset())
    ends = 0
    for t, a in enumerate(actions_for(native.action_space, steps, 9)):
        batch = np.stack([a] * n) if native.action_space.shape == (2,) else np.full(n, a)
        batch = batch + 0  # a fresh array: DummyVecEnv keeps a reference
        o1, r1, d1, i1 = native.step(batch)
        o2, r2, d2, i2 = dummy.step(batch)
        np.testing.assert_array_equal(o1, o2, err_msg=f"obs at step {t}")
        assert r1.dtype == r2.dtype == np.float32
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(d1, d2)
        for i in np.flatnonzero(d1):
            ends += 1
            np.testing.assert_array_equal(
                i1[i]["terminal_observation"], i2[i]["terminal_observation"]
            )
            assert i1[i]["TimeLimit.truncated"] == i2[i]["TimeLimit.truncated"]
            assert i1[i]["is_success"] == i2[i]["goal_reached"]
    assert ends >= 3


def test_sb3_vec_env_under_monitor_normalize_and_evaluate_policy(tmp_path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.evaluation import evaluate_policy

    venv = make_sb3_vec_env(
        "searoom/HeadOn-v0", 4, seed=0, scenario=short_scenario("head_on", 2, 30.0)
    )
    assert isinstance(venv, SearoomVecEnv)
    assert venv.spec is not None and venv.spec.id == "searoom/HeadOn-v0"
    wrapped = VecNormalize(VecMonitor(venv))
    model = PPO("MlpPolicy", wrapped, n_steps=32, batch_size=64, n_epochs=1, seed=0)
    model.learn(256)
    mean, std = evaluate_policy(model, VecMonitor(venv), n_eval_episodes=4, warn=False)
    assert np.isfinite(mean) and np.isfinite(std)
    assert wrapped.venv.episode_count > 0 if hasattr(wrapped.venv, "episode_count") else True
    path = tmp_path / "model.zip"
    model.save(path)
    assert path.exists()


def test_sb3_attributes_methods_and_wrapping():
    venv = SearoomVecEnv(3, "head_on")
    venv.seed(7)
    venv.reset()
    assert venv.get_attr("seed") == [7, 8, 9]
    assert venv.get_attr("render_mode") == [None, None, None]
    venv.set_attr("label", "left", indices=[0])
    venv.set_attr("label", "right", indices=[1, 2])
    assert venv.get_attr("label") == ["left", "right", "right"]
    states = venv.env_method("state", indices=1)
    assert len(states) == 1 and states[0]["x"].shape == (2,)
    with pytest.raises(AttributeError):
        venv.get_attr("no_such_attribute")
    assert venv.env_is_wrapped(VecMonitor) == [False, False, False]
    assert venv.has_attr("sensing_range")
    assert venv.get_attr("sensing_range", 0)[0] > 0
    assert all(info == {} for info in venv.reset_infos)
    venv.set_options({"scenario": "overtaking"})
    first = venv.reset()
    single = SearoomEnv("overtaking")
    np.testing.assert_array_equal(first[0], single.reset(seed=next_seed(7))[0])


def next_seed(seed: int) -> int:
    """The episode seed after `seed` (the native chain), found through a single env."""
    env = SearoomEnv("head_on")
    env.reset(seed=seed)
    env.reset()
    return env._native.seed


def test_sb3_bad_input():
    venv = SearoomVecEnv(2, "head_on")
    venv.reset()
    with pytest.raises(InvalidArgumentError, match=r"shape \(2, 2\)"):
        venv.step(np.zeros((3, 2)))
    with pytest.raises(InvalidArgumentError, match="NaN"):
        venv.step(np.full((2, 2), np.nan))
    with pytest.raises(InvalidArgumentError, match="num_envs"):
        SearoomVecEnv(0, "head_on")
    venv.set_options([{"scenario": "head_on"}, {"scenario": "overtaking"}])
    with pytest.raises(InvalidArgumentError, match="one scenario"):
        venv.reset()


def test_make_sb3_vec_env_falls_back_to_dummy_for_other_ids():
    venv = make_sb3_vec_env("CartPole-v1", 2, seed=0)
    assert isinstance(venv, DummyVecEnv)


def test_the_gymnasium_batch_does_not_import_torch():
    # stable-baselines3 (and with it torch) is imported only when SearoomVecEnv is first used.
    code = (
        "import sys, gymnasium as gym, searoom.vector\n"
        "gym.make_vec('searoom/MultiShip-v0', num_envs=2).reset(seed=0)\n"
        "assert 'torch' not in sys.modules, 'torch imported'\n"
        "from searoom.vector import SearoomVecEnv\n"
        "assert 'torch' in sys.modules and SearoomVecEnv.__name__ == 'SearoomVecEnv'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_sb3_subproc_vec_env_runs_pickled_environments():
    """SubprocVecEnv sends each factory (cloudpickle) and the environments it builds run in
    worker processes the episodes a local one runs."""
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = SubprocVecEnv([lambda: SearoomEnv("crossing_give_way", shield="vo")] * 2)
    try:
        venv.seed(3)
        obs = venv.reset()
        local = SearoomEnv("crossing_give_way", shield="vo")
        np.testing.assert_array_equal(obs[1], local.reset(seed=4)[0])
        assert venv.env_method("state")[0]["x"].shape == (2,)
    finally:
        venv.close()
