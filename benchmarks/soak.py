"""Soak: does rotorgym hold for hours? Resident memory over long runs.

    python benchmarks/soak.py                       # all three, full length
    python benchmarks/soak.py --vector-steps 1e6    # shorter

1. the native vector env, N = 1024, random actions with autoresets, 10^7 env steps;
2. 10^6 env steps through gymnasium's AsyncVectorEnv with 2 worker processes;
3. a recording vector env (render_mode="rerun", one recorded env) over 10,000 episodes,
   with and without rerun's chunk manifest (`rrd_manifest`).

Resident memory (RSS, of this process and, for AsyncVectorEnv, of its workers) is sampled
through the run; growth is reported against the value after a warm-up (the first 10 % of
the run), as is the size of the recording, and the machine's 1-minute load average at the
start and the end of each run (this is a 2-core machine; other work on it shows there).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import rotorgym  # noqa: E402, F401


def rss_mib(pid: int | None = None) -> float:
    """Resident set size of a process (this one by default), MiB."""
    with open(f"/proc/{pid or os.getpid()}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def growth(samples: list[float]) -> tuple[float, float, float]:
    """(after warm-up, at the end, relative growth) of an RSS series."""
    warm = samples[max(1, len(samples) // 10)]
    return warm, samples[-1], samples[-1] / warm - 1


def random_steps(env, num_envs: int, steps: int, rss) -> tuple[int, list[float], float]:
    """Steps the reset vector env `env` of `num_envs` envs with uniform random actions for
    about `steps` env steps, sampling `rss()` about 100 times and at the end: (batches
    stepped, the samples, the start time)."""
    rng = np.random.default_rng(0)
    batches = max(1, steps // num_envs)
    samples, start = [], time.perf_counter()
    for k in range(batches):
        env.step(rng.uniform(-1, 1, size=(num_envs, 4)).astype(np.float32))
        if k % max(1, batches // 100) == 0:
            samples.append(rss())
    samples.append(rss())
    return batches, samples, start


def stepped_result(env_steps: int, samples: list[float], start: float) -> dict:
    """The results of a run of `env_steps` env steps begun at `start`, with its RSS samples."""
    warm, end, rel = growth(samples)
    return {"env_steps": env_steps, "seconds": time.perf_counter() - start,
            "rss_warm_mib": warm, "rss_end_mib": end, "growth": rel}


def vector_soak(steps: int, num_envs: int = 1024) -> dict:
    env = gym.make_vec("rotorgym/Hover-v0", num_envs=num_envs, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    batches, samples, start = random_steps(env, num_envs, steps, rss_mib)
    return stepped_result(batches * num_envs, samples, start)


def async_soak(steps: int, workers: int = 2) -> dict:
    env = gym.make_vec("rotorgym/Hover-v0", num_envs=workers, vectorization_mode="async")
    env.reset(seed=0)
    pids = [p.pid for p in env.processes]
    batches, samples, start = random_steps(env, workers, steps, lambda: rss_mib() + sum(rss_mib(p) for p in pids))
    env.close()
    return stepped_result(batches * workers, samples, start)


def recording_soak(episodes: int, num_envs: int = 16, manifest: bool = True) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "soak.rrd"
        env = gym.make_vec("rotorgym/Hover-v0", num_envs=num_envs, vectorization_mode="vector_entry_point",
                           render_mode="rerun", record_envs=[0], rrd_path=path, rrd_manifest=manifest)
        env.reset(seed=0)
        rng = np.random.default_rng(0)
        ended, samples, start = 0, [], time.perf_counter()
        while ended < episodes:
            # Mostly low thrust: episodes end quickly (crash), so 1,000 of them take little time.
            a = rng.uniform(-1, -0.2, size=(num_envs, 4)).astype(np.float32)
            _, _, term, trunc, _ = env.step(a)
            if term[0] or trunc[0]:
                ended += 1
                if ended % 10 == 0:
                    samples.append(rss_mib())
        env.close()
        size = path.stat().st_size
    warm, end, rel = growth(samples)
    return {"episodes": ended, "seconds": time.perf_counter() - start, "file_mib": size / 2**20,
            "file_kib_per_episode": size / 1024 / ended, "rss_warm_mib": warm, "rss_end_mib": end, "growth": rel}


def with_load(run, *args, **kwargs) -> dict:
    """``run(*args, **kwargs)``'s results with the 1-minute load average before and after."""
    start = os.getloadavg()[0]
    result = run(*args, **kwargs)
    return {**result, "load_1min_start": start, "load_1min_end": os.getloadavg()[0]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--vector-steps", type=float, default=1e7)
    parser.add_argument("--async-steps", type=float, default=1e6)
    parser.add_argument("--episodes", type=int, default=10000)
    parser.add_argument("--json", type=Path, default=None, help="results file (updated in place)")
    parser.add_argument("--only", nargs="+", choices=["vector", "async", "recording"],
                        default=["vector", "async", "recording"])
    args = parser.parse_args()
    results = json.loads(args.json.read_text()) if args.json and args.json.exists() else {}
    if "vector" in args.only:
        results["vector"] = with_load(vector_soak, int(args.vector_steps))
        print(f"vector env N=1024: {results['vector']}", flush=True)
    if "async" in args.only:
        results["async"] = with_load(async_soak, int(args.async_steps))
        print(f"AsyncVectorEnv, 2 workers: {results['async']}", flush=True)
    if "recording" in args.only and rotorgym._native.RERUN:
        results["recording"] = with_load(recording_soak, args.episodes)
        print(f"recording vector env: {results['recording']}", flush=True)
        results["recording_no_manifest"] = with_load(recording_soak, args.episodes, manifest=False)
        print(f"recording vector env, rrd_manifest=False: {results['recording_no_manifest']}", flush=True)
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
