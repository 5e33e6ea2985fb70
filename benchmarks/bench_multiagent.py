"""Agent-steps per second of multi-agent searoom worlds for stable-baselines3: the native
batch (`searoom.sb3.SearoomMultiAgentVecEnv`, every world stepped in Rust with the GIL
released) against SuperSuit's chain over the PettingZoo env (`black_death_v3`,
`pettingzoo_env_to_vec_env_v1`, `concat_vec_envs_v1(..., base_class="stable_baselines3")`),
in one run; prints a Markdown table.

    python benchmarks/bench_multiagent.py [--worlds 64] [--agents 8] [--shield hivo]
        [--family ma_circle] [--seconds 5] [--impls native supersuit]

Both step the same seeded worlds with the same uniform random actions, drawn before timing;
an agent-step is one slot stepped (slots of departed agents and closing steps included, as
the policy sees them). Each cell gives agent-steps per second of wall time and, in brackets,
per second of the process's CPU time (all its threads): on a machine shared with other work
the first depends on what else runs, the second much less. Not a test: the figures depend on
the machine.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def build(impl: str, worlds: int, agents: int, family: str, shield: str):
    if impl == "native":
        from searoom.sb3 import SearoomMultiAgentVecEnv

        venv = SearoomMultiAgentVecEnv(worlds, family, n_agents=agents, shield=shield)
        venv.seed(0)
        venv.reset()
        return venv
    import supersuit as ss

    from searoom.multiagent import parallel_env

    par = parallel_env(family, n_agents=agents, shield=shield)
    venv = ss.pettingzoo_env_to_vec_env_v1(ss.black_death_v3(par))
    venv = ss.concat_vec_envs_v1(venv, worlds, num_cpus=0, base_class="stable_baselines3")
    venv.venv.reset(seed=0)
    return venv


def rate(venv, seconds: float, slots: int) -> tuple[float, float]:
    """Agent-steps per second of wall time and per second of the process's CPU time."""
    rng = np.random.default_rng(0)
    actions = [rng.uniform(-1, 1, (slots, 2)).astype(np.float32) for _ in range(64)]
    steps, start, cpu = 0, time.perf_counter(), time.process_time()
    while True:
        venv.step(actions[steps % len(actions)])
        steps += 1
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            used = max(time.process_time() - cpu, 1e-9)
            return steps * slots / elapsed, steps * slots / used


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--worlds", type=int, default=64)
    parser.add_argument("--agents", type=int, default=8)
    parser.add_argument("--family", default="ma_circle")
    parser.add_argument("--shield", default="hivo")
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--impls", nargs="+", default=["native", "supersuit"])
    args = parser.parse_args()
    slots = args.worlds * args.agents
    rates = {}
    for impl in args.impls:
        venv = build(impl, args.worlds, args.agents, args.family, args.shield)
        rates[impl] = rate(venv, args.seconds, slots)
    print(f"| family | worlds x agents | shield | {' | '.join(args.impls)} |")
    print(f"|---|---|---|{'---|' * len(args.impls)}")
    cells = " | ".join(f"{rates[i][0]:,.0f} ({rates[i][1]:,.0f} per CPU-s)" for i in args.impls)
    print(f"| {args.family} | {args.worlds} x {args.agents} | {args.shield} | {cells} |")
    if {"native", "supersuit"} <= rates.keys():
        ratio = rates["native"][0] / rates["supersuit"][0]
        print(f"\nnative / supersuit: {ratio:.1f}x (wall time)")


if __name__ == "__main__":
    main()
