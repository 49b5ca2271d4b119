"""Peer quadrotor environments, timed the same way as benchmarks/throughput.py times
rotorgym. Run by throughput.py in a subprocess (so peers can live in their own virtual
environment); prints one JSON line {peer: {figure: steps_per_second}}. Peers that are not
installed are skipped.
"""

from __future__ import annotations

import argparse
import json
import time


def crazyflow(sizes: list[int], seconds: float) -> dict[str, float]:
    import gymnasium as gym
    import numpy as np
    import crazyflow  # noqa: F401  (registers DroneReachPos-v0)

    out: dict[str, float] = {}
    for n in sizes:
        env = gym.make_vec("DroneReachPos-v0", num_envs=n, device="cpu")
        env.reset(seed=0)
        rng = np.random.default_rng(0)
        actions = [env.action_space.sample() * 0.0 + rng.normal(0, 0.05, env.action_space.shape).astype(np.float32)
                   for _ in range(8)]
        for a in actions:  # compile
            env.step(a)
        steps = 0
        start = time.perf_counter()
        while time.perf_counter() - start < seconds:
            for a in actions:
                env.step(a)
            steps += len(actions)
        out["single" if n == 1 else f"vector_{n}"] = steps * n / (time.perf_counter() - start)
        if n == 1:
            out["vector_1"] = out["single"]
        env.close()
    return out


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 64, 1024, 4096])
    parser.add_argument("--seconds", type=float, default=3.0)
    args = parser.parse_args()
    results: dict[str, dict[str, float]] = {}
    try:
        results["crazyflow"] = crazyflow(args.sizes, args.seconds)
    except ImportError:
        pass
    print(json.dumps(results))


if __name__ == "__main__":
    main()
