"""The evaluation: intervals, batched rollouts, the per-step distance fields, the outputs."""

import csv
import json
import math

import gymnasium as gym
import numpy as np
import pytest

import searoom
from searoom import evaluation as ev
from searoom.policies import goal_actions, load_policy


def test_wilson_interval_known_values():
    # Reference values of the Wilson score interval at z = 1.96.
    assert ev.wilson_interval(0, 10) == pytest.approx((0.0, 0.27753), abs=1e-5)
    assert ev.wilson_interval(5, 10) == pytest.approx((0.23659, 0.76341), abs=1e-5)
    assert ev.wilson_interval(10, 10) == pytest.approx((0.72247, 1.0), abs=1e-5)
    lo, hi = ev.wilson_interval(1, 3)
    assert lo < 1 / 3 < hi


def test_mean_ci():
    m, lo, hi = ev.mean_ci([1.0, 2.0, 3.0, 4.0])
    half = 1.959963984540054 * np.std([1, 2, 3, 4], ddof=1) / 2
    assert (m, lo, hi) == pytest.approx((2.5, 2.5 - half, 2.5 + half))
    assert ev.mean_ci([]) == (None, None, None)
    assert ev.mean_ci([7.0]) == (7.0, None, None)


def test_info_min_clearance_and_min_dcpa_match_the_state():
    env = gym.make("searoom/MultiShip-v0", n_ships=4)
    obs, _ = env.reset(seed=5)
    for _ in range(30):
        obs, _, term, trunc, info = env.step(goal_actions(obs[None])[0])
        s = env.unwrapped.state()
        gap = np.hypot(s["x"][1:] - s["x"][0], s["y"][1:] - s["y"][0])
        gap -= s["collision_radii"][1:] + s["collision_radii"][0]
        assert info["min_clearance"] == pytest.approx(gap.min(), rel=1e-12)
        # DCPA of approaching ships, from the true velocities over ground.
        p = np.stack([s["x"][1:] - s["x"][0], s["y"][1:] - s["y"][0]], 1)
        v = np.stack([s["vx"][0] - s["vx"][1:], s["vy"][0] - s["vy"][1:]], 1)
        tcpa = (p * v).sum(1) / np.maximum((v * v).sum(1), 1e-12)
        dcpa = np.hypot(*(p - v * tcpa[:, None]).T)
        approaching = tcpa > 0
        expected = dcpa[approaching].min() if approaching.any() else math.inf
        assert info["min_dcpa"] == pytest.approx(expected, rel=1e-6, abs=1e-6)
        if term or trunc:
            break


def test_min_clearance_is_inf_without_traffic():
    scenario = searoom.env.generate_scenario("head_on", 0)
    scenario["targets"] = []
    env = gym.make("searoom/HeadOn-v0", scenario=scenario)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(2, np.float32))
    assert info["min_clearance"] == math.inf and info["min_dcpa"] == math.inf


def test_batch_equals_single_episodes():
    # A batch of episodes gives each episode exactly what it gives when run alone.
    seeds = [11, 12, 13]
    for name in ("random", "vo"):
        policy = load_policy(name)
        batch = ev.run_episodes(ev.scenario_case("overtaken", seeds), policy)
        for r in batch:
            (alone,) = ev.run_episodes(ev.scenario_case("overtaken", [r.seed]), policy)
            assert alone.metrics == r.metrics


def test_evaluation_is_deterministic():
    cases = ev.suite("tiny", episodes=2)
    a = ev.evaluate(["random@hivo"], cases, progress=False)
    b = ev.evaluate(["random@hivo"], cases, progress=False)
    assert [r.metrics for r in a] == [r.metrics for r in b]
    assert [r.log for r in a] == [r.log for r in b]


