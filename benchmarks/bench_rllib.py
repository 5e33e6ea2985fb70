"""Env-steps per second of RLlib's env runner sampling a searoom environment: the native batch
(``gym_env_vectorize_mode="vector_entry_point"``) against RLlib's default wrapping of single
environments in Gymnasium's ``SyncVectorEnv`` (``"sync"``), in one run; prints a Markdown table.

    python benchmarks/bench_rllib.py [--env searoom/MultiShip-v0] [--num-envs 16]
        [--steps 4096] [--repeats 5] [--random-actions]

Needs the ``rllib`` extra. Both env runners are RLlib's ``SingleAgentEnvRunner`` (the class a
remote env runner runs) built in this process from the same ``searoom.rllib.ppo_config``, so
no Ray processes start: each ``sample(num_timesteps=STEPS)`` runs the RLModule's exploration
forward pass (an untrained PPO module, RLlib's default 256-256 MLP, one torch thread, as an
env runner with one CPU has), the connectors, the environment's step and the episode
bookkeeping. ``--random-actions`` samples
the action space instead of running the module, which leaves more of the time to the
environment. The two modes alternate within each repeat, so a change of the machine's speed
moves both; the table gives the median over the repeats, the range, and the ratio of medians.
Not a test: the figures depend on the machine.
"""

from __future__ import annotations

import argparse
import statistics
import time

import searoom
from searoom.rllib import VECTORIZE_MODES, ppo_config


def make_runner(env_id: str, mode: str, num_envs: int, shield: str, seed: int):
    from ray.rllib.env.single_agent_env_runner import SingleAgentEnvRunner

    config = ppo_config(
        env_id,
        seed=seed,
        env_config={"shield": shield},
        sections={"env_runners": {"num_env_runners": 0, "num_envs_per_env_runner": num_envs}},
        vectorize_mode=mode,
    )
    return SingleAgentEnvRunner(config=config)


def rate(runner, steps: int, random_actions: bool) -> float:
    t0 = time.perf_counter()
    episodes = runner.sample(num_timesteps=steps, random_actions=random_actions)
    elapsed = time.perf_counter() - t0
    return sum(len(e) for e in episodes) / elapsed


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="searoom/MultiShip-v0", choices=sorted(searoom.ENV_IDS))
    p.add_argument("--shield", default="hivo", choices=("off", "vo", "ivo", "hivo"))
    p.add_argument("--num-envs", type=int, default=16, help="environments per env runner")
    p.add_argument("--steps", type=int, default=4096, help="env-steps per sample() call")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--random-actions", action="store_true", help="no RLModule forward pass")
    args = p.parse_args(argv)
    for name in ("num_envs", "steps", "repeats"):
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be at least 1")

    import torch

    torch.set_num_threads(1)
    runners = {
        m: make_runner(args.env, m, args.num_envs, args.shield, args.seed) for m in VECTORIZE_MODES
    }
    for runner in runners.values():  # warm up: the first reset, module and connector set-up
        rate(runner, args.num_envs * 4, args.random_actions)
    rates: dict[str, list[float]] = {m: [] for m in runners}
    for _ in range(args.repeats):
        for mode, runner in runners.items():
            rates[mode].append(rate(runner, args.steps, args.random_actions))
    for runner in runners.values():
        runner.stop()

    what = "random actions" if args.random_actions else "PPO RLModule forward pass"
    print(
        f"{args.env}, shield {args.shield}, {args.num_envs} envs per env runner, {what}, "
        f"{args.steps} env-steps per sample, {args.repeats} repeats (env-steps/s)\n"
    )
    print("| mode | median | min | max |")
    print("|---|---:|---:|---:|")
    for mode, values in rates.items():
        cells = (statistics.median(values), min(values), max(values))
        print(f"| {mode} | " + " | ".join(f"{v:,.0f}" for v in cells) + " |")
    ratios = [a / b for a, b in zip(*rates.values(), strict=True)]
    native, sync = (statistics.median(rates[m]) for m in VECTORIZE_MODES)
    print(
        f"\nvector_entry_point / sync: {native / sync:.2f} (ratio of medians; per repeat "
        f"{min(ratios):.2f} to {max(ratios):.2f})"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
