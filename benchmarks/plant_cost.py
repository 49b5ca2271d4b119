"""What the realism features cost: env steps per second of the default plant against the
same plant in a baseline build (before/after), and of everything on (cf2x, ctbr, motor lag,
rotor drag, ground effect, turbulence, randomization) against the default, all measured in
one run and interleaved (A, B, A, B, ...) so that a shared machine's noise hits both alike.

    python benchmarks/plant_cost.py                                  # default vs everything on
    python benchmarks/plant_cost.py --baseline-python /old/venv/bin/python   # and before/after

The baseline interpreter must have a rotorgym build installed; it only runs the default
plant (older builds know no other keyword).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import rotorgym  # noqa: E402, F401

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from throughput import single_env, vector_env  # noqa: E402

EVERYTHING = {
    "airframe": "cf2x",
    "action_mode": "ctbr",
    "rotor_drag": 0.01,
    "body_drag": 0.001,
    "ground_effect": True,
    "wind": [1.0, 0.5, 0.0],
    "turbulence": 0.3,
    "randomize": {"mass": 0.2, "inertia": 0.2, "f_max": 0.2, "motor_time_constant": [0.1, 0.2]},
}


def measure(kind: str, kwargs: dict, seconds: float, hover: float) -> float:
    """Env steps per second of Hover-v0: ``single`` through gym.make or ``vector_<N>``."""
    if kind == "single":
        return single_env("rotorgym/Hover-v0", seconds, hover=hover, **kwargs)
    return vector_env("rotorgym/Hover-v0", int(kind.split("_")[1]), seconds, hover=hover, **kwargs)


def hover_action(kwargs: dict) -> float:
    """The normalized action near hover for these keywords (motor thrust or collective)."""
    preset = rotorgym.AIRFRAMES[kwargs.get("airframe", "thesis")]["parameters"] if hasattr(rotorgym, "AIRFRAMES") else None
    if preset is None:
        return 2 * 0.482 * 9.81 / 4 / 2.5 - 1
    return 2 * preset["mass"] * 9.81 / 4 / preset["f_max"] - 1


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--rounds", type=int, default=3, help="interleaved repetitions")
    parser.add_argument("--kinds", nargs="+", default=["single", "vector_1024"])
    parser.add_argument("--baseline-python", default=None)
    parser.add_argument("--child", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(measure(args.child, {}, args.seconds, hover_action({}))))
        return
    results: dict[str, dict[str, list[float]]] = {}
    for _ in range(args.rounds):
        for kind in args.kinds:
            row = results.setdefault(kind, {"default": [], "everything": [], "baseline": []})
            row["default"].append(measure(kind, {}, args.seconds, hover_action({})))
            row["everything"].append(measure(kind, EVERYTHING, args.seconds, hover_action(EVERYTHING)))
            if args.baseline_python:
                out = subprocess.run(
                    [args.baseline_python, __file__, "--child", kind, "--seconds", str(args.seconds)],
                    capture_output=True, text=True, check=True,
                )
                row["baseline"].append(json.loads(out.stdout.strip().splitlines()[-1]))
    print(f"machine: {os.cpu_count()} cores, Python {sys.version.split()[0]}; median of {args.rounds} interleaved rounds")
    for kind, row in results.items():
        med = {k: float(np.median(v)) for k, v in row.items() if v}
        line = f"{kind:<12} default {med['default']:12,.0f} steps/s   everything on {med['everything']:12,.0f} ({med['everything'] / med['default']:.2f}x)"
        if "baseline" in med:
            line += f"   baseline build {med['baseline']:12,.0f} (default / baseline {med['default'] / med['baseline']:.3f})"
        print(line)


if __name__ == "__main__":
    main()
