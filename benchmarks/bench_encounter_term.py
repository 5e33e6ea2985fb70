"""The cost of the `encounter` reward term: the native batch stepped inside Rust
(`Batch._bench_steps`, nothing crossing into Python) with the term's default weight (its
streaming audit runs every step) and with weight 0 (the audit is not run), in alternating
slices of one run so that the machine's speed changing moves both alike; prints a Markdown
table of the env-steps per second (median of the slices, and their range) and their ratio.

    python benchmarks/bench_encounter_term.py [--sizes 256] [--ships 8] [--shields hivo]
        [--slices 10] [--seconds 4]

Not a test: the figures depend on the machine.
"""

from __future__ import annotations

import argparse
import statistics

from searoom.vector import SearoomVectorEnv

WEIGHTS = {"default": None, "off": {"encounter": 0.0}}


def batch(n: int, ships: int, shield: str, weights: dict[str, float] | None):
    """The native batch of a seeded `multi_ship` vector env (the same episodes for both)."""
    envs = SearoomVectorEnv(
        n, scenario="multi_ship", shield=shield, n_ships=ships, reward_weights=weights
    )
    envs.reset(seed=1000)
    return envs._native


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[256])
    ap.add_argument("--ships", type=int, nargs="*", default=[8])
    ap.add_argument("--shields", nargs="*", default=["hivo"])
    ap.add_argument("--slices", type=int, default=10)
    ap.add_argument("--seconds", type=float, default=4.0, help="time per cell")
    args = ap.parse_args()
    print("| ships | shield | N | term on (env-steps/s) | term off | on / off |")
    print("|---:|---|---:|---:|---:|---:|")
    for ships in args.ships:
        for shield in args.shields:
            for n in args.sizes:
                natives = {k: batch(n, ships, shield, w) for k, w in WEIGHTS.items()}
                for native in natives.values():
                    native._bench_steps(600, 0)  # past the episodes' common start
                rates: dict[str, list[float]] = {k: [] for k in natives}
                budget = args.seconds / (2 * args.slices)
                steps = {k: max(3, int(2e5 * budget / n)) for k in natives}
                for i in range(args.slices):
                    order = list(natives) if i % 2 == 0 else list(reversed(natives))
                    for k in order:
                        elapsed = natives[k]._bench_steps(steps[k], 1 + i)
                        rates[k].append(steps[k] * n / elapsed)
                        # The next slice takes about `budget` seconds.
                        steps[k] = max(3, int(rates[k][-1] * budget / n))
                on, off = rates["default"], rates["off"]
                ratio = [a / b for a, b in zip(on, off, strict=True)]

                def cell(xs: list[float]) -> str:
                    return f"{statistics.median(xs):,.0f} [{min(xs):,.0f}, {max(xs):,.0f}]"

                print(
                    f"| {ships} | {shield} | {n} | {cell(on)} | {cell(off)} | "
                    f"{statistics.median(ratio):.2f} [{min(ratio):.2f}, {max(ratio):.2f}] |"
                )


if __name__ == "__main__":
    main()
