"""The Python env API's contract on bad input (issue 20): every bad argument raises
InvalidArgumentError naming the field, no given value is silently dropped, and nothing is
answered with a placeholder before the first reset."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from searoom.env import MAX_NESTING, SearoomEnv
from searoom.exceptions import InvalidArgumentError, ResetNeededError
from searoom.vector import SearoomVectorEnv

MAPPING_ARGS = ("reward_weights", "colreg_rewards", "shield_config", "family_params")


@pytest.mark.parametrize("name", MAPPING_ARGS)
@pytest.mark.parametrize("value", [[1, 2], "goal", "x", 3, 1.5, (("goal", 1),), b"ab"])
def test_mapping_arguments_that_are_not_dicts(name, value):
    with pytest.raises(InvalidArgumentError, match=name):
        SearoomEnv(**{name: value})
    with pytest.raises(InvalidArgumentError, match=name):
        SearoomVectorEnv(2, **{name: value})


@pytest.mark.parametrize("options", [[1], "scenario", 3, ("scenario",)])
def test_reset_options_that_are_not_dicts(options):
    with pytest.raises(InvalidArgumentError, match="options"):
        SearoomEnv().reset(seed=0, options=options)
    with pytest.raises(InvalidArgumentError, match="options"):
        SearoomVectorEnv(2).reset(seed=0, options=options)


@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"shield_config": {"mode": "vo"}}, "shield="),
        ({"shield_config": {"horizon": 10.0}}, "shield_horizon="),
        ({"shield_config": {"inflation": "none"}}, "inflation="),
        ({"shield_config": {"colreg": False}}, "colreg_constraints="),
        ({"family_params": {"n_ships": 3}}, "n_ships="),
        # Even when it agrees with the argument: one place for each value.
        ({"shield": "vo", "shield_config": {"mode": "vo"}}, "shield="),
    ],
)
def test_a_field_with_an_argument_of_its_own_is_refused(kwargs, argument):
    """The argument would override it silently (shield_config={"mode": "vo"} ran hivo)."""
    with pytest.raises(InvalidArgumentError, match=argument):
        SearoomEnv(**kwargs)


def test_other_shield_fields_still_win():
    env = SearoomEnv(shield_config={"range": 1.0}, shield_horizon=1e-3)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(2, np.float32))
    assert info["shield"]["n_cones"] == 0


def test_no_placeholders_before_reset():
    with pytest.raises(ResetNeededError, match="sensing_range"):
        _ = SearoomEnv().sensing_range
    vec = SearoomVectorEnv(2)
    with pytest.raises(ResetNeededError, match="seeds"):
        vec.seeds()
    for name in ("seed", "sensing_range"):
        with pytest.raises(ResetNeededError, match=name):
            vec.get_attr(name)
    vec.reset(seed=[2**64 - 1, 3])
    assert vec.seeds() == [2**64 - 1, 3]
    env = SearoomEnv()
    env.reset(seed=0)
    assert env.sensing_range > 1.0


def _nested(depth, kind):
    root = {} if kind == "dict" else []
    node = root
    for _ in range(depth):
        child = {} if kind == "dict" else []
        if kind == "dict":
            node["a"] = child
        else:
            node.append(child)
        node = child
    return root


@pytest.mark.parametrize("kind", ["dict", "list"])
def test_deep_nesting_is_an_invalid_argument(kind):
    deep = _nested(100_000, kind)
    for name in MAPPING_ARGS:
        with pytest.raises(InvalidArgumentError, match=f"{name}: nested more than"):
            SearoomEnv(**{name: {"x": deep}})
    with pytest.raises(InvalidArgumentError, match="scenario: nested more than"):
        SearoomEnv(scenario={"x": deep})
    with pytest.raises(InvalidArgumentError, match="scenario: nested more than"):
        SearoomEnv().reset(seed=0, options={"scenario": {"x": deep}})
    cycle: dict = {}
    cycle["self"] = cycle
    with pytest.raises(InvalidArgumentError, match="family_params"):
        SearoomEnv(family_params=cycle)


def test_nesting_up_to_the_bound_reaches_the_field_check():
    # Within the bound the native side answers (an unknown field), not the depth check.
    with pytest.raises(InvalidArgumentError, match="unknown field") as e:
        SearoomEnv(shield_config={"x": _nested(MAX_NESTING - 2, "dict")})
    assert "nested" not in str(e.value)


@pytest.mark.parametrize(
    "action",
    [
        np.uint64(2**63),
        np.array(2**64 - 1, dtype=np.uint64),
        2**63,
        2**70,
    ],
)
def test_out_of_range_discrete_actions_are_printed_as_given(action):
    env = SearoomEnv(action_type="discrete")
    env.reset(seed=0)
    with pytest.raises(InvalidArgumentError, match=str(int(action))):
        env.step(action)


def test_out_of_range_discrete_batch_actions_are_printed_as_given():
    vec = SearoomVectorEnv(2, action_type="discrete")
    vec.reset(seed=0)
    for dtype in (np.uint64, np.uint32, np.uint8):
        big = np.iinfo(dtype).max
        with pytest.raises(InvalidArgumentError, match=rf"actions\[0\] = {big}:"):
            vec.step(np.array([big, 0], dtype=dtype))
    with pytest.raises(InvalidArgumentError, match=r"actions\[1\] = -1:"):
        vec.step(np.array([0, -1], dtype=np.int8))


def test_masked_actions():
    env = SearoomEnv()
    env.reset(seed=0)
    masked = np.ma.array([0.5, 0.5], mask=[True, False], dtype=np.float32)
    with pytest.raises(InvalidArgumentError, match="masked"):
        env.step(masked)
    # Nothing masked: the values are the action, as the plain array's.
    plain = SearoomEnv()
    plain.reset(seed=0)
    a = plain.step(np.array([0.5, 0.5], np.float32))
    b = env.step(np.ma.array([0.5, 0.5], mask=False, dtype=np.float32))
    np.testing.assert_array_equal(a[0], b[0])
    vec = SearoomVectorEnv(2)
    vec.reset(seed=0)
    with pytest.raises(InvalidArgumentError, match="masked"):
        vec.step(np.ma.array(np.zeros((2, 2), np.float32), mask=[[0, 1], [0, 0]]))
    discrete = SearoomEnv(action_type="discrete")
    discrete.reset(seed=0)
    with pytest.raises(InvalidArgumentError, match="masked"):
        discrete.step(np.ma.array(1, mask=True))


# Any value of any type for a mapping argument: a dict of it is checked by the native side,
# anything else is refused here; either way InvalidArgumentError naming the argument (or,
# for a key of the wrong type, the native field check), never another exception.
values = st.recursive(
    st.one_of(
        st.none(),
        st.booleans(),
        st.integers(),
        st.floats(),
        st.text(max_size=5),
        st.binary(max_size=3),
    ),
    lambda inner: st.one_of(
        st.lists(inner, max_size=3),
        st.tuples(inner),
        st.dictionaries(st.text(max_size=6), inner, max_size=3),
    ),
    max_leaves=12,
)


@settings(max_examples=300)
@given(st.sampled_from(MAPPING_ARGS), values)
def test_any_value_of_a_mapping_argument_is_accepted_or_an_invalid_argument(name, value):
    try:
        SearoomEnv(**{name: value})
    except InvalidArgumentError:
        pass


@settings(max_examples=200)
@given(values)
def test_any_reset_options_are_accepted_or_an_invalid_argument(options):
    env = SearoomEnv()
    try:
        env.reset(seed=0, options=options)
    except InvalidArgumentError:
        pass


def test_sb3_options_that_are_not_dicts():
    pytest.importorskip("stable_baselines3")
    from searoom.vector import make_sb3_vec_env

    venv = make_sb3_vec_env("searoom/HeadOn-v0", 2, seed=0)
    venv.set_options(["x", {}])
    with pytest.raises(InvalidArgumentError, match="options='x'"):
        venv.reset()
    venv.set_options({"scenario": "head_on"})
    assert venv.reset().shape[0] == 2
