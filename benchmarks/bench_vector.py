"""Env-steps per second of batched searoom environments, every implementation in one run;
prints Markdown tables.

    python benchmarks/bench_vector.py [--sizes 1 16 64 256 1024] [--ships 0 8 64]
        [--shields off hivo] [--seconds 1.0] [--hold 1] [--memory] [--ppo]

Implementations, all stepping `multi_ship` scenarios (0 ships: open water) with uniform random
continuous actions drawn before timing:

- `rust`: the native batch stepped by a loop inside Rust (`Batch._bench_steps`), nothing
  crossing into Python: the reference for the cost of the Python boundary;
- `gym`: `searoom.vector.SearoomVectorEnv.step` (Gymnasium's infos every step);
- `sb3`: `searoom.sb3.SearoomVecEnv.step` (stable-baselines3 infos);
- `sync`: Gymnasium's `SyncVectorEnv` of `SearoomEnv`;
- `dummy`: stable-baselines3's `DummyVecEnv` of `SearoomEnv`;
- `subproc`: stable-baselines3's `SubprocVecEnv` of `SearoomEnv` (one process per
  environment; run up to `--subproc-max` environments).

The three native implementations of a cell run in ten alternating slices (`native_rates`),
so that the machine's speed changing during a cell moves them together; `rust` steps the
`gym` env's own batch, so both see the same episodes at the same phase, and every batch is
first stepped through about two episodes, so that its environments no longer meet their
traffic together. `rust / gym` compares like with like. The Python loops hold the results of
their last `--hold` steps (1, as `obs, ... = envs.step(a)` does; 64: a loop that keeps what it
gets, where every step makes new arrays).

`--memory` steps the native Gymnasium batch (N = 256, 8 ships, HIVO) for 10 million env-steps
and reports resident memory after 100 thousand and after 10 million. `--ppo` compares the
env-steps per second of stable-baselines3 PPO (the same settings) on `CartPole-v1` and on the
native batch of `searoom/MultiShip-v0`. Not a test: the figures depend on the machine.
"""

from __future__ import annotations

import argparse
import os
import time
from collections import deque
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

import searoom
from searoom.env import SearoomEnv, generate_scenario
from searoom.vector import SearoomVectorEnv

IMPLS = ("rust", "gym", "sb3", "sync", "dummy", "subproc")


def scenario_for(ships: int) -> Any:
    if ships > 0:
        return "multi_ship"
    sc = generate_scenario("multi_ship", 1, n_ships=1)
    sc["targets"] = []
    return sc


def env_kwargs(ships: int, shield: str) -> dict[str, Any]:
    return {"scenario": scenario_for(ships), "shield": shield, "n_ships": max(ships, 1)}


def timed(step: Callable[[int], None], n_envs: int, seconds: float) -> float:
    """Env-steps per second of `step(k)` (one batched step) run for about `seconds`."""
    step(0)  # warm up (first-touch of buffers, pool start)
    clock = time.perf_counter
    start = clock()
    k = 0
    while True:
        step(k)
        k += 1
        elapsed = clock() - start
        if elapsed >= seconds and k >= 3:
            return k * n_envs / elapsed


