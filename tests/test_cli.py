"""The searoom command line end to end, in subprocesses: rollouts, evaluation, bad arguments."""

import json
import subprocess
import sys

import pytest
from searoom.episode_log import read_episode_log
from searoom.evaluation import video_available


def run(*args, check=True):
    proc = subprocess.run(
        [sys.executable, "-m", "searoom", *args], capture_output=True, text=True, timeout=300
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}")
    return proc


def test_help_documents_both_commands():
    top = run("--help").stdout
    assert "rollout" in top and "evaluate" in top
    rollout = run("rollout", "--help").stdout
    for option in (
        "--scenario",
        "--policy",
        "--shield",
        "--episodes",
        "--seed",
        "--out",
        "--video",
    ):
        assert option in rollout
    assert "searoom.episode/1" in rollout
    evaluate = run("evaluate", "--help").stdout
    for option in ("--policy", "--suite", "--scenarios", "--out", "Wilson"):
        assert option in evaluate


def test_rollout_writes_logs_and_summary(tmp_path):
    out = tmp_path / "vo"
    proc = run(
        "rollout",
        "--scenario",
        "head_on",
        "--policy",
        "vo",
        "--episodes",
        "2",
        "--seed",
        "7",
        "--out",
        str(out),
    )
    assert "| `vo@hivo` | head_on | 2 |" in proc.stdout
    logs = [read_episode_log(out / f"episode_{k:04d}.json") for k in range(2)]
    assert [g["seed"] for g in logs] == [7, 8]
    assert all(g["scenario"] == "head_on" and g["shield"] == "hivo" for g in logs)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seeds"] == [7, 8]
    assert [e["steps"] for e in summary["episodes"]] == [g["outcome"]["steps"] for g in logs]
    # Same seed, same episode, bit for bit.
    again = tmp_path / "again"
    run(
        "rollout",
        "--scenario",
        "head_on",
        "--policy",
        "vo",
        "--episodes",
        "1",
        "--seed",
        "7",
        "--out",
        str(again),
    )
    assert (again / "episode_0000.json").read_bytes() == (out / "episode_0000.json").read_bytes()


def test_rollout_from_a_scenario_file_unshielded(tmp_path):
    import searoom

    path = tmp_path / "crossing.json"
    path.write_text(json.dumps(searoom.env.generate_scenario("crossing_give_way", 4)))
    run(
        "rollout",
        "--scenario",
        str(path),
        "--policy",
        "random",
        "--shield",
        "off",
        "--out",
        str(tmp_path / "out"),
    )
    log = read_episode_log(tmp_path / "out" / "episode_0000.json")
    assert log["scenario"] == str(path) and log["shield"] == "off"
    assert not any(log["steps"]["intervened"])


def test_evaluate_tiny_suite(tmp_path):
    proc = run(
        "evaluate",
        "--policy",
        "random@off",
        "--policy",
        "goal@hivo",
        "--suite",
        "tiny",
        "--episodes",
        "2",
        "--out",
        str(tmp_path),
        "--no-figures",
        "--no-progress",
    )
    assert "| `goal@hivo` | crossing_stand_on | 2 |" in proc.stdout
    doc = json.loads((tmp_path / "metrics.json").read_text())
    assert len(doc["rows"]) == 4 and len(doc["episodes"]) == 8
    assert (tmp_path / "metrics.csv").is_file() and (tmp_path / "metrics.md").is_file()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--policy", "nothing/here.zip"], "no such model file"),
        (["--scenario", "head_of"], "not a family"),
        (["--scenario", "missing.json"], "no such file"),
        (["--shield", "off", "--policy", "vo"], "needs a shield mode"),
        (["--episodes", "0"], "at least 1"),
    ],
)
def test_rollout_bad_arguments(tmp_path, args, message):
    base = {"--scenario": "head_on", "--policy": "random", "--out": str(tmp_path / "o")}
    for k, v in zip(args[::2], args[1::2], strict=True):
        base[k] = v
    proc = run("rollout", *[x for kv in base.items() for x in kv], check=False)
    assert proc.returncode == 2
    assert message in proc.stderr and "Traceback" not in proc.stderr


def test_bad_model_file_and_unwritable_output(tmp_path):
    fake = tmp_path / "model.zip"
    fake.write_text("not a zip")
    proc = run(
        "rollout",
        "--scenario",
        "head_on",
        "--policy",
        str(fake),
        "--out",
        str(tmp_path / "o"),
        check=False,
    )
    assert proc.returncode == 2 and "not a stable-baselines3 model file" in proc.stderr
    blocker = tmp_path / "file"
    blocker.write_text("")
    for command in ("rollout", "evaluate"):
        extra = ["--scenario", "head_on"] if command == "rollout" else ["--suite", "tiny"]
        proc = run(
            command, *extra, "--policy", "random", "--out", str(blocker / "sub"), check=False
        )
        assert proc.returncode == 2
        assert "output folder" in proc.stderr and "cannot write" in proc.stderr


def test_evaluate_unknown_scenario_folder(tmp_path):
    proc = run(
        "evaluate",
        "--policy",
        "random",
        "--suite",
        "tiny",
        "--scenarios",
        str(tmp_path / "none"),
        "--out",
        str(tmp_path / "o"),
        check=False,
    )
    assert proc.returncode == 2 and "no such directory" in proc.stderr


@pytest.mark.skipif(not video_available(), reason="this build does not render")
def test_rollout_video(tmp_path):
    run(
        "rollout",
        "--scenario",
        "head_on",
        "--policy",
        "goal",
        "--episodes",
        "1",
        "--out",
        str(tmp_path),
        "--video",
        "--fps",
        "20",
    )
    video = tmp_path / "episode_0000.mp4"
    assert video.stat().st_size > 1000
    imageio = pytest.importorskip("imageio.v3")
    frames = imageio.imread(video)
    log = read_episode_log(tmp_path / "episode_0000.json")
    assert len(frames) == log["outcome"]["steps"] + 1
