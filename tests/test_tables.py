"""The tables Python reads from the native module instead of keeping its own copies: the
reward terms (names, definitions, default weights) and the shield modes."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import searoom
from searoom import _native
from searoom.env import SHIELD_MODES
from searoom.episode_log import _SHIELD_MODES as LOG_SHIELD_MODES
from searoom.policies import SHIELD_MODES as DEPLOYMENT_SHIELDS


def test_reward_term_table_agrees_with_the_names_and_weights():
    table = _native.reward_term_table()
    assert [name for name, _, _ in table] == _native.reward_term_names()
    assert {name: w for name, _, w in table} == _native.default_reward_weights()
    assert len({name for name, _, _ in table}) == len(table) == 12
    for name, definition, weight in table:
        assert definition.strip() and np.isfinite(weight), name


def test_the_env_docstring_shows_every_term_with_its_definition_and_weight():
    doc = searoom.SearoomEnv.__doc__
    for name, definition, weight in _native.reward_term_table():
        assert f"| `{name}` | {definition} | {weight:g} |" in doc


def test_info_reward_terms_are_the_tables_terms():
    env = gym.make("searoom/HeadOn-v0")
    env.reset(seed=0)
    info = env.step(env.action_space.sample())[4]
    assert list(info["reward_terms"]) == _native.reward_term_names()


def test_shield_modes_come_from_the_native_module():
    assert SHIELD_MODES == tuple(_native.shield_mode_names()) == LOG_SHIELD_MODES
    assert set(SHIELD_MODES) == {"off", "vo", "ivo", "hivo"}
    assert DEPLOYMENT_SHIELDS == (*SHIELD_MODES, "colreg")


@pytest.mark.parametrize("mode", SHIELD_MODES)
def test_every_listed_shield_mode_makes_an_env(mode):
    env = gym.make("searoom/HeadOn-v0", shield=mode)
    env.reset(seed=1)
    env.step(env.action_space.sample())


def test_an_unlisted_shield_mode_is_refused_naming_the_choices():
    with pytest.raises(searoom.InvalidArgumentError, match="expected one of"):
        gym.make("searoom/HeadOn-v0", shield="rvo")