def action_pool(n: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [rng.uniform(-1, 1, (n, 2)).astype(np.float32) for _ in range(16)]


NATIVE = ("rust", "gym", "sb3")


def warm_up(native: Any, steps: int = 1500, seconds: float = 3.0) -> None:
    """Steps a freshly reset batch through about two episodes (or `seconds`), so that its
    environments no longer start and meet their traffic together and a slice of the timed
    run sees the mix of phases that a long run does."""
    start, done = time.perf_counter(), 0
    while done < steps and time.perf_counter() - start < seconds:
        native._bench_steps(50, done)
        done += 50


def native_rates(
    impls: list[str],
    n: int,
    ships: int,
    shield: str,
    seconds: float,
    rounds: int = 10,
    hold: int = 1,
) -> dict[str, float]:
    """Env-steps per second of the native implementations among `impls` (`rust` on the `gym`
    batch, `sb3` on its own), run in `rounds` alternating slices (the order turned each round)
    of `seconds / rounds` each: a change of the machine's speed during the cell moves them
    together, so their ratios hold steadier than their rates. The Python loops hold the
    results of their last `hold` steps, as a loop's variables hold the last one (`obs, ... =
    envs.step(a)`); a batch fills the arrays of a step again only once nothing holds them."""
    kwargs = env_kwargs(ships, shield)
    pool = action_pool(n)
    clock = time.perf_counter
    runners: dict[str, Callable[[float], tuple[int, float]]] = {}
    # The pure-Rust loop steps the Gymnasium env's own batch, in slices between the Python
    # loop's: both see the same episodes at the same phase (the cost of a step follows the
    # episodes' encounters, and a batch reset at once starts them all in step).
    gym_env = SearoomVectorEnv(n, **kwargs)
    gym_env.reset(seed=0)
    native = gym_env._native
    warm_up(native)
    if "rust" in impls:
        probe = max(3, int(2000 / max(n, 1)))
        rate = [probe * n / native._bench_steps(probe, 1)]

        def rust(budget: float) -> tuple[int, float]:
            steps = max(3, int(rate[0] * budget / n))
            elapsed = native._bench_steps(steps, 2)
            rate[0] = steps * n / elapsed
            return steps * n, elapsed

        runners["rust"] = rust

    def looped(step: Callable[[int], Any]) -> Callable[[float], tuple[int, float]]:
        step(0)  # warm up (first-touch of buffers, pool start)
        held: deque[Any] = deque(maxlen=max(hold, 1))

        def run(budget: float) -> tuple[int, float]:
            start, k = clock(), 0
            while True:
                out = step(k)
                if hold > 0:
                    held.append(out)
                del out  # else the local would hold the last result through the next step
                k += 1
                elapsed = clock() - start
                if elapsed >= budget and k >= 3:
                    return k * n, elapsed

        return run

    if "gym" in impls:
        runners["gym"] = looped(lambda k: gym_env.step(pool[k % 16]))
    if "sb3" in impls:
        from searoom.sb3 import SearoomVecEnv  # imports stable-baselines3 and torch

        sb = SearoomVecEnv(n, **kwargs)
        sb.seed(0)
        sb.reset()
        warm_up(sb._native)
        runners["sb3"] = looped(lambda k: sb.step(pool[k % 16]))
    order = list(runners)
    totals = {name: [0, 0.0] for name in order}
    for r in range(rounds):
        for name in order[r % len(order) :] + order[: r % len(order)]:
            steps, elapsed = runners[name](seconds / rounds)
            totals[name][0] += steps
            totals[name][1] += elapsed
    return {name: steps / elapsed for name, (steps, elapsed) in totals.items()}


def measure(impl: str, n: int, ships: int, shield: str, seconds: float) -> float:
    """Env-steps per second of one Python batch of `SearoomEnv`s."""
    kwargs = env_kwargs(ships, shield)
    pool = action_pool(n)
    if impl == "sync":
        sync = gym.vector.SyncVectorEnv([lambda: SearoomEnv(**kwargs) for _ in range(n)])
        sync.reset(seed=0)
        rate = timed(lambda k: sync.step(pool[k % 16]), n, seconds)
        sync.close()
        return rate
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    cls = DummyVecEnv if impl == "dummy" else SubprocVecEnv
    vec = cls([lambda: SearoomEnv(**kwargs) for _ in range(n)])
    vec.seed(0)
    vec.reset()
    rate = timed(lambda k: vec.step(pool[k % 16]), n, seconds)
    vec.close()
    return rate


def throughput_table(args: argparse.Namespace) -> None:
    cols = [i for i in IMPLS if i in args.impls]
    print("| ships | shield | N | " + " | ".join(cols) + " | rust / gym |")
    print("|---:|---|---:|" + "---:|" * len(cols) + "---:|")
    for ships in args.ships:
        for shield in args.shields:
            for n in args.sizes:
                native = [c for c in cols if c in NATIVE]
                rates = native_rates(native, n, ships, shield, args.seconds, hold=args.hold)
                for impl in cols:
                    if impl in NATIVE:
                        continue
                    if impl == "subproc" and n > args.subproc_max:
                        continue
                    if impl in ("sync", "dummy") and n > args.python_max:
                        continue
                    rates[impl] = measure(impl, n, ships, shield, args.seconds)
                cells = [f"{rates[c]:,.0f}" if c in rates else "-" for c in cols]
                ratio = (
                    f"{rates['rust'] / rates['gym']:.2f}" if {"rust", "gym"} <= set(rates) else "-"
                )
                print(f"| {ships} | {shield} | {n} | " + " | ".join(cells) + f" | {ratio} |")
    print(
        f"\nenv-steps/s, {args.seconds:g} s per cell, {os.cpu_count()} cores, random actions; "
        f"searoom {searoom.__version__}, gymnasium {gym.__version__}, numpy {np.__version__}."
    )


def resident_mib() -> float:
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def memory_check(total: int = 10_000_000, n: int = 256) -> None:
    venv = SearoomVectorEnv(n, "multi_ship", shield="hivo", n_ships=8)
    venv.reset(seed=0)
    pool = action_pool(n)
    marks = [100_000, 1_000_000, 2_000_000, 5_000_000, total]
    rss: dict[int, float] = {}
    done, k = 0, 0
    start = time.perf_counter()
    while done < total:
        venv.step(pool[k % 16])
        k += 1
        done += n
        for mark in marks:
            if mark not in rss and done >= mark:
                rss[mark] = resident_mib()
    elapsed = time.perf_counter() - start
    series = ", ".join(f"{m / 1e6:g}M: {v:.1f}" for m, v in rss.items())
    print(
        f"resident memory (MiB) after env-steps {series} "
        f"(N = {n}, 8 ships, HIVO, NEXT_STEP autoresets; {done / elapsed:,.0f} env-steps/s)"
    )


def ppo_check(timesteps: int = 16_384, n_envs: int = 8) -> None:
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from searoom.vector import make_sb3_vec_env

    rows = []
    for name, make in (
        ("CartPole-v1 (DummyVecEnv)", lambda: make_vec_env("CartPole-v1", n_envs=n_envs, seed=0)),
        (
            "searoom/MultiShip-v0 (SearoomVecEnv, HIVO)",
            lambda: make_sb3_vec_env("searoom/MultiShip-v0", n_envs, seed=0),
        ),
    ):
        venv = make()
        model = PPO(
            "MlpPolicy", venv, n_steps=256, batch_size=256, n_epochs=4, seed=0, device="cpu"
        )
        start = time.perf_counter()
        model.learn(timesteps)
        rows.append((name, timesteps / (time.perf_counter() - start)))
    print("| PPO on | env-steps/s |\n|---|---:|")
    for name, rate in rows:
        print(f"| {name} | {rate:,.0f} |")
    print(
        f"\nPPO MlpPolicy, {n_envs} envs, n_steps=256, batch_size=256, n_epochs=4, "
        f"{timesteps} timesteps, CPU."
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="*", default=[1, 16, 64, 256, 1024])
    parser.add_argument("--ships", type=int, nargs="*", default=[0, 8, 64])
    parser.add_argument("--shields", nargs="*", default=["off", "hivo"])
    parser.add_argument("--impls", nargs="*", default=list(IMPLS), choices=IMPLS)
    parser.add_argument("--seconds", type=float, default=1.0, help="time per cell")
    parser.add_argument("--subproc-max", type=int, default=16)
    parser.add_argument(
        "--hold",
        type=int,
        default=1,
        help="results of the last steps the native Python loops hold (1: a loop's variables)",
    )
    parser.add_argument("--python-max", type=int, default=1024, help="largest sync/dummy N")
    parser.add_argument("--memory", action="store_true", help="also the 10M-step memory check")
    parser.add_argument("--ppo", action="store_true", help="also PPO versus CartPole")
    parser.add_argument("--no-table", action="store_true", help="skip the throughput table")
    args = parser.parse_args(argv)
    if not args.no_table:
        throughput_table(args)
    if args.memory:
        memory_check()
    if args.ppo:
        ppo_check()


if __name__ == "__main__":
    main()
