"""Episode logs (schema searoom.episode/1): what the recorder writes, and the validator."""

import copy
import json
import math
import re

import numpy as np
import pytest

from searoom import evaluation as ev
from searoom.episode_log import (
    ENCOUNTER_ROLES,
    SCHEMA,
    SchemaError,
    read_episode_log,
    validate_episode_log,
    write_episode_log,
)
from searoom.policies import load_policy


@pytest.fixture(scope="module")
def logs():
    case = ev.scenario_case("crossing_give_way", [3, 4])
    results = ev.run_episodes(case, load_policy("vo"), record=True)
    return [r.log for r in results]


def test_log_follows_schema_and_round_trips(logs, tmp_path):
    log = logs[0]
    validate_episode_log(log)
    path = tmp_path / "episode_0000.json"
    write_episode_log(log, path)
    assert read_episode_log(path) == json.loads(json.dumps(log))
    assert log["schema"] == SCHEMA
    assert log["policy"] == "vo" and log["shield"] == "hivo" and log["seed"] == 3
    assert log["ships"][0]["role"] == "ego"
    assert all(s["role"] == "traffic" for s in log["ships"][1:])


def test_log_samples_match_steps_and_outcome(logs):
    log = logs[0]
    n = log["outcome"]["steps"]
    assert len(log["steps"]["t"]) == n
    for ship in log["ships"]:
        assert len(ship["x"]) == n + 1
        assert ship["t"][0] == 0.0
        assert ship["t"][-1] == pytest.approx(n * log["dt"])
    assert log["steps"]["t"] == pytest.approx([(k + 1) * log["dt"] for k in range(n)])
    assert log["outcome"]["return"] == pytest.approx(sum(log["steps"]["reward"]))
    # Exact sensing: the tracked inflation adds nothing. Logs written before the field
    # validate without it.
    assert log["steps"]["max_inflation"] == [0.0] * n
    older = copy.deepcopy(log)
    del older["steps"]["max_inflation"]
    validate_episode_log(older)
    # The episode ends at the goal (the VO planner reaches it in this family's episodes).
    ego = log["ships"][0]
    goal = log["goal"]
    if log["outcome"]["goal_reached"]:
        d = math.hypot(ego["x"][-1] - goal["x"], ego["y"][-1] - goal["y"])
        assert d <= goal["radius"] + 1e-9


def test_cpa_is_the_closest_observed_sample(logs):
    log = logs[0]
    ego = log["ships"][0]
    for cpa in log["cpa"]:
        ship = next(s for s in log["ships"] if s["id"] == cpa["ship_id"])
        centre = np.hypot(np.subtract(ship["x"], ego["x"]), np.subtract(ship["y"], ego["y"]))
        k = int(np.argmin(centre))
        assert cpa["t"] == ship["t"][k]
        assert cpa["ego"] == [ego["x"][k], ego["y"][k]]
        # Surface gap: centre distance minus both collision radii (sqrt(L^2 + B^2) / 2).
        radii = sum(math.hypot(s["length"], s["beam"]) / 2 for s in (ship, ego))
        assert cpa["distance"] == pytest.approx(centre[k] - radii)


def test_encounter_phases_use_encounter_names(logs):
    phases = [e for log in logs for e in log["encounters"]]
    assert phases, "a crossing give-way episode holds an encounter role"
    assert {e["role"] for e in phases} <= set(ENCOUNTER_ROLES)
    assert "crossing_give_way" in {e["role"] for e in phases}
    for e in phases:
        assert e["t_start"] <= e["t_end"]


def test_plot_reads_the_log(logs):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    from searoom.plot import plot_episode_log

    fig, ax = plot_episode_log(logs[0])
    assert ax.get_lines()
    matplotlib.pyplot.close(fig)


@pytest.mark.parametrize(
    ("mutate", "field"),
    [
        (lambda g: g.update(schema="searoom.episode/0"), "schema"),
        (lambda g: g.pop("dt"), "dt"),
        (lambda g: g["ships"][0].update(role="traffic"), "ships[0].role"),
        (lambda g: g["ships"][1]["x"].pop(), "ships[1].x"),
        (lambda g: g["steps"]["intervened"].__setitem__(0, 1), "steps.intervened[0]"),
        (lambda g: g["steps"]["violations"].pop("rule15"), "steps.violations.rule15"),
        (lambda g: g["steps"]["max_inflation"].pop(), "steps.max_inflation"),
        (lambda g: g["goal"].pop("radius"), "goal.radius"),
        (lambda g: g["encounters"][0].update(role="crossing"), "encounters[0].role"),
        (lambda g: g["outcome"].update(steps=1), "outcome.steps"),
        (lambda g: g.update(shield="on"), "shield"),
    ],
)
def test_validator_names_the_broken_field(logs, mutate, field):
    log = copy.deepcopy(logs[0])
    mutate(log)
    with pytest.raises(SchemaError, match=re.escape(f"`{field}`")):
        validate_episode_log(log)


def test_reading_hostile_log_files(tmp_path):
    import os

    os.mkfifo(tmp_path / "fifo.json")
    (tmp_path / "dir.json").mkdir()
    (tmp_path / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    (tmp_path / "bad.json").write_bytes(b"\xff\xfe{")
    for name, message in [
        ("fifo.json", "not a regular file"),
        ("dir.json", "not a regular file"),
        ("missing.json", "no such file"),
        ("deep.json", "not JSON"),
        ("bad.json", "not JSON"),
    ]:
        with pytest.raises(SchemaError, match=message):
            read_episode_log(tmp_path / name)
