"""Output folders (searoom.outputs): a non-empty folder is refused unless overwriting, and
overwriting removes only searoom's own unchanged outputs, never a user's file."""

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from searoom.exceptions import InvalidArgumentError
from searoom.outputs import MANIFEST, OutputFolder


def run(path, names, overwrite=False):
    """One command's outputs: each name written with its own name as content."""
    out = OutputFolder(path, overwrite=overwrite)
    for name in names:
        out.write_text(name, f"searoom {name}\n")
    return out


def test_new_and_empty_folders_are_used(tmp_path):
    run(tmp_path / "new" / "deeper", ["a.json"])
    assert (tmp_path / "new" / "deeper" / "a.json").read_text() == "searoom a.json\n"
    (tmp_path / "empty").mkdir()
    run(tmp_path / "empty", ["a.json", "sub/b.json"])
    assert (tmp_path / "empty" / "sub" / "b.json").is_file()


def test_non_empty_folder_is_refused_without_overwrite(tmp_path):
    (tmp_path / "mine.txt").write_text("user")
    with pytest.raises(InvalidArgumentError, match=r"not empty.*--overwrite"):
        OutputFolder(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.txt"]


def test_overwrite_removes_only_searoom_outputs(tmp_path):
    run(tmp_path, ["episode_0000.json", "episode_0001.json", "summary.md", "sub/x.json"])
    (tmp_path / "notes.txt").write_text("user")
    (tmp_path / ".searoom-write-test").write_text("user")  # the name the old probe deleted
    run(tmp_path, ["episode_0000.json"], overwrite=True)
    names = sorted(p.name for p in tmp_path.iterdir())
    # No stale episode_0001.json or sub/ of the earlier run beside the new output.
    assert names == sorted([".searoom-write-test", MANIFEST, "episode_0000.json", "notes.txt"])
    assert (tmp_path / "notes.txt").read_text() == "user"
    assert (tmp_path / ".searoom-write-test").read_text() == "user"


def test_a_changed_output_is_kept_and_blocks_its_name(tmp_path):
    run(tmp_path, ["summary.md", "episode_0000.json"])
    (tmp_path / "summary.md").write_text("my edits")
    out = OutputFolder(tmp_path, overwrite=True)
    assert out.kept == ["summary.md"] and not (tmp_path / "episode_0000.json").exists()
    with pytest.raises(InvalidArgumentError, match=r"summary\.md is in the way.*changed"):
        out.refuse_existing(["summary.md"])
    with pytest.raises(InvalidArgumentError, match=r"summary\.md exists"):
        out.write_text("summary.md", "new")
    assert (tmp_path / "summary.md").read_text() == "my edits"


def test_a_forged_manifest_cannot_reach_outside(tmp_path):
    outside = tmp_path / "precious.txt"
    outside.write_text("user")
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / "link").symlink_to(tmp_path)
    (folder / "inner.txt").write_text("user")
    forged = [{"format": "searoom.outputs/1", "command": "searoom"}] + [
        {"kind": "file", "name": n} for n in ("../precious.txt", "/etc/passwd", "link/precious.txt")
    ]
    # Listed without a hash (or with a wrong one): nothing proves it is searoom's.
    forged += [{"kind": "file", "name": "inner.txt", "size": 4, "sha256": "0" * 64}]
    (folder / MANIFEST).write_text("".join(json.dumps(r) + "\n" for r in forged))
    OutputFolder(folder, overwrite=True)
    assert outside.read_text() == "user" and (folder / "inner.txt").read_text() == "user"


def test_empty_path_and_a_file_are_refused(tmp_path):
    for bad in ("", "  "):
        with pytest.raises(InvalidArgumentError, match="--out is empty"):
            OutputFolder(bad)
    (tmp_path / "f").write_text("user")
    with pytest.raises(InvalidArgumentError, match="not a folder"):
        OutputFolder(tmp_path / "f")
    assert (tmp_path / "f").read_text() == "user"


OUTPUT_NAMES = ["summary.md", "episode_0000.json", "episode_0001.json", "sub/a.json", "x.png"]
USER_NAMES = [*OUTPUT_NAMES, "notes.txt", MANIFEST, "sub", ".searoom-write-test"]


@settings(max_examples=200)
@given(
    st.lists(
        st.one_of(
            st.tuples(
                st.just("run"),
                st.lists(st.sampled_from(OUTPUT_NAMES), min_size=1, unique=True),
                st.booleans(),
            ),
            st.tuples(st.just("user"), st.sampled_from(USER_NAMES), st.just(False)),
            st.tuples(st.just("edit"), st.sampled_from(OUTPUT_NAMES), st.just(False)),
        ),
        max_size=8,
    )
)
def test_no_sequence_of_runs_loses_a_user_file(tmp_path_factory, steps):
    """Whatever the user put in the folder or changed, and whatever searoom wrote before, a
    run (overwriting or not) is refused with InvalidArgumentError or leaves every user file
    exactly as it was; a run that succeeds leaves its outputs and no stale earlier ones."""
    folder = tmp_path_factory.mktemp("out")
    user: dict = {}  # relative name -> content the user wrote (or edited)
    for kind, arg, overwrite in steps:
        if kind == "run":
            try:
                run(folder, arg, overwrite=overwrite)
            except InvalidArgumentError:
                pass
            else:
                ours = {n for n in OUTPUT_NAMES if n not in user}
                for name in ours:
                    assert (folder / name).is_file() == (name in arg), (name, steps)
        else:
            path = folder / arg
            if kind == "user" and (path.exists() or not path.parent.is_dir()):
                continue
            if kind == "edit" and not path.is_file():
                continue
            path.write_text(f"user {arg}")
            user[arg] = f"user {arg}"
        for name, content in user.items():
            assert (folder / name).read_text() == content, (name, steps)


def test_overwrite_replaces_only_the_same_commands_outputs(tmp_path):
    """`searoom rollout --out RUN --overwrite` must not delete a training run's model."""
    train = OutputFolder(tmp_path, command="training/train.py")
    train.write_text("model.zip", "weights")
    with pytest.raises(InvalidArgumentError, match=r"holds the outputs of 'training/train\.py'"):
        OutputFolder(tmp_path, overwrite=True, command="searoom rollout")
    assert (tmp_path / "model.zip").read_text() == "weights"
    OutputFolder(tmp_path, overwrite=True, command="training/train.py")
    assert not (tmp_path / "model.zip").exists()
