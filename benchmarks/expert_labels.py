"""Expert labels per second: the batched experts (Rust, all cores) against single experts.

For every expert and batch size N, a native vector env of N ``Track-v0`` envs flies the
expert's own actions from reset and the time spent inside the expert's calls is counted.
The baseline, measured in the same run, is N single experts on N single envs called one by
one from Python (the only way before batched experts), at N = 64.

    python benchmarks/expert_labels.py                       # random references, N = 1, 64, 1024
    python benchmarks/expert_labels.py --scenarios random smooth helix lines spiral
    python benchmarks/expert_labels.py --json docs/expert_labels.json
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import gymnasium as gym
import numpy as np

import rotorgym

#: Control steps timed per (expert, scenario, N): enough labels for a stable mean, few enough
#: that N = 1024 NMPC stays within a minute.
STEPS = {1: 400, 64: 60, 1024: 12}


def batched(name: str, scenario: str, n: int, steps: int, seed: int = 0) -> dict:
    venv = gym.make_vec("rotorgym/Track-v0", n, vectorization_mode="vector_entry_point", scenario=scenario)
    expert = rotorgym.experts.make(name, venv)
    obs, info = venv.reset(seed=seed)
    spent = 0.0
    for _ in range(steps):
        t0 = time.perf_counter()
        actions = expert(obs, info)
        spent += time.perf_counter() - t0
        obs, _, _, _, info = venv.step(actions)
    venv.close()
    return {"labels": n * steps, "seconds": spent, "labels_per_s": n * steps / spent}


def singles(name: str, scenario: str, n: int, steps: int, seed: int = 0) -> dict:
    envs = [gym.make("rotorgym/Track-v0", scenario=scenario) for _ in range(n)]
    experts = [rotorgym.experts.make(name, env) for env in envs]
    infos = [env.reset(seed=seed + i)[1] for i, env in enumerate(envs)]
    spent = 0.0
    for _ in range(steps):
        t0 = time.perf_counter()
        actions = [e(None, info) for e, info in zip(experts, infos)]
        spent += time.perf_counter() - t0
        for i, (env, a) in enumerate(zip(envs, actions)):
            _, _, term, trunc, infos[i] = env.step(a)
            if term or trunc:
                infos[i] = env.reset()[1]
    return {"labels": n * steps, "seconds": spent, "labels_per_s": n * steps / spent}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experts", nargs="+", default=list(rotorgym.experts.NAMES))
    parser.add_argument("--scenarios", nargs="+", default=["random"])
    parser.add_argument("--sizes", nargs="+", type=int, default=[1, 64, 1024])
    parser.add_argument("--json", help="write the results here")
    args = parser.parse_args()
    rows = []
    print(f"{'expert':8} {'scenario':8} {'N':>5} {'labels/s':>10} {'x singles':>9}")
    for scenario in args.scenarios:
        for name in args.experts:
            base = singles(name, scenario, 64, STEPS[64])
            for n in args.sizes:
                r = batched(name, scenario, n, STEPS.get(n, max(12, 12 * 1024 // n)))
                r.update(expert=name, scenario=scenario, num_envs=n, ratio=r["labels_per_s"] / base["labels_per_s"])
                r["singles_labels_per_s"] = base["labels_per_s"]
                rows.append(r)
                print(f"{name:8} {scenario:8} {n:5d} {r['labels_per_s']:10.0f} {r['ratio']:9.2f}", flush=True)
    if args.json:
        meta = {"machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores", "steps": STEPS}
        with open(args.json, "w") as f:
            json.dump({"meta": meta, "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
