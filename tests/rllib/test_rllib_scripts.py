"""Smoke tests of training/train_rllib.py (two PPO iterations) and training/tune_shield.py (a
two-trial sweep), each a subprocess joining the tests' Ray instance through RAY_ADDRESS as it
would join a cluster, and of benchmarks/bench_rllib.py; their refusals of bad input, which
come before Ray starts (run in this process where they need RLlib, which takes long to
import)."""

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

pytest.importorskip("ray.rllib")

from searoom.exceptions import InvalidArgumentError

ROOT = Path(__file__).resolve().parents[2]
TRAIN = ROOT / "training" / "train_rllib.py"
TUNE = ROOT / "training" / "tune_shield.py"
BENCH = ROOT / "benchmarks" / "bench_rllib.py"
TINY = [
    "--set",
    "env_runners.num_envs_per_env_runner=2",
    "--set",
    "env_runners.rollout_fragment_length=32",
    "--set",
    "training.train_batch_size_per_learner=64",
    "--set",
    "training.minibatch_size=32",
    "--set",
    "training.num_epochs=1",
    "--set",
    "rl_module.model_config={fcnet_hiddens: [16]}",
]


def script_module(path):
    """A script of training/ or benchmarks/ imported as a module (its main() callable)."""
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run(script, *args, env=None, timeout=600):
    base = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    return subprocess.run(
        [sys.executable, str(script), *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
        env={**base, **(env or {})},
    )


def test_train_rllib_trains_checkpoints_and_logs(tmp_path, ray_address):
    out = tmp_path / "run"
    # Sampling in the trial itself (remote env runners: test_rllib_env), to save a process.
    done = run(
        TRAIN, "--iterations", 2, "--seed", 3, "--out", out, *TINY, "--eval-episodes", 2,
        "--set", "env_runners.num_env_runners=0", env={"RAY_ADDRESS": ray_address},
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-4000:]
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["env"] == "searoom:searoom/MultiShip-v0" and config["seed"] == 3
    assert config["iterations"] == 2 and config["training"]["num_epochs"] == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["iterations"] == 2 and summary["env_steps_sampled"] == 128
    checkpoint = Path(summary["checkpoint"])
    assert checkpoint.is_dir() and checkpoint.is_relative_to(out / "ppo")
    trial = Path(summary["trial_dir"])
    assert list(trial.glob("events.out.tfevents.*")), sorted(p.name for p in trial.iterdir())
    lines = (trial / "result.json").read_text().splitlines()
    assert [json.loads(line)["training_iteration"] for line in lines] == [1, 2]
    # The final module evaluated by searoom.evaluation on unseen seeds, in the training env.
    evaluation = json.loads((out / "evaluation.json").read_text())
    assert [e["seed"] for e in evaluation["episodes"]] == [1_000_003, 1_000_004]
    assert evaluation["rows"][0]["family"] == "multi_ship"
    assert "| `rllib-ppo-s3` | multi_ship | 2 |" in (out / "evaluation.md").read_text()

    # The run folder is never reused: the same command again is refused, nothing touched.
    before = sorted(p.relative_to(out) for p in out.rglob("*"))
    again = run(TRAIN, "--iterations", 1, "--out", out, *TINY)
    assert again.returncode == 2 and "not empty" in again.stderr, again.stderr
    assert sorted(p.relative_to(out) for p in out.rglob("*")) == before


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--env", "CartPole-v1"], "--env 'CartPole-v1'"),
        (["--set", "training"], "expected SECTION.KEY=VALUE"),
        (["--set", "nonsense.lr=1"], "'nonsense' is not one of"),
        (["--set", "training.no_such_argument=1"], "no_such_argument"),
        (["--set", "env_runners.gym_env_vectorize_mode=sync"], "set by searoom"),
        (["--iterations", "0"], "iterations=0"),
        (["--seed", "-1"], "--seed -1"),
        (["--set", "env_runners.num_env_runners=5"], "needs 6 CPUs"),
        (["--set", "training.lr=[1"], "not a YAML value"),
        (["--eval-episodes", "-1"], "--eval-episodes -1"),
        (["--config", "no-such-file.yml"], "No such file"),
    ],
)
def test_train_rllib_refuses_bad_input(tmp_path, args, message, monkeypatch, capsys):
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    train_rllib = script_module(TRAIN)
    out = tmp_path / "run"
    with pytest.raises((InvalidArgumentError, OSError, SystemExit)) as e:
        train_rllib.main(["--out", str(out), "--num-cpus", "2", *args])
    if e.type is SystemExit:  # argparse's errors, printed
        assert e.value.code == 2
        assert message in capsys.readouterr().err
    else:
        assert message in str(e.value)
    assert not out.exists()


