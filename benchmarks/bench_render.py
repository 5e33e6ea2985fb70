"""Frames per second of ``env.render()`` through Python (``render_mode="rgb_array"``), 600 x 600
by default; prints a Markdown table.

    python benchmarks/bench_render.py [--frames N] [--size 600 600] [--ids searoom/MultiShip-v0 ...]

Each environment is stepped with a random policy (reset when an episode ends), and only the
``render()`` call after each step is timed: the frame's update from the world, the Rust
rasteriser and the copy into a new numpy array. Trails are warm (120 steps before timing).
Not a test: the figures depend on the machine (``taskset -c 1`` pins one core).
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import searoom

_WARM_STEPS = 120


def frames_per_second(env: gym.Env, n_frames: int, seed: int = 0) -> float:
    env.action_space.seed(seed)
    env.reset(seed=seed)
    clock = time.perf_counter
    elapsed = 0.0
    for i in range(_WARM_STEPS + n_frames):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
        t0 = clock()
        frame = env.render()
        if i >= _WARM_STEPS:
            elapsed += clock() - t0
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8
    env.close()
    return n_frames / elapsed


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=2000, help="timed frames per case")
    parser.add_argument("--size", type=int, nargs=2, default=(600, 600), metavar=("W", "H"))
    parser.add_argument(
        "--ids",
        nargs="*",
        default=["searoom/HeadOn-v0", "searoom/MultiShip-v0", "searoom/Harbour-v0"],
    )
    args = parser.parse_args(argv)
    cases = [("follow", True), ("fit", True), ("follow", False)]
    w, h = args.size
    print("| id | view | inset | frames/s | ms per frame |")
    print("|---|---|---|---:|---:|")
    for env_id in args.ids:
        for view, panel in cases:
            env = gym.make(
                env_id,
                render_mode="rgb_array",
                render_size=(w, h),
                render_view=view,
                render_panel=panel,
            )
            fps = frames_per_second(env, args.frames)
            inset = "yes" if panel else "no"
            print(f"| `{env_id}` | {view} | {inset} | {fps:,.0f} | {1000 / fps:.2f} |")
    print(
        f"\n{w} x {h}, {args.frames} frames each after {_WARM_STEPS} steps, random actions, "
        f"numpy {np.__version__}, gymnasium {gym.__version__}, searoom {searoom.__version__}."
    )


if __name__ == "__main__":
    main()
