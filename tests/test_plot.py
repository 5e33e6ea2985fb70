"""searoom.plot.plot_episode_log: a hand-made log and one collected from an environment draw the
expected artists; malformed logs are rejected."""

import json

import numpy as np
import pytest

from searoom import InvalidArgumentError, SearoomEnv, _native

matplotlib = pytest.importorskip(
    "matplotlib", reason="the train extra: pip install 'searoom[train]'"
)
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from searoom.plot import ENCOUNTER_COLOURS, plot_episode_log  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def hand_log():
    t = [0.0, 1.0, 2.0, 3.0, 4.0]
    return {
        "schema": "searoom.episode/1",
        "dt": 1.0,
        "env_id": None,
        "scenario": "head_on",
        "seed": 7,
        "policy": "random",
        "shield": "hivo",
        "ships": [
            {
                "id": 0,
                "role": "ego",
                "length": 4.0,
                "beam": 1.6,
                "t": t,
                "x": [0.0, 0.0, 1.0, 3.0, 6.0],
                "y": [0.0, 3.0, 6.0, 9.0, 12.0],
                "heading": [1.57] * 5,
                "speed": [3.0] * 5,
            },
            {
                "id": 4,
                "role": "traffic",
                "length": 4.0,
                "beam": 1.6,
                "t": t,
                "x": [0.0, 0.0, 0.0, 0.0, None],
                "y": [30.0, 26.0, 22.0, 18.0, None],
                "heading": [-1.57] * 5,
                "speed": [4.0] * 5,
            },
        ],
        "obstacles": {"discs": [[20.0, 10.0, 3.0]], "polygons": [[[-20, 0], [-15, 0], [-15, 8]]]},
        "goal": {"x": 10.0, "y": 40.0, "radius": 5.0},
        "steps": {"t": t[1:], "reward": [0.1] * 4},
        "cpa": [{"ship_id": 4, "t": 3.0, "distance": 9.49, "ego": [3.0, 9.0], "ship": [0.0, 18.0]}],
        "encounters": [{"ship_id": 4, "role": "head_on", "t_start": 1.0, "t_end": 3.0}],
        "outcome": {
            "terminated": False,
            "truncated": True,
            "collision": False,
            "goal_reached": False,
            "out_of_bounds": False,
            "steps": 4,
            "return": 0.4,
            "min_distance": 9.49,
            "min_dcpa": 5.0,
        },
    }


def artists(ax):
    found = {}
    for a in [*ax.lines, *ax.patches, *ax.texts]:
        if a.get_gid():
            found[a.get_gid()] = a
    return found


def test_hand_made_log_draws_every_part(tmp_path):
    log = hand_log()
    fig, ax = plot_episode_log(log)
    assert fig is ax.figure
    a = artists(ax)
    for gid in (
        "track-0",
        "track-4",
        "start-0",
        "end-0",
        "start-4",
        "end-4",
        "cpa-4",
        "cpa-label-4",
        "goal",
        "disc-0",
        "polygon-0",
        "encounter-4-head_on",
    ):
        assert gid in a, gid
    np.testing.assert_array_equal(a["track-0"].get_xdata(), log["ships"][0]["x"])
    # The target's last sample is null: its end marker is its last known position.
    assert (a["end-4"].get_xdata()[0], a["end-4"].get_ydata()[0]) == (0.0, 18.0)
    assert (a["start-0"].get_xdata()[0], a["start-0"].get_ydata()[0]) == (0.0, 0.0)
    # The head-on phase (t in [1, 3]) is coloured along own ship's track only.
    phase = a["encounter-4-head_on"]
    assert phase.get_color() == ENCOUNTER_COLOURS["head_on"]
    xs = np.asarray(phase.get_xdata(), float)
    np.testing.assert_array_equal(np.isfinite(xs), [False, True, True, True, False])
    # The CPA: both positions and the distance.
    cpa = a["cpa-4"]
    assert list(cpa.get_xdata()) == [3.0, 0.0] and list(cpa.get_ydata()) == [9.0, 18.0]
    assert a["cpa-label-4"].get_text() == "CPA 9 m"
    assert "head on" in [t.get_text() for t in ax.get_legend().get_texts()]
    assert "head_on" in ax.get_title() and "seed 7" in ax.get_title()
    # A path works too, and an existing Axes is drawn on.
    path = tmp_path / "episode_0000.json"
    path.write_text(json.dumps(log))
    fig2, ax2 = plt.subplots()
    assert plot_episode_log(path, ax=ax2) == (fig2, ax2)
    assert set(artists(ax2)) == set(a)
    fig2.savefig(tmp_path / "episode.png")
    assert (tmp_path / "episode.png").stat().st_size > 0


