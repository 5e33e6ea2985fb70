"""Steps per second of ``gymnasium.make(id).step`` for every searoom id, shield off and on, beside
``CartPole-v1`` in the same run; prints a Markdown table.

    python benchmarks/bench_env.py [--steps N] [--shield hivo] [--ids searoom/HeadOn-v0 ...]

A random policy (actions drawn before timing) steps each environment; only the ``step`` calls
are timed (resets are not), through the wrappers ``gymnasium.make`` adds. Not a test: the
figures depend on the machine.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import searoom


def steps_per_second(env: gym.Env, n_steps: int, seed: int = 0) -> float:
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(min(n_steps, 4096))]
    env.reset(seed=seed)
    clock = time.perf_counter
    elapsed = 0.0
    for i in range(n_steps):
        t0 = clock()
        _, _, terminated, truncated, _ = env.step(actions[i % len(actions)])
        elapsed += clock() - t0
        if terminated or truncated:
            env.reset()
    env.close()
    return n_steps / elapsed


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="steps per measurement")
    parser.add_argument("--shield", default="hivo", help="the shielded mode (vo, ivo, hivo)")
    parser.add_argument("--ids", nargs="*", default=list(searoom.ENV_IDS))
    args = parser.parse_args(argv)

    cartpole = steps_per_second(gym.make("CartPole-v1"), args.steps)
    rows = []
    for env_id in args.ids:
        off = steps_per_second(gym.make(env_id, shield="off"), args.steps)
        on = steps_per_second(gym.make(env_id, shield=args.shield), args.steps)
        rows.append((env_id, off, on))
    mode = args.shield
    print(f"| id | shield off (steps/s) | shield {mode} (steps/s) | {mode} / CartPole |")
    print("|---|---:|---:|---:|")
    for env_id, off, on in rows:
        print(f"| `{env_id}` | {off:,.0f} | {on:,.0f} | {on / cartpole:.2f} |")
    print(f"| `CartPole-v1` | {cartpole:,.0f} | | 1.00 |")
    print(
        f"\n{args.steps} steps each, random actions, numpy {np.__version__}, "
        f"gymnasium {gym.__version__}, searoom {searoom.__version__}."
    )


if __name__ == "__main__":
    main()
