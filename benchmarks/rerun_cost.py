"""Cost of rerun logging: wall time of whole rollouts with and without ``rrd=``.

Usage: python benchmarks/rerun_cost.py [--repeats N]
Prints, per (controller, scenario), the median wall time of both and their ratio.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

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


if __name__ == "__main__":
    main()
