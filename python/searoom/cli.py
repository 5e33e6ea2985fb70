"""The ``searoom`` command line (also ``python -m searoom``): headless rollouts and evaluation.

Examples::

    searoom rollout --scenario head_on --policy vo --episodes 5 --seed 0 --out out/vo
    searoom rollout --scenario my_situation.json --policy runs/ppo/model.zip --shield off \\
        --episodes 3 --out out/ppo-off
    searoom evaluate --policy random@off --policy vo --policy runs/ppo/model.zip@hivo \\
        --suite small --out out/eval
    searoom colregs out/vo
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from collections.abc import Callable, Sequence

from searoom.exceptions import InvalidArgumentError, SearoomError
from searoom.outputs import MANIFEST, OutputFolder
from searoom.policies import SHIELD_MODES

__all__ = ["main"]

SHIELDS = SHIELD_MODES

_EPILOG_FILES = f"""
Output folder: DIR must be new or empty. With --overwrite a non-empty DIR is reused:
the files an earlier searoom run wrote there (listed in DIR/{MANIFEST})
are removed if unchanged, every other file is kept, and a file of yours where searoom
would write stops the command before it starts. searoom never replaces or deletes a file
it did not write.

Models: nothing in a model folder is unpickled unless named (unpickling runs code). The
pickled entries of a model.zip (spaces, policy class, schedules) are rebuilt from their
readable fields, and a model with any other pickled entry is refused. A vecnormalize.json
beside model.zip (written by training/train.py) is applied; a stable-baselines3
vecnormalize.pkl only when named with --vecnormalize. Bad arguments and files end with
exit code 2 and a one-line message.
"""

_EPILOG_ROLLOUT = (
    """\
Writes DIR/episode_XXXX.json (one log per episode, schema searoom.episode/1, see
searoom.episode_log), DIR/summary.json and DIR/summary.md (the episodes' metrics with 95%
confidence intervals), and with --video DIR/episode_XXXX.mp4.

Policies: random (uniform actions, a function of seed and step), goal (straight to the goal
at full speed), vo (the velocity-obstacle planner with COLREG constraints, no learning: the
goal command through the colreg shield), or the path of a saved stable-baselines3 model
(.zip). Shields: off, vo, ivo, hivo, and colreg (hivo with the COLREG manoeuvre setting,
see searoom.colregs). Episode i has seed S + i.
"""
    + _EPILOG_FILES
)

_EPILOG_EVALUATE = (
    """\
POLICY is random, goal, vo or MODEL.zip, optionally with @SHIELD (off, vo, ivo, hivo, or
colreg: hivo with the COLREG manoeuvre setting) to pick its shield, e.g. --policy
runs/ppo/model.zip@off --policy runs/ppo/model.zip@colreg compares one model unshielded and
shielded. Without a suffix --shield applies (default: the environment's hivo; vo always
uses a shield, colreg by default).

Suites: default (every family except imazu with 50 seeds, plus the 22 Imazu cases), small
(head_on, crossing_give_way, overtaken, multi_ship; 20 seeds), tiny (head_on,
crossing_stand_on; 3 seeds); --families, --episodes, --imazu/--no-imazu and --scenarios DIR
(every .json/.toml scenario or trafficgen situation file there, one episode each) adjust it.

