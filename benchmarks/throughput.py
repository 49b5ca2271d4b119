"""Environment throughput: rotorgym's single env and native vector env, and peer
quadrotor environments measured in the same run when they are installed.

    python benchmarks/throughput.py                 # rotorgym only
    python benchmarks/throughput.py --peer-python /path/to/venv/bin/python

Peers run in a subprocess of ``--peer-python`` (default: this interpreter), so they can
live in their own virtual environment. Figures are env steps per second (and simulated
seconds per wall second); ratios are against the peers measured in this same run.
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=3.0, help="wall time per measurement")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 64, 1024, 4096])
    parser.add_argument("--peer-python", default=sys.executable)
    parser.add_argument("--json", type=Path, default=None, help="also write the results here")
    args = parser.parse_args()

    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    results: dict = {"rotorgym": {}}
    sps = single_env("rotorgym/Hover-v0", args.seconds)
    results["rotorgym"]["single"] = sps
    print(f"rotorgym Hover-v0 single env (gym.make): {sps:12,.0f} steps/s  ({sps * 0.01:9,.0f} sim s/s)")
    sps = single_env("rotorgym/Track-v0", args.seconds, scenario="random")
    results["rotorgym"]["single_track"] = sps
    print(f"rotorgym Track-v0 random single env    : {sps:12,.0f} steps/s")
    for n in args.sizes:
        sps = vector_env("rotorgym/Hover-v0", n, args.seconds)
        results["rotorgym"][f"vector_{n}"] = sps
        print(f"rotorgym Hover-v0 vector env N={n:<5}  : {sps:12,.0f} steps/s  ({sps * 0.01:9,.0f} sim s/s)")
    sps = vector_env("rotorgym/Track-v0", 1024, args.seconds, scenario="random")
    results["rotorgym"]["vector_track_1024"] = sps
    print(f"rotorgym Track-v0 random vector N=1024 : {sps:12,.0f} steps/s")

    peer = peers(args.peer_python, args.sizes, args.seconds)
    results["peers"] = peer
    for name, figures in peer.items():
        for key, value in figures.items():
            ours = results["rotorgym"].get(key)
            ratio = f"  rotorgym / {name} = {ours / value:8.1f}x" if ours else ""
            print(f"{name:<10} {key:<12}: {value:12,.0f} steps/s{ratio}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
