"""Where a batch step's time goes: instructions per environment step, by part, counted by
callgrind (valgrind) on one thread. Instruction counts do not depend on what else the
machine runs, so two builds can be compared on a shared machine.

    python benchmarks/step_profile.py              # Hover-v0 and Track-v0 `random`, N = 1024
    python benchmarks/step_profile.py --num-envs 4096 --tasks random

It runs ``examples/batch_timing.rs`` under callgrind twice (20 and 60 steps of the whole
batch) and reports the difference per env step, so set-up and reset costs drop out.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: (label, function whose inclusive cost is the part). Inclusive costs nest: rapier's step
#: and the rotor forces are inside the physics step; the reference is inside bookkeeping
#: and the observation.
PARTS = [
    ("whole batch step (per env)", "rotorgym::env::batch::Chunk::step"),
    ("  physics step", "rotorgym::physics::world::QuadWorld::step_commands"),
    ("    rapier (PhysicsWorld::step)", "rapier3d_f64::pipeline::physics_world::PhysicsWorld::step"),
    ("    rotor forces and inner loops", "rotorgym::physics::world::QuadWorld::apply_rotor_forces"),
    ("  body readings (state, Euler angles)", "rotorgym::physics::world::QuadWorld::reading"),
    ("  episode bookkeeping (reference, reward, termination)", "rotorgym::env::episode::Episode::finish_step"),
    ("  observation (incl. the 4-point preview)", "rotorgym::env::episode::Episode::observe"),
    ("  output rows", "rotorgym::env::batch::ChunkOutput::write"),
]


def target_dir() -> Path:
    return Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))


def callgrind(task: str, num_envs: int, batch_steps: int, out: Path) -> dict[str, int]:
    env = dict(os.environ, RAYON_NUM_THREADS="1", SIZES=str(num_envs), TOTAL_STEPS=str(batch_steps * num_envs))
    binary = target_dir() / "release" / "examples" / "batch_timing"
    subprocess.run(
        ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(binary), task],
        env=env, check=True, capture_output=True,
    )
    text = subprocess.run(
        ["callgrind_annotate", "--inclusive=yes", str(out)], check=True, capture_output=True, text=True
    ).stdout
    costs: dict[str, int] = {}
    for line in text.splitlines():
        m = re.match(r"\s*([\d,]+) \([\s\d.]+%\)\s+(.*)", line)
        if not m:
            continue
        value = int(m.group(1).replace(",", ""))
        name = m.group(2)
        for _, function in PARTS:
            # callgrind_annotate lists a function once per source file it spans; the
            # entry with the binary in brackets is the function's own total.
            if name.endswith("]") and f":{function} [" in name:
                costs[function] = max(costs.get(function, 0), value)
    return costs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--num-envs", type=int, default=1024)
    parser.add_argument("--tasks", nargs="+", default=["hover", "random"])
    args = parser.parse_args()
    subprocess.run(["cargo", "build", "--release", "--example", "batch_timing"], cwd=ROOT, check=True)
    print(f"instructions per env step, N = {args.num_envs}, one thread (callgrind)")
    print(f"{'part':<58}" + "".join(f"{task:>12}" for task in args.tasks))
    table: dict[str, list[float]] = {label: [] for label, _ in PARTS}
    with tempfile.TemporaryDirectory() as tmp:
        for task in args.tasks:
            short = callgrind(task, args.num_envs, 20, Path(tmp) / f"{task}.20")
            long = callgrind(task, args.num_envs, 60, Path(tmp) / f"{task}.60")
            for label, function in PARTS:
                table[label].append((long.get(function, 0) - short.get(function, 0)) / (40 * args.num_envs))
    for label, values in table.items():
        print(f"{label:<58}" + "".join(f"{v:>12,.0f}" for v in values))
    rapier = table[PARTS[2][0]]
    whole = table[PARTS[0][0]]
    print(f"{'whole step / rapier':<58}" + "".join(f"{w / r:>12.2f}" for w, r in zip(whole, rapier)))


if __name__ == "__main__":
    sys.exit(main())
