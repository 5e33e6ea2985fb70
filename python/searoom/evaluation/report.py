"""The report of an evaluation: one row per (policy, family) with intervals, the Markdown
table, metrics.csv / metrics.json, episode logs and figures."""

from __future__ import annotations

import csv
import json
import math
import os
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from searoom import colregs
from searoom.episode_log import write_episode_log
from searoom.evaluation.rollout import EpisodeResult
from searoom.evaluation.statistics import MEAN_METRICS, RATE_METRICS, mean_ci, wilson_interval
from searoom.exceptions import InvalidArgumentError
from searoom.outputs import OutputFolder

__all__ = [
    "OUTPUT_NAMES",
    "OUTPUT_PATTERNS",
    "check_writable",
    "markdown_table",
    "summarize",
    "write_outputs",
]

# What `write_outputs` writes, so a command can refuse a folder where one of them is a
# user's file before any work.
OUTPUT_NAMES = ("metrics.md", "metrics.csv", "metrics.json", "episodes")
OUTPUT_PATTERNS = ("fig_*.png", "traj_*.png")


def summarize(results: Iterable[EpisodeResult]) -> list[dict[str, Any]]:
    """One row per (policy, family), in first-seen order: each metric as
    ``{"value", "lo", "hi", "n"}``; rates as fractions."""
    groups: dict[tuple[str, str], list[EpisodeResult]] = {}
    for r in results:
        groups.setdefault((r.policy, r.family), []).append(r)
    rows = []
    for (policy, family), eps in groups.items():
        row: dict[str, Any] = {"policy": policy, "family": family, "episodes": len(eps)}
        for key in RATE_METRICS:
            k = sum(bool(e.metrics[key]) for e in eps)
            lo, hi = wilson_interval(k, len(eps))
            row[key] = {"value": k / len(eps), "lo": lo, "hi": hi, "n": len(eps)}
        for key in MEAN_METRICS:
            vals = [e.metrics[key] for e in eps if e.metrics[key] is not None]
            value, lo, hi = mean_ci(vals)  # type: ignore[arg-type]
            if key in ("intervened", "infeasible") and lo is not None:
                lo, hi = max(lo, 0.0), min(hi, 1.0)  # fractions: the interval stays in [0, 1]
            row[key] = {"value": value, "lo": lo, "hi": hi, "n": len(vals)}
        row["colregs"] = colregs.summarize(v for e in eps for v in e.encounters)
        rows.append(row)
    return rows


_TABLE = (
    ("goal", "goal %", 100),
    ("collision", "collision %", 100),
    ("near_miss", "near miss %", 100),
    ("min_distance", "min dist (m)", 1),
    ("min_dcpa", "min DCPA (m)", 1),
    ("path_ratio", "path ratio", 1),
    ("time_ratio", "time ratio", 1),
    ("intervened", "intervened %", 100),
    ("infeasible", "infeasible %", 100),
)


def _cell(m: Mapping[str, Any], scale: float) -> str:
    if m["value"] is None:
        return "n/a"
    digits = 0 if scale == 100 or abs(m["value"]) >= 100 else 2
    v = f"{m['value'] * scale:.{digits}f}"
    if m["lo"] is None:
        return v
    return f"{v} [{m['lo'] * scale:.{digits}f}, {m['hi'] * scale:.{digits}f}]"


