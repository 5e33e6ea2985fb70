"""Batched rollouts, the evaluation suite, metrics with 95% confidence intervals, and outputs.

Four modules, each using only those before it: `statistics` (the metric names, Wilson and
normal-approximation intervals), `suite` (cases, families, the suite definition), `rollout`
(running episodes and whole evaluations), `report` (summary rows, the table, metrics.csv /
metrics.json, figures). Every name is re-exported here.

Episodes run in batches through ``gymnasium.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point")``: the policy acts on the whole observation batch and
metrics accumulate with numpy over the batch axis. Episode ``i`` of a batch is seeded with
``seeds[i]`` and runs until its first end; sub-environments that finished early keep
stepping (their results are masked) until the batch is done.

Metrics per episode:

- rates (each a 0/1 per episode; Wilson score interval): ``collision``, ``near_miss``,
  ``goal`` (reached), ``out_of_bounds``, ``timeout`` (truncated), ``rule14`` ... ``rule17``
  (per-step flags: at least one step that the step-level monitor flagged; these are not
  compliance verdicts and stay out of the table);
- means (normal-approximation interval ``mean +- 1.96 s / sqrt(n)``, ``s`` the sample
  standard deviation; chosen because it is simple, deterministic and close to the bootstrap
  for the 20+ episodes of a suite row; None for ``n < 2``):
  ``min_distance`` (smallest surface gap to a ship: centre distance minus both collision
  radii, over episodes with traffic), ``min_dcpa`` (smallest DCPA to an approaching ship,
  over episodes where one approached), ``path_ratio`` (path length over the straight line
  from start to the goal circle, goal-reaching episodes only; the path is the executed
  velocity over ground times dt summed over the steps), ``time_ratio`` (episode time over
  the straight line's time at own ship's top speed, goal-reaching episodes only),
  ``intervened`` and ``infeasible`` (each episode's fraction of steps where the shield
  moved the command / found no safe velocity), ``return``.

COLREG compliance is judged per encounter (`searoom.colregs`): every episode is audited,
``EpisodeResult.encounters`` holds its verdicts, and each summary row has ``colregs``: the
share of compliant encounters overall and per type (Wilson intervals over encounters, not
episodes) and the most common failed checks.
"""

from searoom import colregs  # noqa: F401 - reached as searoom.evaluation.colregs too
from searoom.evaluation.report import (
    OUTPUT_NAMES,
    OUTPUT_PATTERNS,
    check_writable,
    markdown_table,
    summarize,
    write_outputs,
)
from searoom.evaluation.rollout import (
    MAX_BATCH,
    RECORD_BATCH,
    EpisodeResult,
    check_case,
    evaluate,
    load_policies,
    parse_policy_spec,
    policy_label,
    run_episodes,
    video_available,
)
from searoom.evaluation.statistics import MEAN_METRICS, RATE_METRICS, Z95, mean_ci, wilson_interval
from searoom.evaluation.suite import (
    FAMILY_OF_ID,
    IMAZU_CASES,
    SEED_END,
    SUITES,
    Case,
    scenario_case,
    suite,
)

__all__ = [
    "FAMILY_OF_ID",
    "IMAZU_CASES",
    "MAX_BATCH",
    "MEAN_METRICS",
    "OUTPUT_NAMES",
    "OUTPUT_PATTERNS",
    "RATE_METRICS",
    "RECORD_BATCH",
    "SEED_END",
    "SUITES",
    "Z95",
    "Case",
    "EpisodeResult",
    "check_case",
    "check_writable",
    "evaluate",
    "load_policies",
    "markdown_table",
    "mean_ci",
    "parse_policy_spec",
    "policy_label",
    "run_episodes",
    "scenario_case",
    "suite",
    "summarize",
    "video_available",
    "wilson_interval",
    "write_outputs",
]
