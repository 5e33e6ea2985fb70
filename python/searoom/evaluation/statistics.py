"""The statistics of an evaluation: the metric names (rates and means, listed in the
`searoom.evaluation` docstring) and their 95% intervals, Wilson score intervals for rates and
normal-approximation intervals for means."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from searoom.episode_log import RULES

__all__ = ["MEAN_METRICS", "RATE_METRICS", "Z95", "mean_ci", "wilson_interval"]

Z95 = 1.959963984540054
RATE_METRICS = ("goal", "collision", "near_miss", "out_of_bounds", "timeout", *RULES)
MEAN_METRICS = (
    "min_distance",
    "min_dcpa",
    "path_ratio",
    "time_ratio",
    "intervened",
    "infeasible",
    "return",
)


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion k / n (n > 0)."""
    p = k / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def mean_ci(
    values: Sequence[float], z: float = Z95
) -> tuple[float | None, float | None, float | None]:
    """(mean, lo, hi) with the normal-approximation interval; Nones when empty, no interval
    for a single value."""
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return None, None, None
    m = float(v.mean())
    if v.size < 2:
        return m, None, None
    half = z * float(v.std(ddof=1)) / math.sqrt(v.size)
    return m, m - half, m + half
