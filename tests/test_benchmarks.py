"""The benchmark scripts of benchmarks/ run as `python benchmarks/bench_*.py` (tiny runs: the
figures are not checked, only that each script runs and prints its table)."""

import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"


@pytest.mark.parametrize(
    ("script", "args", "header"),
    [
        ("bench_env.py", ["--steps", "50", "--ids", "searoom/HeadOn-v0"], "| id | shield off"),
        (
            "bench_render.py",
            ["--frames", "3", "--size", "64", "48", "--ids", "searoom/HeadOn-v0"],
            "| id | view | inset",
        ),
        (
            "bench_encounter_term.py",
            "--sizes 2 --ships 2 --slices 2 --seconds 0.05".split(),
            "| ships | shield | N | term on",
        ),
        (
            "bench_vector.py",
            "--sizes 2 --ships 0 --shields off --impls rust gym --seconds 0.05".split(),
            "| ships | shield | N | rust | gym |",
        ),
        (
            "bench_multiagent.py",
            "--worlds 2 --agents 2 --seconds 0.05".split(),
            "| family | worlds x agents | shield | native | supersuit |",
        ),
    ],
)
def test_a_benchmark_script_runs(script, args, header):
    done = subprocess.run(
        [sys.executable, str(BENCHMARKS / script), *args],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert header in done.stdout, done.stdout
