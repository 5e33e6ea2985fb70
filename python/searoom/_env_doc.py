"""The generated parts of `SearoomEnv`'s docstring (what `help(SearoomEnv)` shows): the tables
of the observation features, the reward terms and the discrete manoeuvres, built from the native
module so they always name what the build computes, and the scenario family names."""

from __future__ import annotations

from searoom import _native

__all__ = ["doc_tables", "fill_env_doc"]


def _table(rows: list[tuple[str, ...]], header: tuple[str, ...], first_index: bool) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for i, row in enumerate(rows):
        cells = (str(i), *(f"`{row[0]}`", *row[1:])) if first_index else row
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def doc_tables() -> dict[str, str]:
    """The Markdown tables of the docstring, by placeholder name."""
    own, slot = _native.feature_table()
    rewards = [(f"`{n}`", text, f"{w:g}") for n, text, w in _native.reward_term_table()]
    actions = [(str(i), f"`{n}`") for i, n in enumerate(_native.discrete_action_names())]
    return {
        "own_table": _table(own, ("#", "name", "value", "scale"), True),
        "slot_table": _table(slot, ("#", "name", "value", "scale"), True),
        "reward_table": _table(rewards, ("term", "definition", "default weight"), False),
        "discrete_table": _table(actions, ("action", "manoeuvre"), False),
    }


def fill_env_doc(doc: str, *, render_fps: int) -> str:
    """`doc` (SearoomEnv's docstring) with its placeholders filled: the tables of `doc_tables`
    (indented as the docstring), the number of discrete actions, the family names and the
    render frame rate."""
    return doc.format(
        render_fps=render_fps,
        n_discrete=len(_native.discrete_action_names()),
        families=", ".join(f"`{f}`" for f in _native.family_names()),
        **{k: v.replace("\n", "\n    ") for k, v in doc_tables().items()},
    )
