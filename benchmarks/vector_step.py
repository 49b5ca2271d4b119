"""Steps/s of the native vector env through ``gymnasium.make_vec`` at one N, in several
windows, with nothing else in the loop (the action array is fixed, results are dropped).

    python benchmarks/vector_step.py --num-envs 16384
    MALLOC_MMAP_THRESHOLD_=2000000000 MALLOC_TRIM_THRESHOLD_=4000000000 \\
        python benchmarks/vector_step.py --num-envs 16384

The second line keeps glibc from mapping fresh pages for large arrays, which removes the
cost of new output arrays on every step: with the batch's reuse of dropped arrays the two
lines give the same figures, and a build that allocated new arrays per step ran slower
without the tunables than with them.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import rotorgym  # noqa: E402, F401

#: The thesis plant's hover action (m g / 4 of f_max, normalized).
THESIS_HOVER = 2 * 0.482 * 9.81 / 4 / 2.5 - 1


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--num-envs", type=int, default=16384)
    parser.add_argument("--task", choices=["hover", "random"], default="hover")
    parser.add_argument("--windows", type=int, default=3)
    parser.add_argument("--env-steps", type=int, default=3_000_000, help="env steps per window")
    args = parser.parse_args()
    n = args.num_envs
    if args.task == "hover":
        env = gym.make_vec("rotorgym/Hover-v0", num_envs=n, vectorization_mode="vector_entry_point")
    else:
        env = gym.make_vec("rotorgym/Track-v0", num_envs=n, vectorization_mode="vector_entry_point", scenario="random")
    env.reset(seed=0)
    actions = np.full((n, 4), THESIS_HOVER, np.float32)
    for _ in range(5):
        env.step(actions)
    rates = []
    for _ in range(args.windows):
        steps = max(20, args.env_steps // n)
        start = time.perf_counter()
        for _ in range(steps):
            env.step(actions)
        rates.append(steps * n / (time.perf_counter() - start))
    print(f"N = {n} {args.task}: " + ", ".join(f"{r:,.0f}" for r in rates) + " env steps/s")


if __name__ == "__main__":
    main()
