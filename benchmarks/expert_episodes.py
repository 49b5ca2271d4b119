"""Whole expert episodes on random references: per-step solve times and labels per second.

``rotorgym.rollout_batch`` flies 16 ``random`` episodes (seeds 0..15) of every expert in
parallel inside Rust (both cores), with each MPC QP solver; printed per expert: the mean,
median and p99 solve time per step (s, from ``solve_time``) and the labelled steps per
second of wall time (physics included). Complements ``expert_labels.py``, which times the
batched expert over the first second of every episode.

    python benchmarks/expert_episodes.py --json docs/expert_whole_episodes.json
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import rotorgym


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=16)
    parser.add_argument("--json", help="write the results here")
    args = parser.parse_args()
    out = {}
    for name in rotorgym.experts.NAMES:
        for solver in (None,) if name == "sdre" else ("clarabel", "active_set"):
            options = {} if solver is None else {"qp_solver": solver}
            start = time.perf_counter()
            runs = rotorgym.rollout_batch("random", name, list(range(args.episodes)), controller_options=options)
            wall = time.perf_counter() - start
            solve = runs.solve_time[~np.isnan(runs.solve_time)]
            labels = int(runs.length.sum())
            row = {
                "mean_ms": 1e3 * float(solve.mean()),
                "median_ms": 1e3 * float(np.median(solve)),
                "p99_ms": 1e3 * float(np.percentile(solve, 99)),
                "labels": labels,
                "wall_s": wall,
                "labels_per_s": labels / wall,
                "crashed": int(runs.terminated.sum()),
            }
            out[f"{name}/{solver}"] = row
            print(f"{name:8} {solver or '-':10} mean {row['mean_ms']:.3f} ms, median {row['median_ms']:.3f} ms, "
                  f"p99 {row['p99_ms']:.2f} ms, {row['labels_per_s']:.0f} labels/s, {row['crashed']} crashed", flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
