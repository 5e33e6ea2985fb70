"""Fuzzing the command line's arguments (issue 20): whatever the values of the flags, a
command exits 0 or 2 with a one-line message, never a traceback, and never changes a file in
its output folder that it did not write."""

import contextlib
import io
import os

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from searoom.cli import MAX_EPISODES, main
from searoom.outputs import OutputFolder


def _parses_as_many_episodes(text):
    """Whether `text` would be a valid --episodes above 2 (too slow to run in a fuzz test)."""
    try:
        return 2 < int(text, 10) <= MAX_EPISODES
    except ValueError:
        return False


EDGE_TEXTS = [
    *("", " ", "0", "-1", "-0", "nan", "NaN", "inf", "-inf", "1e3", "0x10", "1_0", "10**9"),
    *(str(2**63), str(2**64 - 1), str(2**64), str(10**6), "9" * 40, "1.5", "\x00"),
    "\u0661",  # an Arabic-Indic digit one, which int() reads as 1
]
hostile = st.one_of(st.sampled_from(EDGE_TEXTS), st.text(max_size=8))
episodes = st.one_of(st.sampled_from(["1", "2"]), hostile).filter(
    lambda t: not _parses_as_many_episodes(t)
)
seed = st.one_of(st.integers(0, 2**64 - 1).map(str), hostile)
flag_values = {
    "--episodes": episodes,
    "--seed": seed,
    "--fps": st.one_of(st.floats(0.5, 60).map(str), hostile),
    "--shield": st.one_of(st.sampled_from(["off", "vo", "hivo"]), hostile),
    "--policy": st.sampled_from(["random", "goal", "vo", "random@off", "x.zip", "", "@"]),
}
evaluate_values = {
    "--episodes": episodes,
    "--seed": seed,
    "--families": st.one_of(
        st.sampled_from(["head_on", "head_on,crossing_give_way", ",", "head_on,head_on", "x"]),
        hostile,
    ),
    "--policy": st.sampled_from(["random", "goal", "random@off", "x.zip", "", "@", "vo@x"]),
}
# Where --out points, relative to the test's own working folder.
OUT = st.one_of(
    st.sampled_from(["new", "empty", "used"]), st.sampled_from(["", " ", "users", "a_file"])
)


def _prepare(root):
    (root / "empty").mkdir()
    (root / "users").mkdir()
    (root / "users" / "summary.md").write_text("user")
    (root / "users" / "notes.txt").write_text("user")
    (root / "a_file").write_text("user")
    snapshot_users = {p: p.read_bytes() for p in root.rglob("*") if p.is_file()}
    # A folder of an earlier searoom run: --overwrite may replace these, and only these.
    OutputFolder(root / "used").write_text("summary.md", "searoom")
    return snapshot_users


def _run(argv):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as e:
            code = e.code
    return code, err.getvalue()


@settings(max_examples=80, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.sampled_from(["rollout", "evaluate"]),
    st.data(),
    OUT,
    st.booleans(),
    st.booleans(),
)
def test_any_arguments_exit_0_or_2_and_keep_user_files(
    tmp_path_factory, command, data, out, overwrite, video
):
    root = tmp_path_factory.mktemp("cli")
    snapshot = _prepare(root)
    values = flag_values if command == "rollout" else evaluate_values
    argv = [command, "--out", out]
    if command == "rollout":
        argv += ["--scenario", "head_on"]
        if video:
            argv += ["--video"]
    else:
        argv += ["--suite", "tiny", "--no-figures", "--no-progress", "--no-imazu"]
    for flag, strategy in values.items():
        if flag == "--policy" or data.draw(st.booleans(), label=f"set {flag}"):
            argv += [flag, data.draw(strategy, label=flag)]
    if overwrite:
        argv.append("--overwrite")
    cwd = os.getcwd()
    os.chdir(root)
    try:
        code, err = _run(argv)
    finally:
        os.chdir(cwd)
    event(f"exit {code}")
    assert code in (0, 2), (argv, code, err)
    assert "Traceback" not in err, (argv, err)
    if code == 2:
        lines = [line for line in err.splitlines() if line.startswith("searoom")]
        assert len(lines) == 1 and ": error: " in lines[0], (argv, err)
    # No file that was there before changed, wherever --out pointed.
    for path, content in snapshot.items():
        assert path.read_bytes() == content, (argv, path)
    # An empty --out never means the working folder.
    assert {p.name for p in root.iterdir()} <= {"empty", "users", "a_file", "new", "used"}
