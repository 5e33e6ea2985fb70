"""The generated parts of `SearoomEnv`'s docstring (what `help(SearoomEnv)` shows): the tables
of the observation features, the reward terms and the discrete manoeuvres, built from the native
module so they always name what the build computes, and the scenario family names."""

from __future__ import annotations

from searoom import _native

__all__ = ["doc_tables", "fill_env_doc"]

# Definitions of the reward terms (the Rust reward module has the full formulas).
_TERM_DEFINITIONS = {
    "progress": "(goal distance before - after) / (speed_max dt): about +1 per step at full "
    "speed straight at the goal",
    "goal": "+1 on the step the goal is reached",
    "collision": "-1 on a step with any collision",
    "near_miss": "-max((d_safe - d) / d_safe) over the step's near misses (eq. 4's d_safe), "
    "in [-1, 0]",
    "out_of_bounds": "-1 on the step own ship leaves the bounds",
    "give_way_starboard": "head-on or crossing give-way role before CPA: the step's share of "
    "a clear (30 deg) starboard alteration, times an earliness factor clamp(tcpa / "
    "(0.5 t_max), 0, 1); up to +1 per manoeuvre",
    "give_way_port": "same roles: -(port heading change beyond 0.5 deg) / 30 deg",
    "crossing_ahead": "-1 per crossing give-way target whose bow own ship crosses this step "
    "(Rule 15)",
    "stand_on": "crossing stand-on or overtaken role before Rule 17 applies: 1 - min(dev, 2), "
    "dev = heading change / 10 deg + speed change / (0.1 speed_max), in [-1, 1]",
    "shield": "-correction / speed_max: how far the shield moved the command",
    "smoothness": "-norm(commanded_t - commanded_(t-1)) / speed_max (velocities over ground)",
}


def _table(rows: list[tuple[str, ...]], header: tuple[str, ...], first_index: bool) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for i, row in enumerate(rows):
        cells = (str(i), *(f"`{row[0]}`", *row[1:])) if first_index else row
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def doc_tables() -> dict[str, str]:
    """The Markdown tables of the docstring, by placeholder name."""
    own, slot = _native.feature_table()
    weights = _native.default_reward_weights()
    rewards = [
        (f"`{n}`", _TERM_DEFINITIONS[n], f"{weights[n]:g}") for n in _native.reward_term_names()
    ]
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
