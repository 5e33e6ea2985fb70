"""Model files as hostile input (issue 20): a bad model zip or statistics file is a one-line
error (exit code 2), never a traceback or a huge allocation, and no pickle is loaded unless
the user names it."""

import json
import pickle
import struct
import warnings
import zipfile

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_cli import cli

from searoom import policies
from searoom.exceptions import InvalidArgumentError
from searoom.policies import load_policy, read_obs_normalization, write_obs_normalization

sb3 = pytest.importorskip("stable_baselines3")


@pytest.fixture(scope="module")
def model_dir(tmp_path_factory):
    """A run folder with an untrained PPO model of HeadOn-v0 (saving needs no training)."""
    from searoom.vector import make_sb3_vec_env

    folder = tmp_path_factory.mktemp("run")
    venv = make_sb3_vec_env("searoom/HeadOn-v0", 1, seed=0)
    sb3.PPO("MlpPolicy", venv, n_steps=64, batch_size=64, seed=0, device="cpu").save(
        folder / "model.zip"
    )
    venv.close()
    return folder


def model_copy(model_dir, tmp_path):
    folder = tmp_path / "run"
    folder.mkdir(parents=True)
    (folder / "model.zip").write_bytes((model_dir / "model.zip").read_bytes())
    return folder


def rollout_with(model, *extra):
    out = model.parent / "out"
    return cli("rollout", "--scenario", "head_on", "--policy", model, "--out", out, *extra)


def zip_with_data(path, data: bytes, method=zipfile.ZIP_DEFLATED):
    with zipfile.ZipFile(path, "w", compression=method) as z:
        z.writestr("data", data)
    return path


@pytest.mark.parametrize("data", [b"[1, 2]", b'"a string"', b"3", b"null", b"{", b"\xff\xfe"])
def test_model_data_that_is_not_an_object(tmp_path, data):
    model = zip_with_data(tmp_path / "model.zip", data)
    code, err = rollout_with(model)
    assert code == 2 and "not a stable-baselines3 model file" in err, err
    assert "Traceback" not in err


def _patch_central(path, offset, fmt, value):
    """Rewrites one field of every central-directory (and, for the method, local) header."""
    raw = bytearray(path.read_bytes())
    for sig, field in (
        (b"PK\x01\x02", offset),
        (b"PK\x03\x04", offset - 2 if fmt == "<H" else None),
    ):
        if field is None:
            continue
        at = raw.find(sig)
        while at >= 0:
            struct.pack_into(fmt, raw, at + field, value)
            at = raw.find(sig, at + 4)
    path.write_bytes(bytes(raw))


def test_unknown_compression_method(tmp_path):
    model = zip_with_data(tmp_path / "model.zip", b"{}", method=zipfile.ZIP_STORED)
    _patch_central(model, 10, "<H", 99)  # compression method: central +10, local +8
    assert zipfile.ZipFile(model).infolist()[0].compress_type == 99
    code, err = rollout_with(model)
    assert code == 2 and "compression method 99" in err, err


def test_declared_size_beyond_the_bound_is_refused_before_expanding(tmp_path):
    model = zip_with_data(tmp_path / "model.zip", b"{}", method=zipfile.ZIP_STORED)
    _patch_central(model, 24, "<I", 3 << 30)  # declared uncompressed size: 3 GiB
    code, err = rollout_with(model)
    assert code == 2 and "expand to 3221225472 bytes" in err, err


def test_an_honest_zip_bomb_is_refused(tmp_path, monkeypatch):
    # 8 MiB of zeros deflate to a few kB; with the bound lowered to 1 MiB it is a bomb.
    monkeypatch.setattr(policies, "MAX_MODEL_BYTES", 1 << 20)
    model = tmp_path / "model.zip"
    with zipfile.ZipFile(model, "w", compression=zipfile.ZIP_DEFLATED) as z:
        z.writestr("data", b"{}")
        z.writestr("policy.pth", bytes(8 << 20))
    assert model.stat().st_size < 100_000
    with pytest.raises(InvalidArgumentError, match="more than the bound of 1048576"):
        load_policy(str(model))


