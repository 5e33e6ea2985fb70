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
    def vo_rollout(out, episodes):
        args = ["--policy", "vo", "--episodes", str(episodes), "--seed", "7", "--out", str(out)]
        return run("rollout", "--scenario", "head_on", *args)

    out = tmp_path / "vo"
    proc = vo_rollout(out, 2)
    assert "| `vo@colreg` | head_on | 2 |" in proc.stdout
    logs = [read_episode_log(out / f"episode_{k:04d}.json") for k in range(2)]
    assert [g["seed"] for g in logs] == [7, 8]
    assert all(g["scenario"] == "head_on" and g["shield"] == "hivo" for g in logs)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seeds"] == [7, 8]
    assert [e["steps"] for e in summary["episodes"]] == [g["outcome"]["steps"] for g in logs]
    # Same seed, same episode, bit for bit.
    again = tmp_path / "again"
    vo_rollout(again, 1)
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
        (["--episodes", "0"], "argument --episodes: 0: must be in 1..100000"),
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


def test_evaluate_names_the_scenario_file_that_does_not_load(tmp_path):
    import searoom

    folder = tmp_path / "situations"
    folder.mkdir()
    good = searoom._native.generate_scenario("head_on", 3)
    (folder / "a_good.json").write_text(json.dumps(good))
    start = good["own_ship"]["ship"]["position"]
    bad = dict(good, own_ship={**good["own_ship"], "goal": start})
    (folder / "b_bad.json").write_text(json.dumps(bad))
    args = ["evaluate", "--policy", "goal@off", "--scenarios", str(folder), "--families", ""]
    proc = run(*args, "--no-imazu", "--out", str(tmp_path / "o"), check=False)
    assert proc.returncode == 2, proc.stderr
    assert "b_bad.json" in proc.stderr and "goal" in proc.stderr
    (folder / "b_bad.json").unlink()
    run(*args, "--no-imazu", "--no-figures", "--out", str(tmp_path / "o2"))
    doc = json.loads((tmp_path / "o2" / "metrics.json").read_text())
    assert [e["scenario"] for e in doc["episodes"]] == [str(folder / "a_good.json")]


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


# Bad input (issue 20): in-process, through main() -----------------------------------------


def cli(*args):
    """(exit code, stderr) of `searoom ARGS` in this process; argparse errors exit 2."""
    import contextlib
    import io

    from searoom.cli import main

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in args])
        except SystemExit as e:
            code = e.code
    return code, err.getvalue()


def rollout(out, *extra):
    return cli("rollout", "--scenario", "head_on", "--policy", "random", "--out", out, *extra)


def test_rollout_refuses_a_non_empty_folder_and_overwrites_only_its_own(tmp_path):
    out = tmp_path / "o"
    assert rollout(out, "--episodes", "3")[0] == 0
    (out / ".searoom-write-test").write_text("mine")  # the old writability probe deleted it
    (out / "notes.txt").write_text("mine")
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    code, err = rollout(out, "--episodes", "1")
    assert code == 2 and "not empty" in err and "--overwrite" in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert rollout(out, "--episodes", "1", "--overwrite")[0] == 0
    names = sorted(p.name for p in out.iterdir())
    # The earlier run's episodes 1 and 2 are gone, the user's files are kept.
    kept = [".searoom-write-test", "notes.txt"]
    assert names == sorted(
        [*kept, ".searoom-manifest.jsonl", "episode_0000.json", "summary.json", "summary.md"]
    )
    assert (out / "notes.txt").read_text() == "mine"
    assert (out / ".searoom-write-test").read_text() == "mine"
    assert json.loads((out / "summary.json").read_text())["seeds"] == [0]


def test_overwrite_never_replaces_a_users_file(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / "summary.md").write_text("my summary")
    code, err = rollout(out, "--overwrite")
    assert code == 2 and "summary.md is in the way" in err and "not written by searoom" in err
    assert (out / "summary.md").read_text() == "my summary"
    assert not (out / "episode_0000.json").exists()


