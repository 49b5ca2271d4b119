"""Environment throughput: rotorgym's single env and native vector env, and peer
quadrotor environments measured in the same run when they are installed.

    python benchmarks/throughput.py                 # rotorgym only
    python benchmarks/throughput.py --peer-python /path/to/venv/bin/python

Peers run in a subprocess of ``--peer-python`` (default: this interpreter), so they can
live in their own virtual environment. Figures are env steps per second (and simulated
seconds per wall second); ratios are against the peers measured in this same run. The
physics ceiling (the rapier worlds alone, ``examples/physics_ceiling.rs``, built with cargo)
is measured in the same run too.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

# numpy's OpenBLAS worker threads spin after use and steal a core from the environment's
# own threads; no environment here uses BLAS, so keep OpenBLAS single-threaded.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import rotorgym  # noqa: E402, F401

HERE = Path(__file__).parent


#: The thesis plant's hover action (m g / 4 of f_max, normalized).
THESIS_HOVER = 2 * 0.482 * 9.81 / 4 / 2.5 - 1


def _actions(rng, shape, hover):
    # Near-hover thrust with noise, like an exploring policy; crashes autoreset.
    return (hover + 0.05 * rng.standard_normal(shape)).astype(np.float32)


def single_env(env_id: str, seconds: float, hover: float = THESIS_HOVER, **kwargs) -> float:
    env = gym.make(env_id, **kwargs)
    rng = np.random.default_rng(0)
    actions = _actions(rng, (4096, 4), hover)
    env.reset(seed=0)
    n, k = 0, 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(1000):
            _, _, term, trunc, _ = env.step(actions[k & 4095])
            k += 1
            if term or trunc:
                env.reset()
        n += 1000
    return n / (time.perf_counter() - start)


def vector_env(env_id: str, num_envs: int, seconds: float, hover: float = THESIS_HOVER, **kwargs) -> float:
    env = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
    rng = np.random.default_rng(0)
    actions = [_actions(rng, (num_envs, 4), hover) for _ in range(8)]
    env.reset(seed=0)
    steps = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for k in range(8):
            env.step(actions[k])
        steps += 8
    return steps * num_envs / (time.perf_counter() - start)


def peers(python: str, sizes: list[int], seconds: float) -> dict:
    script = HERE / "peer_envs.py"
    try:
        out = subprocess.run(
            [python, str(script), "--sizes", *map(str, sizes), "--seconds", str(seconds)],
            capture_output=True, text=True, timeout=1800, check=False,
        )
    except (OSError, subprocess.TimeoutExpired) as e:
        print(f"(peers not run: {e})")
        return {}
    if out.returncode != 0:
        print(f"(peers failed: {out.stderr.strip().splitlines()[-1:] or out.returncode})")
        return {}
    return json.loads(out.stdout.strip().splitlines()[-1])


def build_physics_ceiling() -> Path | None:
    """Builds examples/physics_ceiling.rs with cargo; its binary, or None if it cannot."""
    root = HERE.parent
    try:
        subprocess.run(
            ["cargo", "build", "--release", "--quiet", "--example", "physics_ceiling"],
            cwd=root, check=True, capture_output=True, timeout=1800,
        )
    except (OSError, subprocess.SubprocessError) as e:
        print(f"(physics ceiling not measured: {e})")
        return None
    target = Path(os.environ.get("CARGO_TARGET_DIR", root / "target"))
    return target / "release" / "examples" / "physics_ceiling"


def physics_ceiling(binary: Path, n: int, seconds: float) -> float:
    """Body steps/s of N bodies' rapier worlds alone: the bound that no env step with a
    rapier plant can pass, measured in this run."""
    env = dict(os.environ, SIZES=str(n), MEASURE_SECONDS=str(seconds))
    out = subprocess.run([str(binary)], env=env, capture_output=True, text=True, check=True).stdout
    return float(out.split()[1])


#: Figure name prefix per task: Hover-v0 against crazyflow's DroneReachPos-v0, Track-v0
#: `random` against its DroneFigureEightTrajectory-v0 (see peer_envs.py).
TASKS = {"vector_": ("rotorgym/Hover-v0", {}), "track_": ("rotorgym/Track-v0", {"scenario": "random"})}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=3.0, help="wall time per measurement")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 64, 1024, 4096, 16384])
    parser.add_argument("--peer-python", default=sys.executable)
    parser.add_argument("--json", type=Path, default=None, help="also write the results here")
    args = parser.parse_args()

    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    ours: dict = {}
    # Peers first, in their own process: nothing of ours is loaded or running meanwhile.
    peer = peers(args.peer_python, args.sizes, args.seconds)
    ours["single"] = single_env("rotorgym/Hover-v0", args.seconds)
    ours["track_single"] = single_env("rotorgym/Track-v0", args.seconds, scenario="random")
    # Each N's physics ceiling is measured right after that N's env figures, so that the
    # ratio between them sees the same state of this (shared, noisy) machine.
    ceiling_binary = build_physics_ceiling()
    for n in args.sizes:
        for prefix, (env_id, kwargs) in TASKS.items():
            ours[f"{prefix}{n}"] = vector_env(env_id, n, args.seconds, **kwargs)
        if ceiling_binary is not None:
            ours[f"ceiling_{n}"] = physics_ceiling(ceiling_binary, n, args.seconds)
    results = {"rotorgym": ours, "peers": peer}
    names = ["single", "track_single"] + [f"{p}{n}" for p in TASKS for n in args.sizes]
    header = f"{'figure':<14}{'rotorgym':>14}" + "".join(f"{name:>14}{'ratio':>9}" for name in peer)
    print(header)
    for key in names:
        row = f"{key:<14}{ours[key]:>14,.0f}"
        for figures in peer.values():
            value = figures.get(key)
            row += f"{value:>14,.0f}{ours[key] / value:>8.2f}x" if value else f"{'':>14}{'':>9}"
        print(row)
    per_env = {p: [1e9 / ours[f"{p}{n}"] for n in args.sizes] for p in TASKS}
    for p, costs in per_env.items():
        print(f"{p}: ns per env step (both cores) at N = {args.sizes}: " + ", ".join(f"{c:.0f}" for c in costs))
    for p in TASKS:
        ratios = [ours[f"ceiling_{n}"] / ours[f"{p}{n}"] for n in args.sizes if f"ceiling_{n}" in ours]
        if ratios:
            print(f"{p}: physics ceiling / env throughput at N = {args.sizes}: " + ", ".join(f"{r:.2f}" for r in ratios))
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
