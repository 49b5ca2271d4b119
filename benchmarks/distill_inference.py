"""The distilled student's inference time against the NMPC teacher's solve time, same run.

    python benchmarks/distill_inference.py --student distill_student.pt --json docs/distill_inference_quiet.json

The student (saved by ``examples/distill.py --out``) runs as ``rotorgym.policies.MlpPolicy``
(the MLP in Rust) and as its numpy form on one observation, and as an ``MlpPolicy`` batch
and a torch batch of 1024; the teacher's solve times come from
``rotorgym.rollout`` on the four thesis scenarios (clarabel, seed 0). Three repetitions.
Needs torch (the trainers' venv).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

import rotorgym

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--student", type=Path, required=True)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    sys.path.insert(0, str(EXAMPLES))
    spec = importlib.util.spec_from_file_location("distill", EXAMPLES / "distill.py")
    distill = importlib.util.module_from_spec(spec)
    sys.modules["distill"] = distill
    spec.loader.exec_module(distill)
    torch.set_num_threads(1)
    student = distill.load_student(args.student)
    policy = distill.native_policy(student)
    numpy_policy = distill.numpy_policy(student)
    obs, _ = gym.make("rotorgym/Track-v0", scenario="smooth").reset(seed=0)
    out: dict = {"repetitions": []}
    for _ in range(3):
        one = distill.time_one_obs(policy, obs)
        numpy_one = distill.time_one_obs(numpy_policy, obs)
        solves = np.concatenate(
            [rotorgym.rollout(s, "nmpc", 0).solve_time for s in ("smooth", "helix", "lines", "spiral")]
        )
        row = {
            "student_mean_us": 1e6 * one["mean_s"],
            "student_median_us": 1e6 * one["median_s"],
            "student_numpy_mean_us": 1e6 * numpy_one["mean_s"],
            "student_numpy_median_us": 1e6 * numpy_one["median_s"],
            "nmpc_mean_us": 1e6 * float(solves.mean()),
            "nmpc_median_us": 1e6 * float(np.median(solves)),
        }
        out["repetitions"].append(row)
        print(
            f"student {row['student_mean_us']:.1f} / {row['student_median_us']:.1f} us, NMPC "
            f"{row['nmpc_mean_us']:.0f} / {row['nmpc_median_us']:.0f} us (mean / median): "
            f"{row['nmpc_mean_us'] / row['student_mean_us']:.1f}x / {row['nmpc_median_us'] / row['student_median_us']:.1f}x "
            f"(numpy forward {row['student_numpy_median_us']:.1f} us median)",
            flush=True,
        )
    out["native_batch_per_obs_us"] = 1e6 * distill.time_native_batch(policy, obs)["per_obs_s"]
    print(f"MlpPolicy batch of 1024: {out['native_batch_per_obs_us']:.2f} us per observation")
    out["torch_batch_per_obs_us"] = 1e6 * distill.time_torch_batch(student, obs)["per_obs_s"]
    print(f"torch batch of 1024: {out['torch_batch_per_obs_us']:.2f} us per observation")
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