def test_a_pickle_beside_the_model_is_not_loaded(model_dir, tmp_path):
    folder = model_copy(model_dir, tmp_path)
    marker = tmp_path / "ran"

    class Payload:
        def __reduce__(self):
            return (marker.write_text, ("code ran",))

    (folder / "vecnormalize.pkl").write_bytes(pickle.dumps(Payload()))
    code, err = rollout_with(folder / "model.zip")
    assert code == 0, err
    assert not marker.exists()
    assert "vecnormalize.pkl is not loaded" in err and "--vecnormalize" in err
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        load_policy(str(folder / "model.zip"))
    assert not marker.exists() and "not loaded" in str(caught[0].message)


def test_a_garbage_pickle_named_by_the_user(model_dir, tmp_path):
    folder = model_copy(model_dir, tmp_path)
    for content in (b"garbage", pickle.dumps([1, 2]), b""):
        (folder / "stats.pkl").write_bytes(content)
        code, err = rollout_with(folder / "model.zip", "--vecnormalize", folder / "stats.pkl")
        assert code == 2 and "not a stable-baselines3 VecNormalize pickle" in err, err
        assert "Traceback" not in err


def _vecnormalize(norm_obs=True):
    from stable_baselines3.common.vec_env import VecNormalize

    from searoom.vector import make_sb3_vec_env

    venv = VecNormalize(make_sb3_vec_env("searoom/HeadOn-v0", 2, seed=1), norm_obs=norm_obs)
    venv.reset()
    for _ in range(20):
        venv.step(np.zeros((2, 2), np.float32))
    return venv


def test_statistics_as_json_match_vecnormalize(tmp_path):
    venv = _vecnormalize()
    write_obs_normalization(venv, tmp_path / "vecnormalize.json")
    venv.save(str(tmp_path / "vecnormalize.pkl"))
    obs = np.random.default_rng(0).uniform(-1, 1, (3, venv.observation_space.shape[0]))
    expected = venv.normalize_obs(obs)
    from_json = read_obs_normalization(tmp_path / "vecnormalize.json")
    from_pickle = read_obs_normalization(tmp_path / "vecnormalize.pkl")  # asked for by name
    np.testing.assert_allclose(
        from_json(obs), expected, rtol=1e-6
    )  # VecNormalize rounds to float32
    np.testing.assert_allclose(
        from_pickle(obs), expected, rtol=1e-6
    )  # VecNormalize rounds to float32
    doc = json.loads((tmp_path / "vecnormalize.json").read_text())
    assert doc["format"] == "searoom.vecnormalize/1"
    write_obs_normalization(_vecnormalize(norm_obs=False), tmp_path / "none.json")
    assert read_obs_normalization(tmp_path / "none.json") is None


def test_statistics_beside_the_model_are_applied(model_dir, tmp_path):
    folder = model_copy(model_dir, tmp_path)
    venv = _vecnormalize()
    write_obs_normalization(venv, folder / "vecnormalize.json")
    policy = load_policy(str(folder / "model.zip"))
    assert policy.obs_normalization is not None
    obs = np.zeros((1, venv.observation_space.shape[0]))
    np.testing.assert_allclose(policy.obs_normalization(obs), venv.normalize_obs(obs), rtol=1e-6)


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        ("not json", "not JSON"),
        ("[]", "not a searoom.vecnormalize/1 document"),
        ({"format": "other"}, "not a searoom.vecnormalize/1 document"),
        ({"norm_obs": True}, "no 'obs_mean'"),
        (
            {"obs_mean": [0.0], "obs_var": [1.0], "clip_obs": 10, "epsilon": 1e-8},
            "observation entries",
        ),
        ({"obs_mean": [0.0, 1], "obs_var": [1.0], "clip_obs": 10, "epsilon": 1e-8}, "equal 1-d"),
        ({"obs_mean": "ab", "obs_var": [1.0], "clip_obs": 10, "epsilon": 1e-8}, "not numbers"),
        ({"obs_mean": [[0]], "obs_var": [[1.0]], "clip_obs": 10, "epsilon": 1e-8}, "1-d"),
        ({"obs_mean": [0.0], "obs_var": [-1.0], "clip_obs": 10, "epsilon": 1e-8}, "negative"),
        ({"obs_mean": [0.0], "obs_var": [1.0], "clip_obs": 0, "epsilon": 1e-8}, "clip_obs"),
        ({"obs_mean": [0.0], "obs_var": [1.0], "clip_obs": 1, "epsilon": -1}, "epsilon"),
    ],
)
def test_bad_statistics_files(model_dir, tmp_path, doc, message):
    folder = model_copy(model_dir, tmp_path)
    if isinstance(doc, dict):
        doc = json.dumps(
            {"format": "searoom.vecnormalize/1", **doc} if "format" not in doc else doc
        )
    (folder / "vecnormalize.json").write_text(doc)
    code, err = rollout_with(folder / "model.zip")
    assert code == 2 and message in err and "vecnormalize file" in err, err


