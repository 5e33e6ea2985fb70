"""The evaluation suite: its cases (an environment id, its arguments, the seeds) by family,
scenario file or scenario folder."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from searoom._registration import ENV_IDS
from searoom.env import FAMILIES
from searoom.exceptions import InvalidArgumentError

__all__ = ["FAMILY_OF_ID", "IMAZU_CASES", "SEED_END", "SUITES", "Case", "scenario_case", "suite"]

FAMILY_OF_ID = {family: env_id for env_id, family in ENV_IDS.items()}
IMAZU_CASES = 22
SUITES = ("default", "small", "tiny")
SEED_END = 2**64  # episode seeds are u64


@dataclass
class Case:
    """Episodes run as one batch: an environment id, its arguments and the seeds."""

    family: str  # the row label of the tables
    env_id: str
    env_kwargs: dict[str, Any]
    seeds: Sequence[int]  # a list or a range (a long run needs no list of its seeds)
    scenario: str | None  # recorded in the episode logs


def _seeds(seeds: Sequence[int]) -> Sequence[int]:
    return seeds if isinstance(seeds, range) else list(seeds)


def scenario_case(scenario: str, seeds: Sequence[int], label: str | None = None) -> Case:
    """A case for a family name (also ``_rough`` variants) or a scenario/situation file."""
    if scenario in FAMILY_OF_ID:
        return Case(label or scenario, FAMILY_OF_ID[scenario], {}, _seeds(seeds), scenario)
    if scenario.removesuffix("_rough") in FAMILIES:
        # Families without an id of their own (overtaken, the _rough variants).
        env_id = FAMILY_OF_ID.get(scenario.removesuffix("_rough"), "searoom/Mixed-v0")
        return Case(label or scenario, env_id, {"scenario": scenario}, _seeds(seeds), scenario)
    if os.path.exists(scenario) and not os.path.isfile(scenario):
        # A FIFO or device would block the reader: refused by its kind, unopened.
        raise InvalidArgumentError(f"scenario {scenario!r}: not a regular file")
    if os.path.isfile(scenario):
        name = label or Path(scenario).stem
        return Case(name, "searoom/Mixed-v0", {"scenario": scenario}, _seeds(seeds), scenario)
    raise InvalidArgumentError(
        f"scenario {scenario!r}: not a family ({', '.join(FAMILIES)}, each also with _rough) "
        "and no such file"
    )


def suite(
    name: str = "default",
    *,
    episodes: int | None = None,
    seed: int = 0,
    families: Sequence[str] | None = None,
    imazu: bool | None = None,
    scenario_dir: str | os.PathLike[str] | None = None,
) -> list[Case]:
    """The fixed evaluation suite.

    - ``default``: every family except ``imazu`` with `episodes` (default 50) seeds
      ``seed, seed + 1, ...``, plus the 22 Imazu cases (one episode each);
    - ``small``: head_on, crossing_give_way, overtaken, multi_ship, 20 seeds, no Imazu;
    - ``tiny``: head_on and crossing_stand_on, 3 seeds, no Imazu.

    `families` replaces the family list, `imazu` switches the Imazu cases, and every
    ``*.json`` / ``*.toml`` file of `scenario_dir` (scenarios or trafficgen situations) adds
    one episode with `seed` under the row label of the folder's name.
    """
    presets = {
        "default": ([f for f in FAMILIES if f != "imazu"], 50, True),
        "small": (["head_on", "crossing_give_way", "overtaken", "multi_ship"], 20, False),
        "tiny": (["head_on", "crossing_stand_on"], 3, False),
    }
    if name not in presets:
        raise InvalidArgumentError(f"suite {name!r}: expected one of {SUITES}")
    fams, n, with_imazu = presets[name]
    if families is not None:
        fams = list(families)
        if not fams and scenario_dir is None:
            raise InvalidArgumentError(
                "families: an empty list and no scenario_dir; name at least one family"
            )
        twice = sorted({f for f in fams if fams.count(f) > 1})
        if twice:
            # One row would merge the repeated family's episodes: duplicated data.
            raise InvalidArgumentError(f"families: {twice} named more than once")
    n = n if episodes is None else episodes
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise InvalidArgumentError(f"episodes={n!r}: must be an int of at least 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= SEED_END - n:
        raise InvalidArgumentError(
            f"seed={seed!r}: must be an int with seed + episodes - 1 < 2**64 (episodes={n})"
        )
    with_imazu = with_imazu if imazu is None else imazu
    seeds = range(seed, seed + n)
    cases = [scenario_case(f, seeds) for f in fams]
    if with_imazu:
        cases += [
            Case(
                "imazu",
                "searoom/Imazu-v0",
                {"family_params": {"imazu_case": k}},
                [seed],
                f"imazu case {k}",
            )
            for k in range(1, IMAZU_CASES + 1)
        ]
    if scenario_dir is not None:
        folder = Path(scenario_dir)
        if not folder.is_dir():
            raise InvalidArgumentError(f"scenario folder {folder}: no such directory")
        files = sorted(p for p in folder.iterdir() if p.suffix in (".json", ".toml"))
        if not files:
            raise InvalidArgumentError(f"scenario folder {folder}: no .json or .toml files")
        for p in files:
            if not p.is_file():
                raise InvalidArgumentError(f"scenario folder {folder}: {p.name} is not a file")
        label = folder.name or folder.resolve().name  # "." is labelled by its name too
        if label in {c.family for c in cases}:
            raise InvalidArgumentError(
                f"scenario folder {folder}: its row label (the folder's name) is also a row of "
                "the suite, whose row would merge both; rename the folder"
            )
        cases += [scenario_case(str(p), [seed], label=label) for p in files]
    return cases