# Multi-agent: one world of 4 agents, 256 env steps per iteration (ma_circle episodes of an
# untrained policy last 200 steps, so one finishes in the first).
MA_TINY = [
    "--set", "env_runners.num_env_runners=0",
    "--set", "env_runners.num_envs_per_env_runner=1",
    "--set", "env_runners.rollout_fragment_length=256",
    "--set", "training.train_batch_size_per_learner=256",
    "--set", "training.minibatch_size=128",
    "--set", "training.num_epochs=1",
    "--set", "rl_module.model_config={fcnet_hiddens: [16]}",
]  # fmt: skip


def test_train_rllib_multiagent_trains_one_policy_per_group(tmp_path, ray_address):
    out = tmp_path / "ma"
    done = run(
        TRAIN, "--multiagent", "--iterations", 1, "--seed", 2, "--out", out, *MA_TINY,
        "--set", "policies=groups", env={"RAY_ADDRESS": ray_address},
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-4000:]
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["env"] == "searoom_multiagent" and config["scenario"] == "ma_circle"
    assert config["n_agents"] == 4 and config["policies"] == "groups"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["policies"] == ["even", "odd"] and summary["env_steps_sampled"] == 256
    returns = summary["policy_episode_return_mean"]
    assert sorted(returns) == ["even", "odd"] and all(r is not None for r in returns.values())
    assert summary["episode_return_mean"] is not None
    checkpoint = Path(summary["checkpoint"])
    modules = checkpoint / "learner_group" / "learner" / "rl_module"
    assert sorted(p.name for p in modules.iterdir() if p.is_dir()) == ["even", "odd"]
    trial = Path(summary["trial_dir"])
    assert list(trial.glob("events.out.tfevents.*")), sorted(p.name for p in trial.iterdir())
    assert not (out / "evaluation.json").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--env", "searoom/HeadOn-v0"], "not with --multiagent"),
        (["--eval-episodes", "5"], "no evaluation of multi-agent runs"),
        (["--set", "policies=teams"], "policies='teams'"),
        (["--set", "groups={a: [0, 1]}", "--set", "policies=groups"], "agents [2, 3] are in no"),
        (["--set", "groups={a: [0, 1, 2, 9]}", "--set", "policies=groups"], "agent index 9"),
        (["--set", "n_agents=3", "--set", "scenario=ma_head_on"], "n_agents"),
        (["--set", "env_config.shield=maybe"], "maybe"),
        (["--set", "colour=red"], "'colour' is not one of"),
    ],
)
def test_train_rllib_multiagent_refuses_bad_input(tmp_path, args, message, monkeypatch, capsys):
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    train_rllib = script_module(TRAIN)
    out = tmp_path / "run"
    with pytest.raises((InvalidArgumentError, SystemExit)) as e:
        train_rllib.main(["--multiagent", "--out", str(out), "--num-cpus", "2", *args])
    if e.type is SystemExit:
        assert e.value.code == 2
        assert message in capsys.readouterr().err
    else:
        assert message in str(e.value)
    assert not out.exists()


