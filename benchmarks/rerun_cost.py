"""Cost of rerun logging: wall time of whole rollouts with and without ``rrd=``, and of
single-environment episodes with and without ``render_mode="rerun"``.

Usage: python benchmarks/rerun_cost.py [--repeats N]
Prints the median wall time of both and their ratio.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import rotorgym

CASES = [("mpc", "helix"), ("sdre", "smooth"), ("nmpc", "spiral")]


def timed(scenario: str, controller: str, rrd: Path | None) -> float:
    start = time.perf_counter()
    rotorgym.rollout(scenario, controller, seed=0, rrd=rrd)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    print(f"{'controller':<10} {'scenario':<8} {'plain s':>8} {'rrd s':>8} {'ratio':>6} {'file MB':>8}")
    with tempfile.TemporaryDirectory() as tmp:
        for controller, scenario in CASES:
            path = Path(tmp) / f"{controller}-{scenario}.rrd"
            timed(scenario, controller, None)  # warm up
            plain, logged = [], []
            for _ in range(args.repeats):
                plain.append(timed(scenario, controller, None))
                logged.append(timed(scenario, controller, path))
            p, q = statistics.median(plain), statistics.median(logged)
            size = path.stat().st_size / 1e6
            print(f"{controller:<10} {scenario:<8} {p:8.3f} {q:8.3f} {q / p:6.2f} {size:8.2f}")
    env_main(args.repeats)


def env_episode(rrd: Path | None) -> float:
    kwargs = {} if rrd is None else {"render_mode": "rerun", "rrd_path": rrd}
    env = gym.make("rotorgym/Track-v0", scenario="helix", **kwargs)
    action = np.full(4, 2.0 * 0.482 * 9.81 / 4.0 / 2.5 - 1.0, dtype=np.float32)
    start = time.perf_counter()
    env.reset(seed=0)
    for _ in range(1000):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    env.close()
    return time.perf_counter() - start


def env_main(repeats: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "env.rrd"
        env_episode(None)
        plain = statistics.median(env_episode(None) for _ in range(repeats))
        logged = statistics.median(env_episode(path) for _ in range(repeats))
        print(f"{'env step':<10} {'helix':<8} {plain:8.3f} {logged:8.3f} {logged / plain:6.2f} "
              f"{path.stat().st_size / 1e6:8.2f}   (1000 Python-driven steps, incl. close)")


if __name__ == "__main__":
    main()
