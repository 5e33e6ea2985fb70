"""The demo (``make demo``): train a short PPO shielded and unshielded, compare them with the
random and VO baselines on a small suite, and write the table, figures and episode logs.

    python training/demo.py --out demo-out [--timesteps 60000] [--episodes 10]

Policies compared (each ``NAME@SHIELD``): random unshielded and shielded, the VO planner
(HIVO shield with COLREG constraints, no learning), PPO trained shielded (deployed shielded),
PPO trained unshielded (deployed unshielded, and deployed shielded).

Running it again over the same folder replaces the outputs of the last run (each sub-folder's
manifest lists them) and keeps any other file there.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import train  # noqa: E402  (the script beside this one)

from searoom import evaluation as ev  # noqa: E402
from searoom.episode_log import write_episode_log  # noqa: E402
from searoom.outputs import OutputFolder  # noqa: E402
from searoom.policies import load_policy  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=Path("demo-out"))
    p.add_argument("--env", default="searoom/Mixed-v0")
    p.add_argument("--timesteps", type=int, default=60_000, help="PPO steps per agent")
    p.add_argument("--episodes", type=int, default=10, help="seeds per family of the suite")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    out = ev.check_writable(args.out)
    t0 = time.time()

    runs = {}
    for shield in ("hivo", "off"):
        run = out / f"ppo-{shield}"
        print(f"\n== PPO on {args.env}, shield {shield}, {args.timesteps} steps ==", flush=True)
        train.main(
            [
                "--algo",
                "ppo",
                "--env",
                args.env,
                "--shield",
                shield,
                "--seed",
                str(args.seed),
                "--hp",
                f"n_timesteps={args.timesteps}",
                "--out",
                str(run),
                "--eval-episodes",
                "0",
                "--checkpoint-freq",
                str(10**9),
                "--overwrite",  # a demo run replaces the last one's outputs, no other file
            ]
        )
        runs[shield] = run / "model.zip"

    print(f"\n== evaluation: small suite, {args.episodes} seeds per family ==", flush=True)
    policies = [
        "random@off",
        "random@hivo",
        "vo",
        f"{runs['hivo']}@hivo",
        f"{runs['off']}@off",
        f"{runs['off']}@hivo",
    ]
    cases = ev.suite("small", episodes=args.episodes, seed=10_000 + args.seed)
    results = ev.evaluate(policies, cases)
    rows = ev.summarize(results)
    paths = ev.write_outputs(out / "eval", results, rows, meta={"policies": policies})
    print(ev.markdown_table(rows))

    # One shielded and one unshielded episode of the shielded agent, with video when the
    # build renders.
    video = ev.video_available()
    for shield in ("hivo", "off"):
        policy = load_policy(str(runs["hivo"]), shield)
        case = ev.scenario_case("multi_ship", [20_000 + args.seed])
        (r,) = ev.run_episodes(case, policy, label=f"ppo-hivo@{shield}", record=True, video=video)
        folder = OutputFolder(out / f"rollout-{shield}", overwrite=True, command="searoom rollout")
        with folder.create("episode_0000.json") as path:
            write_episode_log(r.log, path)  # type: ignore[arg-type]
        if video:
            from searoom.render import write_video  # type: ignore[attr-defined]

            with folder.create("episode_0000.mp4") as path:
                write_video(r.frames, path, 10.0)
    if not video:
        print("\n(no videos: this build has no rgb_array render mode yet)")
    print(f"\nwrote {len(paths)} outputs in {out / 'eval'}, rollouts in {out}/rollout-*")
    print(f"demo done in {time.time() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
