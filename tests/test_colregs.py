"""searoom.colregs: encounter verdicts from hand-built logs, live episodes and the CLI."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from searoom import colregs
from searoom.episode_log import SchemaError, write_episode_log
from searoom.evaluation import run_episodes, scenario_case
from searoom.exceptions import InvalidArgumentError
from searoom.policies import load_policy

N = 200


def sail(start, course_deg, speed, turns=()):
    """A 4 m USV from `start` on compass course `course_deg`; `turns` are (t, alteration
    to starboard in degrees), steered at 10 degrees per second."""
    x, y = start
    c, c_cmd = course_deg, course_deg
    xs, ys, hs, vs = [], [], [], []
    for k in range(N):
        for t, alter in turns:
            if t == k:
                c_cmd = course_deg + alter
        xs.append(x)
        ys.append(y)
        hs.append(math.radians(90 - c))
        vs.append(speed)
        c += max(-10.0, min(10.0, c_cmd - c))
        h = math.radians(90 - c)
        x += speed * math.cos(h)
        y += speed * math.sin(h)
    return {"x": xs, "y": ys, "heading": hs, "speed": vs}


def make_log(*ships):
    """A minimal valid episode log holding `ships` (own ship first)."""
    n = N - 1
    return {
        "schema": "searoom.episode/1",
        "dt": 1.0,
        "env_id": None,
        "scenario": None,
        "seed": 0,
        "policy": "hand-built",
        "shield": "off",
        "ships": [
            {
                "id": i,
                "role": "ego" if i == 0 else "traffic",
                "length": 4.0,
                "beam": 1.6,
                "t": [float(k) for k in range(N)],
                **s,
            }
            for i, s in enumerate(ships)
        ],
        "obstacles": {"discs": [], "polygons": []},
        "goal": {"x": 0.0, "y": 1000.0, "radius": 10.0},
        "steps": {
            **{k: [0.0] * n for k in ("t", "reward", "cost", "correction")},
            **{k: [None] * n for k in ("min_ttc_after", "goal_distance")},
            **{k: [False] * n for k in ("intervened", "infeasible", "rules_relaxed")},
            "commanded": [[0.0, 0.0]] * n,
            "executed": [[0.0, 0.0]] * n,
            "violations": {r: [False] * n for r in ("rule14", "rule15", "rule16", "rule17")},
        },
        "cpa": [],
        "encounters": [],
        "outcome": {
            "terminated": False,
            "truncated": True,
            "collision": False,
            "goal_reached": False,
            "out_of_bounds": False,
            "steps": n,
            "return": 0.0,
            "min_distance": None,
            "min_dcpa": None,
        },
    }


# The target crosses from starboard heading west; both reach (0, 300) at t = 100 s.
TARGET = sail((300.0, 300.0), 270.0, 3.0)


def failed(v):
    return sorted(c["name"] for c in v["checks"] if not c["passed"])


def rule(v, name):
    return next(r for r in v["rules"] if r["rule"] == name)


def test_compliant_give_way_passes_every_rule():
    own = sail((0.0, 0.0), 0.0, 3.0, [(10, 60), (140, 0)])
    (v,) = colregs.audit_log(make_log(own, TARGET))
    assert v["type"] == "crossing_give_way" and v["ship_id"] == 1
    assert v["compliant"], v
    assert v["end_reason"] == "passed"
    assert {r["rule"]: r["verdict"] for r in v["rules"]} == {
        "rule8": "pass",
        "rule13": "not_applicable",
        "rule14": "not_applicable",
        "rule15": "pass",
        "rule16": "pass",
        "rule17": "not_applicable",
    }
    assert v["figures"]["passing_distance"] == pytest.approx(60.0)
    assert v["figures"]["tcpa_onset"] == pytest.approx(100.0)


@pytest.mark.parametrize(
    ("turns", "fails", "rules"),
    [
        ([(60, 90)], {"early"}, {"rule16"}),  # late
        ([(10, 10)], {"early", "substantial", "well_clear"}, {"rule8", "rule16"}),  # small
        ([(10, -60)], {"no_port_turn"}, {"rule15"}),  # port turn
        ([(40, 25)], {"well_clear"}, {"rule8"}),  # too close
    ],
)
def test_each_give_way_failure_fails_its_rule(turns, fails, rules):
    own = sail((0.0, 0.0), 0.0, 3.0, turns)
    (v,) = colregs.audit_log(make_log(own, TARGET))
    assert fails <= set(failed(v)), v
    for r in rules:
        assert rule(v, r)["verdict"] == "fail"
        assert rule(v, r)["reasons"]
    assert not v["compliant"]


def test_stand_on_course_change_fails_rule17():
    give_way = sail((-300.0, 300.0), 90.0, 3.0, [(10, 60)])
    kept = colregs.audit_log(make_log(sail((0.0, 0.0), 0.0, 3.0), give_way))
    assert kept[0]["type"] == "crossing_stand_on" and kept[0]["compliant"], kept
    turned = colregs.audit_log(make_log(sail((0.0, 0.0), 0.0, 3.0, [(20, 30)]), give_way))
    assert failed(turned[0]) == ["kept_course"]
    assert rule(turned[0], "rule17")["verdict"] == "fail"


def test_config_changes_the_thresholds_and_is_checked():
    own = sail((0.0, 0.0), 0.0, 3.0, [(10, 10)])
    (strict,) = colregs.audit_log(make_log(own, TARGET))
    assert "substantial" in failed(strict)
    (lenient,) = colregs.audit_log(make_log(own, TARGET), {"min_alteration_deg": 5})
    assert "substantial" not in failed(lenient)
    with pytest.raises(InvalidArgumentError, match=r"config\.nope"):
        colregs.audit_log(make_log(own, TARGET), {"nope": 1})
    with pytest.raises(InvalidArgumentError, match=r"config\.pass_time"):
        colregs.audit_log(make_log(own, TARGET), {"pass_time": float("nan")})
    with pytest.raises(InvalidArgumentError, match="early_fraction"):
        colregs.audit_log(make_log(own, TARGET), {"early_fraction": 2})


def test_defaults_are_no_more_lenient_than_the_floors():
    d = colregs.AUDIT_DEFAULTS
    assert d["min_alteration_deg"] >= 20 and d["min_speed_cut"] >= 0.5
    assert d["early_fraction"] >= 0.5 and d["port_tolerance_deg"] <= 10
    assert d["stand_on_course_deg"] <= 10 and d["stand_on_speed"] <= 0.2
    assert d["pass_lengths"] >= 1 and d["pass_time"] >= 10


def test_malformed_logs_raise_naming_the_field():
    own = sail((0.0, 0.0), 0.0, 3.0)
    log = make_log(own, TARGET)
    del log["ships"][1]["heading"]
    with pytest.raises(SchemaError, match=r"ships\[1\]\.heading"):
        colregs.audit_log(log)
    log = make_log(own, TARGET)
    log["ships"][0]["x"] = log["ships"][0]["x"][:-1]
    with pytest.raises(SchemaError, match=r"ships\[0\]\.x"):
        colregs.audit_log(log)
    with pytest.raises(SchemaError):
        colregs.audit_log([1, 2])
    with pytest.raises(InvalidArgumentError, match="x: expected shape"):
        colregs.audit_tracks(
            [0.0, 1.0],
            np.zeros((2, 3)),
            np.zeros((2, 2)),
            np.zeros((2, 2)),
            np.zeros((2, 2)),
            [4.0, 4.0],
            [2.0, 2.0],
        )


def test_live_recorder_equals_the_log_and_is_deterministic():
    policy = load_policy("vo", None)
    case = scenario_case("crossing_give_way", [3, 4])
    first = run_episodes(case, policy, record=True)
    again = run_episodes(case, policy, record=True)
    for a, b in zip(first, again, strict=True):
        assert a.encounters, "the family starts in an encounter"
        assert a.encounters == colregs.audit_log(a.log)
        assert a.encounters == b.encounters


def test_summarize_counts_encounters_with_wilson_intervals():
    own_ok = sail((0.0, 0.0), 0.0, 3.0, [(10, 60), (140, 0)])
    own_bad = sail((0.0, 0.0), 0.0, 3.0, [(10, -60)])
    vs = colregs.audit_log(make_log(own_ok, TARGET)) + colregs.audit_log(make_log(own_bad, TARGET))
    s = colregs.summarize(vs)
    assert s["overall"]["n"] == 2 and s["overall"]["compliant"] == 1
    assert s["crossing_give_way"]["value"] == 0.5
    assert 0 < s["overall"]["lo"] < 0.5 < s["overall"]["hi"] < 1
    assert s["head_on"]["n"] == 0 and s["head_on"]["value"] is None
    assert ["crossing_give_way: no_port_turn", 1] in s["top_failures"]


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "searoom", "colregs", *args],
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_cli_prints_verdicts_of_a_file_and_a_folder(tmp_path):
    own = sail((0.0, 0.0), 0.0, 3.0, [(10, -60)])
    write_episode_log(make_log(own, TARGET), tmp_path / "episode_0000.json")
    proc = _cli(str(tmp_path / "episode_0000.json"))
    assert proc.returncode == 0, proc.stderr
    assert "crossing_give_way" in proc.stdout and "NOT COMPLIANT" in proc.stdout
    assert "no_port_turn" in proc.stdout
    out = tmp_path / "verdicts.json"
    proc = _cli(str(tmp_path), "--json", str(out))
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(out.read_text())
    assert doc["summary"]["overall"]["n"] == 1
    # It never overwrites a file.
    proc = _cli(str(tmp_path / "episode_0000.json"), "--json", str(out))
    assert proc.returncode == 2 and "exists" in proc.stderr


def test_cli_bad_inputs_exit_2(tmp_path):
    assert _cli(str(tmp_path / "missing.json")).returncode == 2
    (tmp_path / "bad.json").write_text('{"schema": "other"}')
    proc = _cli(str(tmp_path / "bad.json"))
    assert proc.returncode == 2 and "schema" in proc.stderr
    empty = tmp_path / "empty"
    empty.mkdir()
    assert _cli(str(empty)).returncode == 2


@pytest.mark.parametrize("family", ["head_on", "crossing_give_way", "overtaken"])
def test_the_vo_planner_is_compliant_in_single_encounters(family):
    # Seeds apart from those the planner's figures were measured on (0-19).
    policy = load_policy("vo", None)
    results = run_episodes(scenario_case(family, list(range(500, 508))), policy)
    verdicts = [v for r in results for v in r.encounters]
    assert not any(r.metrics["collision"] for r in results)
    assert len(verdicts) >= 8
    compliant = sum(v["compliant"] for v in verdicts)
    assert compliant >= len(verdicts) - 1, colregs.summarize(verdicts)["top_failures"]


def test_the_colreg_deployment_shield_is_hivo_with_the_manoeuvre_setting():
    from searoom.evaluation import policy_label
    from searoom.policies import SHIELD_MODES, shield_kwargs

    assert "colreg" in SHIELD_MODES
    goal = load_policy("goal", "colreg")
    assert goal.env_kwargs["shield"] == "hivo"
    assert goal.env_kwargs["shield_config"] == {"colreg_manoeuvre": {}}
    assert policy_label("goal", goal) == "goal@colreg"
    assert policy_label("vo", load_policy("vo")) == "vo@colreg"
    assert shield_kwargs("hivo") == {"shield": "hivo"}
    with pytest.raises(InvalidArgumentError, match="shield 'colregs'"):
        load_policy("goal", "colregs")


def test_any_ship_can_be_judged_by_its_id():
    # Own ship (id 0) holds north; the target (id 1) comes from own ship's port side heading
    # east, so it is the give-way ship: judged as ship 1 it gives way (or not) to own ship.
    own = sail((0.0, 0.0), 0.0, 3.0)
    gives_way = sail((-300.0, 300.0), 90.0, 3.0, [(10, 60)])
    holds_on = sail((-300.0, 300.0), 90.0, 3.0)
    (as_own,) = colregs.audit_log(make_log(own, gives_way))
    assert as_own["type"] == "crossing_stand_on" and as_own["ship_id"] == 1
    (v,) = colregs.audit_log(make_log(own, gives_way), ship_id=1)
    assert v["type"] == "crossing_give_way" and v["ship_id"] == 0 and v["compliant"], v
    bad = colregs.audit_log(make_log(own, holds_on), ship_id=1)[0]
    assert bad["type"] == "crossing_give_way" and not bad["compliant"]
    assert {"early", "substantial"} <= set(failed(bad)), failed(bad)
    # The same through the arrays (by index) and a live recorder's state ids.
    log = make_log(own, gives_way)
    rows = {k: np.array([s[k] for s in log["ships"]]) for k in ("x", "y", "heading", "speed")}
    args = (np.arange(N, dtype=float), rows["x"], rows["y"], rows["heading"], rows["speed"])
    (w,) = colregs.audit_tracks(*args, [4.0, 4.0], [2.2, 2.2], ship=1)
    assert w["type"] == "crossing_give_way" and w["ship_id"] == 0
    for bad_ship, match in ((2, "out of range"), (-1, "out of range"), (1.0, "int index")):
        with pytest.raises(InvalidArgumentError, match=f"ship: .*{match}"):
            colregs.audit_tracks(*args, [4.0, 4.0], [2.2, 2.2], ship=bad_ship)
    with pytest.raises(InvalidArgumentError, match=r"ship_id: no ship 7 .*ids: 0, 1"):
        colregs.audit_log(log, ship_id=7)


def test_cli_judges_the_ship_it_is_given(tmp_path):
    path = tmp_path / "ep.json"
    write_episode_log(make_log(sail((0.0, 0.0), 0.0, 3.0), sail((-300.0, 300.0), 90.0, 3.0)), path)
    run = [sys.executable, "-m", "searoom", "colregs", str(path)]
    own = subprocess.run(run, capture_output=True, text=True, check=True).stdout
    assert "crossing_stand_on" in own
    ship = subprocess.run([*run, "--ship", "1"], capture_output=True, text=True, check=True)
    assert "crossing_give_way" in ship.stdout and "0/1" in ship.stdout, ship.stdout
    bad = subprocess.run([*run, "--ship", "9"], capture_output=True, text=True)
    assert bad.returncode != 0 and "ship_id: no ship 9" in bad.stderr, bad.stderr


def _encounter_score(verdict):
    binding = [r for r in verdict["rules"] if r["verdict"] != "not_applicable"]
    failed = [r for r in binding if r["verdict"] == "fail"]
    return 1.0 if not failed else -len(failed) / len(binding)


@pytest.mark.parametrize(("scenario", "shield"), [("multi_ship", "off"), ("harbour", "hivo")])
def test_encounter_reward_term_is_the_audit_of_the_episode(scenario, shield):
    """The `encounter` term over an episode sums to the audit's verdicts of that episode, and
    its weight scales it (0 turns it off)."""
    import gymnasium as gym

    totals = []
    for weights in (None, {"encounter": 2.5}, {"encounter": 0.0}):
        env = gym.make(
            f"searoom/{'MultiShip' if scenario == 'multi_ship' else 'Harbour'}-v0",
            shield=shield,
            reward_weights=weights,
        )
        rec = colregs.TrackRecorder()
        _, _ = env.reset(seed=11)
        rec.start(env.unwrapped.state())
        raw = weighted = 0.0
        rng = np.random.default_rng(3)
        while True:
            _, _, term, trunc, info = env.step(rng.uniform(-1, 1, size=2))
            rec.add(env.unwrapped.state())
            raw += info["reward_terms_raw"]["encounter"]
            weighted += info["reward_terms"]["encounter"]
            if term or trunc:
                break
        verdicts = rec.verdicts()
        expected = sum(_encounter_score(v) for v in verdicts)
        totals.append((raw, weighted, expected, len(verdicts)))
    (raw, weighted, expected, n), (raw2, weighted2, _, _), (raw0, weighted0, _, _) = totals
    assert n >= 1
    assert raw == pytest.approx(expected, abs=1e-9)
    assert weighted == pytest.approx(10.0 * expected, abs=1e-9)
    assert (raw2, weighted2) == pytest.approx((expected, 2.5 * expected), abs=1e-9)
    assert (raw0, weighted0) == (0.0, 0.0)


def test_audit_config_reaches_the_encounter_term_and_is_checked():
    import gymnasium as gym

    with pytest.raises(InvalidArgumentError, match=r"audit\.pass_lengths"):
        gym.make("searoom/HeadOn-v0", audit_config={"pass_lengths": -1.0}).reset(seed=0)
    with pytest.raises(InvalidArgumentError, match="bogus"):
        gym.make("searoom/HeadOn-v0", audit_config={"bogus": 1.0}).reset(seed=0)