def test_model_paths_that_are_not_regular_files(tmp_path):
    import os

    os.mkfifo(tmp_path / "model.zip")
    code, err = rollout_with(tmp_path / "model.zip")
    assert code == 2 and "not a regular file" in err
    (tmp_path / "dir.zip").mkdir()
    code, err = rollout_with(tmp_path / "dir.zip")
    assert code == 2 and "not a regular file" in err


def _with_data(model, edit):
    """`model` with its `data` document edited by `edit` (every other member kept)."""
    with zipfile.ZipFile(model) as z:
        members = {n: z.read(n) for n in z.namelist()}
    data = json.loads(members["data"])
    edit(data)
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(model, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for name, content in members.items():
            z.writestr(name, content)


def test_pickles_inside_the_model_are_never_unpickled(model_dir, tmp_path):
    import base64

    import cloudpickle

    marker = tmp_path / "ran"

    class Payload:
        def __reduce__(self):
            return (marker.write_text, ("code ran",))

    evil = {
        ":type:": "<class 'function'>",
        ":serialized:": base64.b64encode(cloudpickle.dumps(Payload())).decode(),
    }
    folder = model_copy(model_dir, tmp_path)
    model = folder / "model.zip"
    reference = load_policy(str(model))
    # In an entry searoom replaces (a schedule): the model loads, the payload never runs.
    _with_data(model, lambda d: d.update(lr_schedule=evil))
    policy = load_policy(str(model))
    obs = np.random.default_rng(0).uniform(-1, 1, (4, 132)).astype(np.float32)
    seeds = np.arange(4, dtype=np.uint64)
    np.testing.assert_array_equal(policy.act(obs, seeds, 0), reference.act(obs, seeds, 0))
    # In an entry searoom does not know: refused.
    _with_data(model, lambda d: d.update(something=evil))
    code, err = rollout_with(model)
    assert code == 2 and "'something' is a pickled" in err and "does not unpickle" in err
    # A policy class other than the algorithm's MLP policy: refused.
    _with_data(model, lambda d: d.update(something=None, policy_class=evil))
    code, err = rollout_with(model)
    assert code == 2 and "'policy_class' is a pickled class other than" in err
    assert not marker.exists()


def test_every_algorithm_loads_without_unpickling(tmp_path, monkeypatch):
    """PPO, SAC and DQN models (continuous and discrete) load with every pickled entry
    replaced, and act exactly as stable-baselines3's own load of the same file."""
    import cloudpickle

    from searoom.vector import make_sb3_vec_env

    def no_unpickling(*_args, **_kw):
        raise AssertionError("cloudpickle.loads called")

    for algo, kwargs in (("ppo", {}), ("sac", {}), ("dqn", {"action_type": "discrete"})):
        venv = make_sb3_vec_env("searoom/HeadOn-v0", 1, seed=0, **kwargs)
        cls = getattr(sb3, algo.upper())
        extra = {} if algo == "ppo" else {"learning_starts": 8}
        model = cls("MlpPolicy", venv, seed=0, device="cpu", **extra)
        model.learn(32)
        path = tmp_path / algo / "model.zip"
        path.parent.mkdir()
        model.save(path)
        with monkeypatch.context() as m:
            m.setattr(cloudpickle, "loads", no_unpickling)
            policy = load_policy(str(path))
        obs = np.random.default_rng(1).uniform(-1, 1, (6, 132)).astype(np.float32)
        expected, _ = cls.load(path, device="cpu").predict(obs, deterministic=True)
        got = policy.act(obs, np.arange(6, dtype=np.uint64), 0)
        np.testing.assert_array_equal(got, expected)


def test_vecnormalize_names_one_models_statistics(model_dir, tmp_path):
    stats = tmp_path / "vecnormalize.json"
    write_obs_normalization(_vecnormalize(), stats)
    code, err = cli(
        "rollout",
        "--scenario",
        "head_on",
        "--policy",
        "random",
        "--vecnormalize",
        stats,
        "--out",
        tmp_path / "o",
    )
    assert code == 2 and "policy 'random' takes none" in err
    a, b = model_copy(model_dir, tmp_path / "a"), model_copy(model_dir, tmp_path / "b")
    args = ["evaluate", "--suite", "tiny", "--episodes", "1", "--no-progress", "--no-figures"]
    args += ["--policy", "random", "--policy", a / "model.zip", "--out", tmp_path / "o"]
    code, err = cli(*args, "--policy", b / "model.zip", "--vecnormalize", stats)
    assert code == 2 and "2 model policies" in err
    # One model: its statistics; the built-in policy beside it takes none.
    code, err = cli(*args, "--vecnormalize", stats)
    assert code == 0, err


json_values = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=6)),
    lambda inner: st.one_of(
        st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=8), inner, max_size=3)
    ),
    max_leaves=10,
)
# An entry as stable-baselines3 writes a pickled one: its readable fields beside the pickle.
pickled_entries = st.fixed_dictionaries(
    {":serialized:": st.text(max_size=4)},
    optional={
        ":type:": st.sampled_from(
            ["<class 'gymnasium.spaces.box.Box'>", "<class 'gymnasium.spaces.discrete.Discrete'>"]
        ),
        "_shape": json_values,
        "n": json_values,
        "start": json_values,
        "dtype": st.sampled_from(["float32", "int64"]),
        "__init__": st.sampled_from(["<function ActorCriticPolicy.__init__ at 0x1>", "x"]),
        "activation_fn": st.sampled_from(["<class 'torch.nn.Tanh'>", "<class 'os.system'>"]),
        "net_arch": json_values,
    },
)