def markdown_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The comparison table: value [95% CI] per metric."""
    header = ["policy", "family", "n", *(h for _, h, _ in _TABLE), "COLREG-compliant encounters %"]
    lines = ["| " + " | ".join(header) + " |", "|---|---|" + "---:|" * (len(header) - 2)]
    for row in rows:
        cells = [f"`{row['policy']}`", row["family"], str(row["episodes"])]
        cells += [_cell(row[key], scale) for key, _, scale in _TABLE]
        enc = row["colregs"]["overall"]
        cells.append(f"{_cell(enc, 100)} of {enc['n']}" if enc["n"] else "no encounters")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def check_writable(out: str | os.PathLike[str]) -> Path:
    """Creates `out` and proves it writable, or raises InvalidArgumentError saying why. The
    probe is a new file of a unique name, so only a file made here is removed."""
    path = Path(out)
    if not os.fspath(out).strip():
        raise InvalidArgumentError("output folder: an empty path; name a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".searoom-probe-", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise InvalidArgumentError(
            f"output folder {path}: cannot write there ({e.strerror or e})"
        ) from None
    return path


def write_outputs(
    out: str | os.PathLike[str] | OutputFolder,
    results: Sequence[EpisodeResult],
    rows: Sequence[Mapping[str, Any]],
    *,
    figures: bool = True,
    meta: Mapping[str, Any] | None = None,
) -> dict[str, Path]:
    """metrics.md, metrics.csv (long format), metrics.json (rows and per-episode metrics),
    episode logs of the results that have one (episodes/), and with `figures` the bar charts
    and trajectory plots. Returns the paths written, by kind.

    `out` is an `OutputFolder` or a folder path, taken as `OutputFolder(out,
    overwrite=True)`: earlier evaluation outputs there are replaced, no other file is."""
    if isinstance(out, OutputFolder):
        folder = out
    else:
        folder = OutputFolder(out, overwrite=True, command="searoom evaluate")
    folder.refuse_existing(OUTPUT_NAMES, OUTPUT_PATTERNS)
    paths: dict[str, Path] = {}
    paths["markdown"] = folder.write_text("metrics.md", markdown_table(rows) + "\n")
    with folder.create("metrics.csv") as paths["csv"], open(paths["csv"], "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["policy", "family", "metric", "value", "lo", "hi", "n"])
        for row in rows:
            for key in (*RATE_METRICS, *MEAN_METRICS):
                m = row[key]
                w.writerow(
                    [row["policy"], row["family"], key, m["value"], m["lo"], m["hi"], m["n"]]
                )
            for kind in ("overall", *colregs.ENCOUNTER_TYPES):
                m = row["colregs"][kind]
                w.writerow(
                    [
                        row["policy"],
                        row["family"],
                        f"colregs_{kind}",
                        m["value"],
                        m["lo"],
                        m["hi"],
                        m["n"],
                    ]
                )
    episodes = [
        {
            "policy": r.policy,
            "family": r.family,
            "seed": r.seed,
            "scenario": r.scenario,
            **r.metrics,
            "encounters": r.encounters,
        }
        for r in results
    ]
    doc = {"meta": dict(meta or {}), "rows": list(rows), "episodes": episodes}
    paths["json"] = folder.write_text(
        "metrics.json", json.dumps(doc, indent=1, allow_nan=False) + "\n"
    )
    logged = [r for r in results if r.log is not None]
    if logged:
        paths["episodes"] = folder.folder("episodes")
        for k, r in enumerate(logged):
            with folder.create(f"episodes/episode_{k:04d}.json") as path:
                write_episode_log(r.log, path)  # type: ignore[arg-type]
    if figures:
        paths.update(_figures(folder, rows, logged))
    return paths


_FIGURE_METRICS = (
    ("goal", "goal rate"),
    ("collision", "collision rate"),
    ("near_miss", "near-miss rate"),
    ("min_distance", "minimum distance (m)"),
    ("intervened", "shield intervention rate"),
)


def _figures(
    out: OutputFolder, rows: Sequence[Mapping[str, Any]], logged: Sequence[EpisodeResult]
) -> dict[str, Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from searoom.plot import plot_episode_log

    paths = {}
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    families = list(dict.fromkeys(r["family"] for r in rows))
    by = {(r["policy"], r["family"]): r for r in rows}
    width = 0.8 / max(len(policies), 1)
    for key, title in _FIGURE_METRICS:
        fig, ax = plt.subplots(figsize=(max(6, 1.6 * len(families)), 3.6))
        for j, pol in enumerate(policies):
            xs, ys, err = [], [], [[], []]
            for i, fam in enumerate(families):
                m = by.get((pol, fam), {}).get(key)
                if m is None or m["value"] is None:
                    continue
                xs.append(i + (j - (len(policies) - 1) / 2) * width)
                ys.append(m["value"])
                lo = m["lo"] if m["lo"] is not None else m["value"]
                hi = m["hi"] if m["hi"] is not None else m["value"]
                err[0].append(max(m["value"] - lo, 0.0))  # Wilson bounds round past p
                err[1].append(max(hi - m["value"], 0.0))
            ax.bar(xs, ys, width, yerr=err, capsize=3, label=pol)
        ax.set_xticks(range(len(families)), families, rotation=20, ha="right")
        ax.set_ylabel(title)
        ax.set_title(f"{title}, 95% CI")
        ax.legend(fontsize=7)
        fig.tight_layout()
        with out.create(f"fig_{key}.png") as paths[f"figure_{key}"]:
            fig.savefig(paths[f"figure_{key}"], dpi=110)
        plt.close(fig)
    for fam in families:
        logs = [r for r in logged if r.family == fam]
        if not logs:
            continue
        cols = min(len(logs), 3)
        rows_ = math.ceil(len(logs) / cols)
        fig, axes = plt.subplots(rows_, cols, figsize=(5 * cols, 4.6 * rows_), squeeze=False)
        for ax in axes.flat[len(logs) :]:
            ax.set_visible(False)
        for ax, r in zip(axes.flat, logs, strict=False):
            plot_episode_log(r.log, ax=ax)  # type: ignore[arg-type]
            o = r.log["outcome"]  # type: ignore[index]
            end = "collision" if o["collision"] else "goal" if o["goal_reached"] else "no goal"
            ax.set_title(f"{r.policy}, seed {r.seed}: {end}", fontsize=8)
        fig.suptitle(fam)
        fig.tight_layout()
        name = "".join(c if (c.isascii() and c.isalnum()) or c in "-_" else "_" for c in fam)
        with out.create(f"traj_{name}.png") as paths[f"trajectories_{fam}"]:
            fig.savefig(paths[f"trajectories_{fam}"], dpi=110)
        plt.close(fig)
    return paths