def test_empty_out_is_rejected(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for command in ("rollout", "evaluate"):
        extra = ["--scenario", "head_on"] if command == "rollout" else ["--suite", "tiny"]
        code, err = cli(command, *extra, "--policy", "random", "--out", "")
        assert code == 2 and "argument --out: empty" in err
    assert list(tmp_path.iterdir()) == []


def test_evaluate_refuses_a_non_empty_folder(tmp_path):
    (tmp_path / "metrics.md").write_text("mine")
    args = ["evaluate", "--policy", "goal", "--suite", "tiny", "--episodes", "1"]
    args += ["--no-figures", "--no-progress", "--out", tmp_path]
    code, err = cli(*args)
    assert code == 2 and "not empty" in err
    code, err = cli(*args, "--overwrite")
    assert code == 2 and "metrics.md is in the way" in err
    assert (tmp_path / "metrics.md").read_text() == "mine"
    (tmp_path / "metrics.md").unlink()
    (tmp_path / "notes.txt").write_text("mine")
    assert cli(*args, "--overwrite")[0] == 0
    assert cli(*args, "--overwrite")[0] == 0  # again over its own outputs
    assert (tmp_path / "notes.txt").read_text() == "mine"
    assert len(list((tmp_path / "episodes").iterdir())) == 2


def test_largest_seed_runs_and_seeds_beyond_u64_are_refused(tmp_path):
    top = str(2**64 - 1)
    code, err = rollout(tmp_path / "a", "--seed", top)
    assert code == 0, err
    log = json.loads((tmp_path / "a" / "episode_0000.json").read_text())
    assert log["seed"] == 2**64 - 1
    code, err = rollout(tmp_path / "b", "--seed", top, "--episodes", "2")
    assert code == 2 and "--seed" in err and "--episodes" in err and "2**64" in err
    code, err = rollout(tmp_path / "c", "--seed", str(2**64))
    assert code == 2 and "argument --seed" in err
    assert not (tmp_path / "b").exists() and not (tmp_path / "c").exists()


@pytest.mark.parametrize(
    ("flag", "value"),
    [
        ("--episodes", str(10**9)),
        ("--episodes", str(10**6)),
        ("--episodes", "-1"),
        ("--episodes", "1.5"),
        ("--seed", "-1"),
        ("--fps", "0"),
        ("--fps", "nan"),
        ("--fps", "inf"),
        ("--fps", "-3"),
    ],
)
def test_numbers_are_checked_up_front_naming_the_flag(tmp_path, flag, value):
    code, err = rollout(tmp_path / "o", "--video", flag, value)
    assert code == 2 and f"argument {flag}:" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()  # nothing ran, nothing written


def test_rollout_streams_its_logs_in_batches(tmp_path, monkeypatch):
    """Logs are written as each batch ends; a run never holds more than a batch of them."""
    from searoom.evaluation import rollout as ev  # where run_episodes reads them

    monkeypatch.setattr(ev, "RECORD_BATCH", 2)
    held = []
    real = ev._run_batch

    def spy(case, policy, **kw):
        held.append(len(case.seeds))
        return real(case, policy, **kw)

    monkeypatch.setattr(ev, "_run_batch", spy)
    assert rollout(tmp_path, "--episodes", "5")[0] == 0
    assert held == [2, 2, 1]
    assert sorted(p.name for p in tmp_path.glob("episode_*.json")) == [
        f"episode_{k:04d}.json" for k in range(5)
    ]


def test_a_batch_of_any_size_runs_the_same_episodes(tmp_path, monkeypatch):
    from searoom.evaluation import rollout as ev  # where run_episodes reads RECORD_BATCH

    assert rollout(tmp_path / "one", "--episodes", "3", "--seed", "5")[0] == 0
    monkeypatch.setattr(ev, "RECORD_BATCH", 1)
    assert rollout(tmp_path / "three", "--episodes", "3", "--seed", "5")[0] == 0
    for k in range(3):
        name = f"episode_{k:04d}.json"
        assert (tmp_path / "one" / name).read_bytes() == (tmp_path / "three" / name).read_bytes()


def test_evaluate_rejects_duplicate_policies_and_empty_families(tmp_path):
    base = ["evaluate", "--suite", "tiny", "--no-progress", "--out", tmp_path / "o"]
    for policies in (["random", "random"], ["random", "random@hivo"], ["vo", "vo@colreg"]):
        code, err = cli(*base, *[x for p in policies for x in ("--policy", p)])
        assert code == 2 and "given once" in err, policies
    for families in (",", " , ", "head_on,", "head_on,,crossing_give_way"):
        code, err = cli(*base, "--policy", "random", "--families", families)
        assert code == 2 and "--families" in err, families
    code, err = cli(*base, "--policy", "random", "--families", "head_on,head_on")
    assert code == 2 and "--families 'head_on,head_on': ['head_on'] named twice" in err
    code, err = cli(*base, "--policy", "random", "--episodes", "100000", "--policy", "goal")
    assert code == 2 and "at most 100000" in err
    assert not (tmp_path / "o").exists()


def test_scenario_folder_entries_and_labels(tmp_path):
    import os

    import searoom

    folder = tmp_path / "head_on"  # the row label of its episodes: a family's row too
    folder.mkdir()
    scenario = json.dumps(searoom.env.generate_scenario("head_on", 1))
    (folder / "a.json").write_text(scenario)
    base = ["evaluate", "--policy", "goal", "--suite", "tiny", "--no-progress", "--no-figures"]
    code, err = cli(*base, "--scenarios", folder, "--out", tmp_path / "o")
    assert code == 2 and "also a row" in err
    other = tmp_path / "mine"
    other.mkdir()
    (other / "a.json").write_text(scenario)
    os.mkfifo(other / "b.json")  # would block a reader: refused by its kind, not opened
    (other / "c.json").mkdir()
    code, err = cli(*base, "--scenarios", other, "--out", tmp_path / "o")
    assert code == 2 and "b.json is not a file" in err
    assert not (tmp_path / "o").exists()


def test_a_scenario_that_is_not_a_regular_file(tmp_path):
    import os

    os.mkfifo(tmp_path / "s.json")
    code, err = rollout(tmp_path / "o", "--scenario", tmp_path / "s.json")
    assert code == 2 and "not a regular file" in err