def test_train_rllib_keeps_a_users_folder(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep")
    done = run(TRAIN, "--out", out, "--iterations", 1)
    assert done.returncode == 2 and "not empty" in done.stderr
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


SWEEP = {
    "policy": "goal",
    "shield": "hivo",
    "families": ["head_on", "crossing_give_way"],
    "episodes": 3,
    "seed": 5,
    "space": {
        "inflation": ["d_safe"],
        "shield_horizon": [120],
        "colreg": ["constraints", "manoeuvre"],
    },
    "weights": {"goal": 1.0, "collision": -10.0, "compliance": 1.0},
}


def test_tune_shield_runs_a_two_trial_sweep(tmp_path, ray_address):
    cfg = tmp_path / "sweep.yml"
    cfg.write_text(yaml.safe_dump(SWEEP))
    out = tmp_path / "sweep"
    done = run(TUNE, "--config", cfg, "--out", out, env={"RAY_ADDRESS": ray_address})
    assert done.returncode == 0, done.stderr[-4000:]
    lines = (out / "results.csv").read_text().splitlines()
    assert lines[0].startswith("inflation,shield_horizon,colreg,score,goal,collision,compliance")
    rows = [dict(zip(lines[0].split(","), line.split(","), strict=True)) for line in lines[1:]]
    assert sorted(r["colreg"] for r in rows) == ["constraints", "manoeuvre"]
    assert [float(r["score"]) for r in rows] == sorted(
        (float(r["score"]) for r in rows), reverse=True
    )
    assert "best: inflation=d_safe" in done.stdout
    assert len(list((out / "tune").glob("trial_*/result.json"))) == 2

    # A trial's figures are searoom.evaluation's for that shield, run here directly.
    tune_shield = script_module(TUNE)
    for r in rows:
        config = {**SWEEP, **{k: SWEEP["space"][k][0] for k in SWEEP["space"]}}
        config["colreg"] = r["colreg"]
        want = tune_shield.evaluate_shield(config)
        assert float(r["score"]) == pytest.approx(want["score"])
        assert float(r["collision"]) == want["collision"] and float(r["goal"]) == want["goal"]
        assert int(r["encounters"]) == want["encounters"]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"policy": "vo"}, "policy 'vo'"),
        ({"policy": "no-such-model.zip"}, "no such model file"),
        ({"shield": "off"}, "shield 'off'"),
        ({"families": ["atlantis"]}, "atlantis"),
        ({"episodes": 0}, "episodes=0"),
        ({"space": {"inflation": ["d_safe"]}}, "space must give"),
        ({"space": {**SWEEP["space"], "colreg": ["sometimes"]}}, "'sometimes'"),
        ({"space": {**SWEEP["space"], "shield_horizon": [-5]}}, "positive number"),
        ({"weights": {"speed": 1.0}}, "weights"),
        ({"extra": 1}, "unknown keys ['extra']"),
    ],
)
def test_tune_shield_refuses_bad_input(tmp_path, change, message):
    cfg = tmp_path / "sweep.yml"
    cfg.write_text(yaml.safe_dump({**SWEEP, **change}))
    out = tmp_path / "sweep"
    done = run(TUNE, "--config", cfg, "--out", out, timeout=300)
    assert done.returncode == 2, (done.returncode, done.stderr[-2000:])
    assert message in done.stderr, done.stderr[-2000:]
    assert not out.exists()


def test_tune_shield_refuses_a_file_that_is_not_yaml(tmp_path):
    cfg = tmp_path / "sweep.yml"
    cfg.write_text("policy: [goal\n")
    done = run(TUNE, "--config", cfg, "--out", tmp_path / "sweep", timeout=300)
    assert done.returncode == 2 and "not valid YAML" in done.stderr, done.stderr[-2000:]
    assert not (tmp_path / "sweep").exists()


def test_bench_rllib_runs(capsys):
    bench = script_module(BENCH)
    assert bench.main(["--num-envs", "2", "--steps", "16", "--repeats", "2"]) == 0
    out = capsys.readouterr().out
    assert "| vector_entry_point |" in out and "| sync |" in out, out
    assert "vector_entry_point / sync:" in out