@settings(max_examples=60, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_any_corruption_of_a_model_is_loaded_or_refused(model_dir, tmp_path, data):
    """Byte flips, truncation, or any edit of the `data` document's entries: load_policy
    loads the model or raises InvalidArgumentError, nothing else, and runs no pickle."""
    import cloudpickle

    raw = bytearray((model_dir / "model.zip").read_bytes())
    path = tmp_path / "model.zip"
    kind = data.draw(st.sampled_from(["flip", "truncate", "edit"]))
    if kind == "flip":
        for _ in range(data.draw(st.integers(1, 8))):
            raw[data.draw(st.integers(0, len(raw) - 1))] ^= data.draw(st.integers(1, 255))
        path.write_bytes(bytes(raw))
    elif kind == "truncate":
        path.write_bytes(bytes(raw[: data.draw(st.integers(0, len(raw) - 1))]))
    else:
        path.write_bytes(bytes(raw))
        original = json.loads(zipfile.ZipFile(path).read("data"))
        keys = data.draw(st.lists(st.sampled_from(sorted(original)), max_size=3, unique=True))
        edits = {k: data.draw(st.one_of(json_values, pickled_entries)) for k in keys}
        _with_data(path, lambda d: d.update(edits))

    def no_unpickling(*_args, **_kw):
        raise AssertionError("cloudpickle.loads called")

    real = cloudpickle.loads
    cloudpickle.loads = no_unpickling
    try:
        load_policy(str(path))
    except InvalidArgumentError:
        pass
    finally:
        cloudpickle.loads = real