def test_log_collected_from_an_environment():
    env = SearoomEnv("crossing_give_way", shield="hivo")
    env.reset(seed=5)
    names = _native.encounter_names()
    states = [env.state()]
    done = False
    while not done and len(states) < 300:
        _, _, terminated, truncated, _ = env.step(np.zeros(2, np.float32))
        states.append(env.state())
        done = terminated or truncated
    ids = states[0]["ids"]
    t = [s["time"] for s in states]
    ships = [
        {
            "id": int(sid),
            "role": "ego" if k == 0 else "traffic",
            "length": float(states[0]["lengths"][k]),
            "beam": float(states[0]["beams"][k]),
            "t": t,
            "x": [float(s["x"][k]) for s in states],
            "y": [float(s["y"][k]) for s in states],
            "heading": [float(s["headings"][k]) for s in states],
            "speed": [float(s["speeds"][k]) for s in states],
        }
        for k, sid in enumerate(ids)
    ]
    cpa, encounters = [], []
    for k in range(1, len(ids)):
        d = [np.hypot(s["x"][k] - s["x"][0], s["y"][k] - s["y"][0]) for s in states]
        i = int(np.argmin(d))
        cpa.append(
            {
                "ship_id": int(ids[k]),
                "t": t[i],
                "distance": float(d[i]),
                "ego": [ships[0]["x"][i], ships[0]["y"][i]],
                "ship": [ships[k]["x"][i], ships[k]["y"][i]],
            }
        )
        codes = [int(s["encounters"][k]) for s in states]
        start = None
        for i, c in enumerate([*codes, 0]):
            if start is not None and (c != codes[start]):
                encounters.append(
                    {
                        "ship_id": int(ids[k]),
                        "role": names[codes[start]],
                        "t_start": t[start],
                        "t_end": t[i - 1],
                    }
                )
                start = None
            if start is None and c != 0 and i < len(codes):
                start = i
    log = {
        "schema": "searoom.episode/1",
        "scenario": "crossing_give_way",
        "seed": 5,
        "ships": ships,
        "obstacles": {"discs": [], "polygons": []},
        "goal": None,
        "cpa": cpa,
        "encounters": encounters,
    }
    assert encounters, "the crossing family engages own ship as give-way"
    _, ax = plot_episode_log(log)
    a = artists(ax)
    for e in encounters:
        assert f"encounter-{e['ship_id']}-{e['role']}" in a
    for c in cpa:
        label = a[f"cpa-label-{c['ship_id']}"].get_text()
        assert label == f"CPA {c['distance']:.0f} m"
    assert len([g for g in a if g.startswith("track-")]) == len(ids)


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda log: log.update(schema="searoom.episode/2"), "schema"),
        (lambda log: log.pop("ships"), "ships"),
        (lambda log: log.update(ships=[]), "empty"),
        (lambda log: log["ships"][1]["x"].pop(), "lengths"),
        (lambda log: log["ships"][0].update(y="north"), r"ships\[0\].y"),
        (lambda log: log["encounters"][0].update(role="crossing"), "crossing"),
        (lambda log: log["cpa"][0].update(ego=[1.0]), r"cpa\[0\].ego"),
        (lambda log: log["obstacles"]["discs"].append([1.0, 2.0]), r"discs\[1\]"),
        (lambda log: log["goal"].pop("radius"), "goal.radius"),
    ],
)
def test_malformed_logs_are_rejected(edit, match):
    log = hand_log()
    edit(log)
    with pytest.raises(InvalidArgumentError, match=match):
        plot_episode_log(log)


def test_not_a_log():
    with pytest.raises(InvalidArgumentError, match="dict or a path"):
        plot_episode_log(3)
