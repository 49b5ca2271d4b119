"""Expert labels per second: the batched experts (Rust, all cores) against single experts.

For every expert, scenario and batch size N, a native vector env of N ``Track-v0`` envs
flies the expert's own actions from reset and the time spent inside the expert's calls over
the first ``STEPS`` steps (after ``WARMUP`` untimed ones) is counted, so every N labels the
same stretch of its episodes (N = 1 repeats it over ``SINGLE_EPISODES`` seeds). The
baseline, measured in the same run on the same stretch, is 64 single experts on 64 single
envs called one by one from Python (the only way before batched experts).

    python benchmarks/expert_labels.py                       # random references, N = 1, 64, 1024
    python benchmarks/expert_labels.py --scenarios random smooth helix lines spiral
    python benchmarks/expert_labels.py --qp-solver active_set --json docs/expert_labels_active_set.json
    python benchmarks/expert_labels.py --airframe cf2x --action-mode ctbr --experts nmpc sdre --sizes 1024

``--airframe`` and ``--action-mode`` (and ``--env KEY=VALUE``) set the envs' plant; on the
Crazyflie (motor lag 0.15 s) the experts plan with the 16-state lag-augmented models and take
the measured rotor speeds each step.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import gymnasium as gym
import rotorgym
from rotorgym.cli import env_keyword, merged_env_kwargs

#: Untimed steps from reset, then timed steps: the first second of every episode (Ts = 10 ms),
#: its start transient included.
WARMUP, STEPS = 0, 100
#: Episodes (seeds) the N = 1 figure is averaged over.
SINGLE_EPISODES = 16


#: Environment keywords of every env (``--airframe``, ``--action-mode``, ``--env``).
ENV_KWARGS: dict = {}


def batched(name: str, scenario: str, n: int, seed: int = 0, **options) -> tuple[int, float]:
    """(labels, seconds inside the batched expert) over the timed stretch."""
    venv = gym.make_vec("rotorgym/Track-v0", n, vectorization_mode="vector_entry_point", scenario=scenario,
                        **ENV_KWARGS)
    expert = rotorgym.experts.make(name, venv, **options)
    obs, info = venv.reset(seed=seed)
    spent = 0.0
    for k in range(WARMUP + STEPS):
        t0 = time.perf_counter()
        actions = expert(obs, info)
        if k >= WARMUP:
            spent += time.perf_counter() - t0
        obs, _, _, _, info = venv.step(actions)
    venv.close()
    return n * STEPS, spent


def singles(name: str, scenario: str, n: int, seed: int = 0, **options) -> tuple[int, float]:
    """(labels, seconds inside n single experts called from Python) over the same stretch."""
    envs = [gym.make("rotorgym/Track-v0", scenario=scenario, **ENV_KWARGS) for _ in range(n)]
    experts = [rotorgym.experts.make(name, env, **options) for env in envs]
    infos = [env.reset(seed=seed + i)[1] for i, env in enumerate(envs)]
    spent = 0.0
    for k in range(WARMUP + STEPS):
        t0 = time.perf_counter()
        actions = [e(None, info) for e, info in zip(experts, infos)]
        if k >= WARMUP:
            spent += time.perf_counter() - t0
        for i, (env, a) in enumerate(zip(envs, actions)):
            _, _, term, trunc, infos[i] = env.step(a)
            if term or trunc:
                infos[i] = env.reset()[1]
    return n * STEPS, spent


def labels_per_second(name: str, scenario: str, n: int, **options) -> float:
    if n == 1:
        runs = [batched(name, scenario, 1, seed, **options) for seed in range(SINGLE_EPISODES)]
        return sum(r[0] for r in runs) / sum(r[1] for r in runs)
    labels, seconds = batched(name, scenario, n, **options)
    return labels / seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experts", nargs="+", default=list(rotorgym.experts.NAMES))
    parser.add_argument("--scenarios", nargs="+", default=["random"])
    parser.add_argument("--sizes", nargs="+", type=int, default=[1, 64, 1024])
    parser.add_argument("--qp-solver", choices=["clarabel", "active_set"], default="clarabel",
                        help="the MPCs' QP solver (expert option qp_solver; SDRE has none)")
    parser.add_argument("--airframe", default=None, help="airframe preset (default thesis)")
    parser.add_argument("--action-mode", default=None, choices=["motor", "ctbr", "attitude"],
                        help="action mode (default motor)")
    parser.add_argument("--env", nargs="+", type=env_keyword, default=[], metavar="KEY=VALUE",
                        help="further environment keywords (values as JSON or plain strings)")
    parser.add_argument("--json", help="write the results here")
    args = parser.parse_args()
    ENV_KWARGS.update(merged_env_kwargs({}, args.env, args.airframe, args.action_mode))
    rows = []
    print(f"Track-v0 {ENV_KWARGS or '(defaults)'}; {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}")
    print(f"{'expert':8} {'scenario':8} {'N':>5} {'labels/s':>10} {'x singles':>9}")
    for scenario in args.scenarios:
        for name in args.experts:
            options = {} if name == "sdre" else {"qp_solver": args.qp_solver}
            labels, seconds = singles(name, scenario, 64, **options)
            base = labels / seconds
            for n in args.sizes:
                rate = labels_per_second(name, scenario, n, **options)
                rows.append(
                    {
                        "expert": name,
                        "scenario": scenario,
                        "airframe": ENV_KWARGS.get("airframe", "thesis"),
                        "action_mode": ENV_KWARGS.get("action_mode", "motor"),
                        "qp_solver": options.get("qp_solver"),
                        "num_envs": n,
                        "labels_per_s": rate,
                        "singles_labels_per_s": base,
                        "ratio": rate / base,
                    }
                )
                print(f"{name:8} {scenario:8} {n:5d} {rate:10.0f} {rate / base:9.2f}", flush=True)
    if args.json:
        meta = {
            "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
            "warmup_steps": WARMUP,
            "timed_steps": STEPS,
            "single_episodes": SINGLE_EPISODES,
            "env_kwargs": ENV_KWARGS,
        }
        with open(args.json, "w") as f:
            json.dump({"meta": meta, "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