Writes DIR/metrics.md (also printed), metrics.csv, metrics.json, fig_*.png (bar charts with
95% error bars) and traj_*.png (trajectories of each family's first seed), and those
episodes' logs in DIR/episodes/. Rates carry Wilson intervals, means normal-approximation
intervals (see searoom.evaluation). Each policy is given once (a repeat is refused: its rows
would merge duplicated episodes).
"""
    + _EPILOG_FILES
)


MAX_EPISODES = 100_000
"""Episodes one command runs at most (rollout: episodes; evaluate: policies x suite
episodes): each keeps about a kilobyte of metrics in memory and a rollout writes a log of up
to a megabyte per episode."""
MAX_FPS = 1000.0
SEED_END = 2**64  # episode seeds are u64


def _int_in(lo: int, hi: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text, 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"{text}: must be in {lo}..{hi}")
        return value

    parse.__name__ = "integer"
    return parse


def _fps(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and 0 < value <= MAX_FPS):
        raise argparse.ArgumentTypeError(f"{text}: must be a number in (0, {MAX_FPS:g}]")
    return value


def _folder(text: str) -> str:
    if not text.strip():
        raise argparse.ArgumentTypeError("empty: name an output folder")
    return text


def _check_seeds(seed: int, episodes: int) -> None:
    if seed + episodes > SEED_END:
        raise InvalidArgumentError(
            f"--seed {seed} with --episodes {episodes}: the last seed {seed + episodes - 1} "
            "is beyond 2**64 - 1"
        )


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="searoom",
        description="searoom: headless rollouts and shielded/unshielded evaluation.",
    )
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    r = sub.add_parser(
        "rollout",
        help="run a policy on one scenario and write episode logs",
        description="Run a policy without a display and write one episode log per episode.",
        epilog=_EPILOG_ROLLOUT,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    r.add_argument(
        "--scenario",
        required=True,
        metavar="NAME_OR_FILE",
        help="a family name (e.g. head_on, multi_ship, harbour_rough) or a "
        "JSON/TOML scenario or trafficgen situation file",
    )
    r.add_argument("--policy", required=True, metavar="random|goal|vo|MODEL.zip")
    r.add_argument(
        "--shield",
        choices=SHIELDS,
        default=None,
        help="shield mode (default: the environment's hivo)",
    )
    r.add_argument(
        "--episodes",
        type=_int_in(1, MAX_EPISODES),
        default=1,
        metavar="N",
        help=f"episodes (1 to {MAX_EPISODES})",
    )
    r.add_argument(
        "--seed",
        type=_int_in(0, SEED_END - 1),
        default=0,
        metavar="S",
        help="seed of the first episode (0 to 2**64 - 1)",
    )
    _output_arguments(r)
    r.add_argument("--video", action="store_true", help="also write an MP4 per episode")
    r.add_argument(
        "--fps",
        type=_fps,
        default=10.0,
        help=f"frames per second of --video (0 < FPS <= {MAX_FPS:g})",
    )
    _vecnormalize_argument(r)

    e = sub.add_parser(
        "evaluate",
        help="run policies on the evaluation suite and compare them",
        description="Evaluate policies on a fixed suite with 95%% confidence intervals.",
        epilog=_EPILOG_EVALUATE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    e.add_argument(
        "--policy",
        action="append",
        required=True,
        metavar="POLICY[@SHIELD]",
        help="repeat for each policy to compare",
    )
    e.add_argument(
        "--shield",
        choices=SHIELDS,
        default=None,
        help="shield for policies without an @SHIELD suffix",
    )
    e.add_argument("--suite", default="default", choices=("default", "small", "tiny"))
    e.add_argument(
        "--families",
        default=None,
        metavar="A,B,...",
        help='comma-separated families instead of the suite\'s; "" for none (with --scenarios)',
    )
    e.add_argument(
        "--episodes",
        type=_int_in(1, MAX_EPISODES),
        default=None,
        metavar="N",
        help="seeds per family (default: the suite's)",
    )
    e.add_argument(
        "--seed", type=_int_in(0, SEED_END - 1), default=0, help="first seed (0 to 2**64 - 1)"
    )
    e.add_argument(
        "--imazu",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="include the 22 Imazu cases (default: the suite's)",
    )
    e.add_argument(
        "--scenarios", default=None, metavar="DIR", help="also every scenario/situation file in DIR"
    )
    _output_arguments(e)
    _vecnormalize_argument(e)
    e.add_argument("--no-figures", action="store_true", help="skip the matplotlib figures")
    e.add_argument("--no-progress", action="store_true", help="no progress bar")

    c = sub.add_parser(
        "colregs",
        help="print the COLREG verdicts of episode logs, encounter by encounter",
        description="Judge own ship's conduct in every encounter of episode logs against "
        "Rules 8 and 13-17 (see searoom.colregs for the checks and thresholds).",
    )
    c.add_argument("logs", metavar="LOG.json|DIR", help="an episode log or a folder of them")
    c.add_argument(
        "--ship",
        type=int,
        default=None,
        metavar="ID",
        help="judge the ship with this id (a target's) against every other ship, own ship "
        "among them (default: own ship)",
    )
    c.add_argument(
        "--json", metavar="FILE", help="also write the verdicts as JSON (must not exist)"
    )
    return p


def _output_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--out",
        required=True,
        type=_folder,
        metavar="DIR",
        help="output folder: a new or empty one (created)",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="reuse a non-empty --out: remove the outputs an earlier searoom run wrote there "
        f"(listed in its {MANIFEST}, unchanged since) and keep every other file",
    )


def _vecnormalize_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--vecnormalize",
        default=None,
        metavar="PATH",
        help="observation statistics for the model policies: a vecnormalize.json written by "
        "training/train.py (read by default when beside model.zip), or a stable-baselines3 "
        "vecnormalize.pkl; a pickle runs code when loaded, so pass only one you trust",
    )


def rollout(args: argparse.Namespace) -> int:
    from searoom import evaluation as ev
    from searoom.episode_log import write_episode_log
    from searoom.evaluation import rollout as episodes
    from searoom.policies import load_policy

    # Every argument is checked before the first episode, and the folder last of all.
    _check_seeds(args.seed, args.episodes)
    OutputFolder.check(args.out, overwrite=args.overwrite)
    if args.video and not ev.video_available():
        raise InvalidArgumentError(
            "--video is not available: this build of searoom has no rgb_array render mode "
            "and no searoom.render.write_video"
        )
    policy = load_policy(args.policy, args.shield, vecnormalize=args.vecnormalize)
    seeds = range(args.seed, args.seed + args.episodes)
    case = ev.scenario_case(args.scenario, seeds[:1])  # rejects an unknown scenario
    ev.check_case(case, policy)
    label = ev.policy_label(args.policy, policy)
    out = OutputFolder(args.out, overwrite=args.overwrite, command="searoom rollout")
    names = [f"episode_{k:04d}.json" for k in range(args.episodes)]
    if args.video:
        names += [f"episode_{k:04d}.mp4" for k in range(args.episodes)]
    out.refuse_existing(["summary.md", "summary.json", *names])

    # Logs go to disk batch by batch; only the metrics stay. With video, one episode at a
    # time: a 600 x 600 episode is about 1 MB per frame.
    batch = 1 if args.video else episodes.RECORD_BATCH  # the batch run_episodes records in
    results: list[ev.EpisodeResult] = []
    for first in range(0, args.episodes, batch):
        part = ev.scenario_case(args.scenario, seeds[first : first + batch])
        for r in ev.run_episodes(part, policy, label=label, record=True, video=args.video):
            k = len(results)
            with out.create(f"episode_{k:04d}.json") as path:
                write_episode_log(r.log, path)  # type: ignore[arg-type]
            if args.video:
                from searoom.render import write_video

                with out.create(f"episode_{k:04d}.mp4") as path:
                    write_video(r.frames, path, args.fps)
            r.log, r.frames = None, []
            results.append(r)
    rows = ev.summarize(results)
    table = ev.markdown_table(rows)
    out.write_text("summary.md", table + "\n")
    summary = {
        "scenario": args.scenario,
        "policy": args.policy,
        "shield": policy.env_kwargs.get("shield", "hivo"),
        "seeds": list(seeds),
        "rows": rows,
        "episodes": [{"seed": r.seed, **r.metrics} for r in results],
    }
    out.write_text("summary.json", json.dumps(summary, indent=1, allow_nan=False) + "\n")
    print(table)
    print(f"\n{len(results)} episode log(s) in {out.path}")
    return 0


def evaluate(args: argparse.Namespace) -> int:
    from searoom import evaluation as ev

    OutputFolder.check(args.out, overwrite=args.overwrite)
    families = None
    if args.families is not None and not args.families.strip():
        # No family at all: only the scenario folder (and the Imazu cases if asked for).
        if args.scenarios is None:
            raise InvalidArgumentError(
                f"--families {args.families!r}: no family and no --scenarios DIR: nothing to run"
            )
        families = []
    elif args.families is not None:
        families = [f.strip() for f in args.families.split(",")]
        if not all(families):
            raise InvalidArgumentError(
                f"--families {args.families!r}: expected family names separated by commas, "
                "with none empty"
            )
        twice = sorted({f for f in families if families.count(f) > 1})
        if twice:
            raise InvalidArgumentError(f"--families {args.families!r}: {twice} named twice")
    cases = ev.suite(
        args.suite,
        episodes=args.episodes,
        seed=args.seed,
        families=families,
        imazu=args.imazu,
        scenario_dir=args.scenarios,
    )
    _check_seeds(args.seed, max(len(c.seeds) for c in cases))
    total = len(args.policy) * sum(len(c.seeds) for c in cases)
    if total > MAX_EPISODES:
        raise InvalidArgumentError(
            f"{len(args.policy)} --policy x {total // len(args.policy)} suite episodes = "
            f"{total} episodes: at most {MAX_EPISODES}; lower --episodes or --families"
        )
    policies = ev.load_policies(args.policy, shield=args.shield, vecnormalize=args.vecnormalize)
    for case in cases:
        for _, policy in policies:
            ev.check_case(case, policy)
    out = OutputFolder(args.out, overwrite=args.overwrite, command="searoom evaluate")
    out.refuse_existing(ev.OUTPUT_NAMES, ev.OUTPUT_PATTERNS)
    results = ev.evaluate(policies, cases, progress=not args.no_progress)
    rows = ev.summarize(results)
    meta = {"suite": args.suite, "policies": args.policy, "seed": args.seed}
    paths = ev.write_outputs(out, results, rows, figures=not args.no_figures, meta=meta)
    print(ev.markdown_table(rows))
    print(f"\nwrote {', '.join(sorted(p.name for p in paths.values()))} in {out.path}")
    return 0


def colregs(args: argparse.Namespace) -> int:
    from pathlib import Path

    from searoom import colregs as cr

    if args.json is not None and Path(args.json).exists():
        raise InvalidArgumentError(f"--json {args.json}: exists; searoom does not overwrite it")
    per_file = cr.audit_path(args.logs, ship_id=args.ship)
    for path, verdicts in per_file.items():
        print(f"== {path}")
        print(cr.format_verdicts(verdicts))
    every = [v for vs in per_file.values() for v in vs]
    s = cr.summarize(every)
    print("\nencounters compliant (95 % Wilson interval):")
    for kind in ("overall", *cr.ENCOUNTER_TYPES):
        m = s[kind]
        if m["n"]:
            print(
                f"  {kind}: {m['compliant']}/{m['n']} = {100 * m['value']:.0f} % "
                f"[{100 * m['lo']:.0f}, {100 * m['hi']:.0f}]"
            )
    for name, n in s["top_failures"]:
        print(f"  failed {n}x: {name}")
    if args.json is not None:
        with open(args.json, "x", encoding="utf-8") as f:
            json.dump({"files": per_file, "summary": s}, f, indent=1, allow_nan=False)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)

    def show(message: Warning | str, *_: object, **__: object) -> None:
        print(f"searoom {args.command}: warning: {message}", file=sys.stderr)

    try:
        with warnings.catch_warnings():
            warnings.showwarning = show  # one line, like the errors
            commands = {"rollout": rollout, "evaluate": evaluate, "colregs": colregs}
            return commands[args.command](args)
    except (SearoomError, ValueError, OSError) as e:
        # searoom's InvalidArgumentError is a ValueError; OSError covers output files.
        print(f"searoom {args.command}: error: {e}", file=sys.stderr)
        return 2


def _entry() -> None:
    sys.exit(main())


if __name__ == "__main__":  # pragma: no cover
    _entry()
