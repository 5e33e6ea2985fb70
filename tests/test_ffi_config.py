"""Configuration documents cross into Rust as Python objects (pythonize): the rejected field
is named in the message and in InvalidArgumentError.path, numpy scalars are numbers, and a
missing scenario or model file is a MissingFileError (a FileNotFoundError too)."""

import math

import numpy as np
import pytest

from searoom import _native
from searoom.colregs import AUDIT_DEFAULTS
from searoom.env import SearoomEnv, generate_scenario
from searoom.exceptions import InvalidArgumentError, MissingFileError, SearoomError
from searoom.policies import load_policy
from searoom.vector import SearoomVectorEnv


@pytest.mark.parametrize(
    ("kwargs", "path"),
    [
        ({"shield_config": {"action_period": 1e200}}, "shield.action_period"),
        ({"shield_config": {"rule17": {"tcpa": 1e300}}}, "shield.rule17.tcpa"),
        ({"shield_config": {"rnage": 1.0}}, "shield.rnage"),
        ({"shield_config": {"colreg_manoeuvre": {"pass_time": "x"}}}, None),
        ({"shield_horizon": math.inf}, "shield.horizon"),
        ({"reward_weights": {"goal": math.inf}}, "config.rewards.goal"),
        ({"reward_weights": {"goal": -1.0}}, "config.rewards.goal"),
        ({"reward_weights": {"goal": True}}, "config.rewards.goal"),
        ({"reward_weights": {"goal": object()}}, "config.rewards.goal"),
        ({"sensing_range": math.nan}, "config.sensing_range"),
        ({"sensing_range": -5.0}, "config.sensing_range"),
        ({"k_obstacles": -1}, "config.k_obstacles"),
        ({"terminate_on_collision": "no"}, "config.terminate_on_collision"),
        ({"colreg_rewards": {"clear_turn_deg": 0.0}}, "config.colreg_rewards.clear_turn_deg"),
        ({"family_params": {"behavior": "colreg"}}, "params.behavior"),
    ],
)
def test_the_rejected_field_is_the_path(kwargs, path):
    with pytest.raises(InvalidArgumentError) as e:
        SearoomEnv("head_on", **kwargs)
    if path is None:  # nested: the path is the field's, whatever it is
        path = "shield.colreg_manoeuvre.pass_time"
    assert e.value.path == path
    assert path.rsplit(".", 1)[-1] in str(e.value)
    with pytest.raises(InvalidArgumentError) as e:
        SearoomVectorEnv(2, "head_on", **kwargs)
    assert e.value.path == path


def test_errors_the_python_layer_raises_on_documents_have_paths_too():
    with pytest.raises(InvalidArgumentError) as e:
        SearoomEnv("head_on", shield_config={"mode": "vo"})
    assert e.value.path == "shield_config.mode"
    with pytest.raises(InvalidArgumentError) as e:
        SearoomEnv("head_on", family_params=[1])
    assert e.value.path == "family_params"
    deep: dict = {}
    deep["self"] = deep
    with pytest.raises(InvalidArgumentError) as e:
        SearoomEnv("head_on", reward_weights=deep)
    assert e.value.path == "reward_weights"


def test_errors_that_name_no_field_have_no_path():
    with pytest.raises(InvalidArgumentError) as e:
        SearoomEnv("head_on", shield="vo2")
    assert e.value.path is None
    env = SearoomEnv("head_on")
    env.reset(seed=0)
    with pytest.raises(InvalidArgumentError) as e:
        env.step(np.zeros(3, np.float32))
    assert e.value.path is None
    assert InvalidArgumentError("made in Python").path is None


def test_scenario_fields_are_paths_below_scenario():
    s = generate_scenario("head_on", 1)
    s["own_ship"]["ship"]["length"] = math.nan
    with pytest.raises(InvalidArgumentError) as e:
        SearoomEnv(s)
    assert e.value.path == "scenario.own_ship.ship.length"
    s["own_ship"]["ship"]["length"] = -3.0
    with pytest.raises(InvalidArgumentError) as e:
        SearoomEnv("head_on").reset(seed=0, options={"scenario": s})
    assert e.value.path == "scenario.own_ship.ship.length"


def test_numpy_scalars_and_tuples_are_plain_values():
    env = SearoomEnv(
        "head_on",
        reward_weights={"goal": np.float32(2.0), "progress": np.int64(1)},
        shield_config={"rule17": {"tcpa": np.float64(30.0)}, "colreg_manoeuvre": {}},
        terminate_on_collision=np.bool_(True),
    )
    env.reset(seed=0)
    s = generate_scenario("head_on", 1)
    position = s["own_ship"]["ship"]["position"]
    s["own_ship"]["ship"]["position"] = (np.float32(position[0]), position[1])
    SearoomEnv(s).reset(seed=0)


def test_values_keep_their_json_types():
    # pythonize would take any truthy value as a bool and True as 1.0; the documents keep
    # JSON's typing.
    for kwargs in (
        {"terminate_on_collision": 1},
        {"reward_weights": {"goal": True}},
        {"k_obstacles": 4.0},
        {"reward_weights": {"goal": "1"}},
        {"reward_weights": {"goal": np.array([1.0])}},
        {"family_params": {1: 2}},
    ):
        with pytest.raises(InvalidArgumentError):
            SearoomEnv("head_on", **kwargs)


def test_integers_beyond_64_bits_are_floats_as_json_read_them():
    with pytest.raises(InvalidArgumentError, match="1e6 s") as e:
        SearoomEnv("head_on", shield_config={"rule17": {"tcpa": 2**70}})
    assert e.value.path == "shield.rule17.tcpa"
    with pytest.raises(InvalidArgumentError, match="NaN or infinite") as e:
        SearoomEnv("head_on", shield_config={"rule17": {"tcpa": 10**400}})
    assert e.value.path == "shield.rule17.tcpa"


def test_documents_come_back_as_dicts_and_lists():
    s = generate_scenario("head_on", 1)
    assert isinstance(s, dict)
    assert isinstance(s["own_ship"]["ship"]["position"], list)
    assert _native.generate_scenario("head_on", 1, {"n_ships": 1}) == generate_scenario(
        "head_on", 1, n_ships=1
    )
    assert AUDIT_DEFAULTS == _native.default_audit_config()
    assert all(isinstance(v, float) for v in AUDIT_DEFAULTS.values())
    with pytest.raises(InvalidArgumentError) as e:
        _native.generate_scenario("head_on", 1, {"n_ships": "3"})
    assert e.value.path == "params.n_ships"


def test_native_defaults_are_none():
    env = _native.Env()
    env.reset("head_on", 0)
    _native.Env(None, None, None).reset("head_on", 0)
    _native.Batch(2).reset([0, 1])


def test_a_missing_scenario_file_is_a_missing_file_error(tmp_path):
    missing = tmp_path / "no_such.json"
    for make in (lambda: SearoomEnv(missing), lambda: SearoomVectorEnv(2, missing)):
        with pytest.raises(MissingFileError, match=r"no_such\.json") as e:
            make()
        assert isinstance(e.value, FileNotFoundError)
        assert isinstance(e.value, InvalidArgumentError)
        assert isinstance(e.value, SearoomError)
        assert e.value.path == "scenario"


def test_a_missing_model_file_is_a_missing_file_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such model file") as e:
        load_policy(str(tmp_path / "model.zip"))
    assert isinstance(e.value, MissingFileError)
    assert isinstance(e.value, InvalidArgumentError)  # what it raised before