def test_tiny_suite_rows_and_outputs(tmp_path):
    cases = ev.suite("tiny", episodes=3, seed=1)
    assert [c.family for c in cases] == ["head_on", "crossing_stand_on"]
    results = ev.evaluate(["random@off", "vo"], cases, progress=False)
    assert len(results) == 2 * 2 * 3
    rows = ev.summarize(results)
    assert [(r["policy"], r["family"]) for r in rows] == [
        ("random@off", "head_on"),
        ("random@off", "crossing_stand_on"),
        ("vo@colreg", "head_on"),
        ("vo@colreg", "crossing_stand_on"),
    ]
    for row in rows:
        eps = [r for r in results if (r.policy, r.family) == (row["policy"], row["family"])]
        k = sum(r.metrics["goal"] for r in eps)
        assert row["goal"]["value"] == k / 3
        assert (row["goal"]["lo"], row["goal"]["hi"]) == ev.wilson_interval(k, 3)
        assert row["min_distance"]["value"] == pytest.approx(
            np.mean([r.metrics["min_distance"] for r in eps])
        )
        assert all(r.metrics["intervened"] == 0.0 for r in eps) == (row["policy"] == "random@off")
    paths = ev.write_outputs(tmp_path, results, rows)
    with open(paths["csv"]) as f:
        lines = list(csv.DictReader(f))
    n_colregs = 1 + len(ev.colregs.ENCOUNTER_TYPES)
    assert len(lines) == len(rows) * (len(ev.RATE_METRICS) + len(ev.MEAN_METRICS) + n_colregs)
    doc = json.loads(paths["json"].read_text())
    assert len(doc["episodes"]) == len(results) and doc["rows"][0]["policy"] == "random@off"
    assert "| `vo@colreg` | head_on | 3 |" in paths["markdown"].read_text()
    assert (tmp_path / "fig_collision.png").stat().st_size > 0
    assert (tmp_path / "traj_head_on.png").stat().st_size > 0
    # The first seed of each family and policy is logged.
    assert len(list((tmp_path / "episodes").glob("episode_*.json"))) == 4


def test_suite_options(tmp_path):
    cases = ev.suite("default", episodes=2, families=["harbour"])
    assert [c.family for c in cases] == ["harbour"] + ["imazu"] * 22
    assert {c.env_kwargs["family_params"]["imazu_case"] for c in cases[1:]} == set(range(1, 23))
    scenario = searoom.env.generate_scenario("head_on", 2)
    (tmp_path / "a.json").write_text(json.dumps(scenario))
    cases = ev.suite("tiny", imazu=False, scenario_dir=tmp_path)
    assert cases[-1].family == tmp_path.name and cases[-1].env_kwargs["scenario"].endswith("a.json")
    with pytest.raises(searoom.InvalidArgumentError, match="no such directory"):
        ev.suite("tiny", scenario_dir=tmp_path / "missing")
    with pytest.raises(searoom.InvalidArgumentError, match="suite 'huge'"):
        ev.suite("huge")
    with pytest.raises(searoom.InvalidArgumentError, match="not a family"):
        ev.scenario_case("head_of", [0])


def test_builtin_policies_on_discrete_actions():
    case = ev.scenario_case("crossing_stand_on", [0, 1, 2])
    goal = ev.run_episodes(case, load_policy("goal", "off", action_type="discrete"))
    assert all(r.metrics["goal"] for r in goal)
    # Random manoeuvres are valid indices (the env rejects anything else) and wander off.
    random = ev.run_episodes(case, load_policy("random", "off", action_type="discrete"))
    assert not any(r.metrics["goal"] for r in random)


def test_suite_refuses_what_would_merge_or_overflow_rows():
    from searoom.exceptions import InvalidArgumentError

    with pytest.raises(InvalidArgumentError, match="empty list"):
        ev.suite("tiny", families=[])
    with pytest.raises(InvalidArgumentError, match="more than once"):
        ev.suite("tiny", families=["head_on", "head_on"])
    with pytest.raises(InvalidArgumentError, match="2\\*\\*64"):
        ev.suite("tiny", seed=2**64 - 2)  # 3 seeds: the last one beyond u64
    cases = ev.suite("tiny", seed=2**64 - 3, episodes=3)
    assert cases[0].seeds == range(2**64 - 3, 2**64)  # a range: no list of 10**9 seeds either
    assert len(ev.suite("tiny", episodes=10**9)[0].seeds) == 10**9


def test_the_evaluation_modules_import_only_earlier_ones():
    """statistics <- suite <- rollout <- report: each module of the package imports only
    modules before it (no import circles), and the package re-exports them."""
    import ast
    from pathlib import Path

    order = ["statistics", "suite", "rollout", "report"]
    folder = Path(ev.__file__).parent
    for k, name in enumerate(order):
        tree = ast.parse((folder / f"{name}.py").read_text())
        imported = {
            node.module.rpartition(".")[2]
            for node in ast.walk(tree)
            if isinstance(node, ast.ImportFrom)
            and node.module
            and node.module.startswith("searoom.evaluation.")
        }
        assert imported <= set(order[:k]), (name, imported)
    for name in ("run_episodes", "scenario_case", "suite", "summarize", "write_outputs"):
        assert getattr(ev, name).__module__.startswith("searoom.evaluation."), name
