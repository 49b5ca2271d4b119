"""RLlib PPO (new API stack) on rotorgym/Hover-v0, each env runner stepping the native vector env.

RLlib pins gymnasium 1.2.2 and the project's test venv pins 1.4.0, so RLlib lives in a venv
of its own (requirements-train.txt)::

    python3 -m venv /var/tmp/rotorgym-train-venv
    /var/tmp/rotorgym-train-venv/bin/pip install -r requirements-train.txt
    /var/tmp/rotorgym-train-venv/bin/pip install --no-deps dist/rotorgym-*.whl   # maturin build --release

One machine (starts a local Ray cluster of ``--num-cpus`` CPUs by itself)::

    python examples/rllib_ppo.py --runners 2 --envs 64 --iters 40          # learning curve
    python examples/rllib_ppo.py --runners 1 2 --envs 64 --iters 4         # throughput vs runners

Several machines: every machine needs the same venv (same Python, Ray and rotorgym
wheel). Start the head, then join the others to it, then run the script anywhere in the
cluster with ``--address``::

    head$    ray start --head --port=6379 --num-cpus=2
    other$   ray start --address=HEAD:6379 --num-cpus=2       # HEAD = the head's address
    head$    python examples/rllib_ppo.py --address auto --runners 4 --envs 64 --iters 40
    ...
    ray stop                                                  # on every machine afterwards

Each env runner is one Ray actor (``num_cpus_per_env_runner=1``) that builds its own
``rotorgym.HoverVectorEnv`` of ``--envs`` quadrotors through the env creator registered
under the gym id (``tune.register_env``): RLlib re-registers that creator inside every
runner process as the ``vector_entry_point`` of an env it makes with
``gym.make_vec(..., vectorization_mode="vector_entry_point")``, and the creator imports
``rotorgym`` there, so no runner needs to have imported it before. ``--env-config`` (JSON)
passes keywords to the environment (``{"airframe": "cf2x", "action_mode": "ctbr"}``);
``num_chunks`` defaults to 1 (one rapier world per runner, since each runner has one CPU).

Per iteration the script prints the env steps sampled (in the iteration and in all), the
env steps per second of wall time (sampling and learning), the mean return of the episodes
that ended, and the env steps each runner has sampled (counted on the runner by an
``on_sample_end`` callback). Training writes docs/rllib_hover_curve.csv (and .png with
matplotlib); with several ``--runners`` values it instead measures, for each count, the
sampled env steps per second of a plain ``sample()`` on all runners at once and of whole
PPO iterations, and writes docs/rllib_throughput.csv.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import time
from pathlib import Path

import gymnasium as gym

ENV_ID = "rotorgym/Hover-v0"
BY_RUNNER = "rotorgym_env_steps_by_runner"
HERE = Path(__file__).resolve().parent


def make_env(config):
    """Env creator RLlib calls inside each runner: a vector env when it asks for ``num_envs``."""
    import rotorgym  # noqa: F401  (registers the gym ids in this process)

    kwargs = {k: v for k, v in dict(config).items() if k != "num_envs"}
    env_id = kwargs.pop("env_id", ENV_ID)
    if "num_envs" in config:
        kwargs.setdefault("num_chunks", 1)
        return gym.make_vec(
            env_id, num_envs=int(config["num_envs"]), vectorization_mode="vector_entry_point", **kwargs
        )
    kwargs.pop("num_chunks", None)
    return gym.make(env_id, **kwargs)


def count_runner_steps(*, env_runner, metrics_logger, samples, **kwargs):
    """``on_sample_end``: each runner adds the env steps it sampled under its own index."""
    steps = sum(len(episode) for episode in samples)
    metrics_logger.log_value((BY_RUNNER, str(env_runner.worker_index)), steps, reduce="lifetime_sum")


def _where(runner):
    import socket

    import ray

    return runner.worker_index, ray.get_runtime_context().get_node_id(), socket.gethostname(), runner.num_envs


def init_ray(address: str | None = None, num_cpus: int = 2) -> None:
    """Join the cluster at ``address`` (or ``"auto"``), else start a local one of ``num_cpus``."""
    import ray

    if __name__ != "__main__":
        # Imported (e.g. by the tests): ship this module's functions to the runners by value,
        # as Ray does for a script's own functions.
        ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    if ray.is_initialized():
        return
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # no usage report from this example
    if address:
        ray.init(address=address)
    else:
        ray.init(num_cpus=num_cpus, include_dashboard=False)


def build_config(
    runners: int = 2,
    envs: int = 64,
    train_batch: int = 8192,
    minibatch: int = 256,
    epochs: int = 10,
    lr: float = 5e-4,
    seed: int | None = 0,
    env_config: dict | None = None,
):
    """PPO config with ``runners`` env runners of ``envs`` native envs each."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig
    from ray.tune.registry import register_env

    register_env(ENV_ID, make_env)
    config = (
        PPOConfig()
        .environment(ENV_ID, env_config=dict(env_config or {}))
        .env_runners(
            num_env_runners=runners,
            num_envs_per_env_runner=envs,
            gym_env_vectorize_mode="vector_entry_point",
            num_cpus_per_env_runner=1,
            rollout_fragment_length="auto",
        )
        .learners(num_learners=0)
        .training(
            train_batch_size_per_learner=train_batch,
            minibatch_size=minibatch,
            num_epochs=epochs,
            lr=lr,
            gamma=0.99,
            lambda_=0.95,
            clip_param=0.2,
            use_kl_loss=False,
            vf_clip_param=1e4,
            entropy_coeff=0.0,
            grad_clip=0.5,
        )
        .rl_module(
            model_config=DefaultModelConfig(fcnet_hiddens=[64, 64], fcnet_activation="tanh", vf_share_layers=False)
        )
        .callbacks(on_sample_end=count_runner_steps)
    )
    if seed is not None:
        config = config.debugging(seed=seed)
    return config


def summarize(result: dict) -> dict:
    """The figures printed per iteration, from one ``algo.train()`` result."""
    runners = result.get("env_runners", {})
    steps = float(runners.get("num_env_steps_sampled", 0))
    seconds = float(result.get("time_this_iter_s", float("nan")))
    return {
        "iteration": int(result["training_iteration"]),
        "env_steps": steps,
        "env_steps_total": float(result.get("num_env_steps_sampled_lifetime", runners.get("num_env_steps_sampled_lifetime", 0))),
        "seconds": seconds,
        "env_steps_per_s": steps / seconds if seconds > 0 else float("nan"),
        "episode_return_mean": float(runners.get("episode_return_mean", float("nan"))),
        "episode_len_mean": float(runners.get("episode_len_mean", float("nan"))),
        "by_runner": {int(k): float(v) for k, v in runners.get(BY_RUNNER, {}).items()},
    }


def print_row(row: dict) -> None:
    by_runner = " ".join(f"{k}:{v:.0f}" for k, v in sorted(row["by_runner"].items()))
    print(
        f"iter {row['iteration']:3d}  sampled {row['env_steps']:6.0f} (total {row['env_steps_total']:8.0f})  "
        f"{row['env_steps_per_s']:7.0f} env steps/s  return {row['episode_return_mean']:7.1f}  "
        f"len {row['episode_len_mean']:5.1f}  by runner [{by_runner}]",
        flush=True,
    )


def train(args) -> None:
    config = build_config(
        args.runners[0], args.envs, args.train_batch, args.minibatch, args.epochs, args.lr, args.seed, args.env_config
    )
    algo = config.build_algo()
    for index, node, host, num_envs in sorted(algo.env_runner_group.foreach_env_runner(_where, local_env_runner=False)):
        print(f"env runner {index}: {num_envs} native envs on node {node[:12]} ({host})", flush=True)
    rows = []
    start = time.time()
    try:
        for _ in range(args.iters):
            row = summarize(algo.train())
            row["wall_s"] = time.time() - start
            print_row(row)
            rows.append(row)
    finally:
        algo.stop()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{args.name}.csv"
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["iteration", "env_steps_total", "wall_s", "env_steps_per_s", "episode_return_mean", "episode_len_mean"])
        for r in rows:
            w.writerow([r["iteration"], int(r["env_steps_total"]), f"{r['wall_s']:.1f}", f"{r['env_steps_per_s']:.0f}",
                        f"{r['episode_return_mean']:.2f}", f"{r['episode_len_mean']:.1f}"])
    print(f"wrote {path}")
    plot_curve(rows, out / f"{args.name}.png", args)


def plot_curve(rows, path: Path, args) -> None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot([r["env_steps_total"] for r in rows], [r["episode_return_mean"] for r in rows], marker=".")
    ax.set_xlabel("env steps sampled")
    ax.set_ylabel("mean episode return (training)")
    ax.set_title(f"RLlib PPO on {ENV_ID}: {args.runners[0]} runners x {args.envs} native envs")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


def time_sample(algo, steps_per_runner: int) -> tuple[float, float]:
    """Wall time of one ``sample()`` of ``steps_per_runner`` steps on all runners at once."""
    group = algo.env_runner_group
    t0 = time.perf_counter()
    counts = group.foreach_env_runner(
        lambda r: sum(len(e) for e in r.sample(num_timesteps=steps_per_runner, random_actions=False)),
        local_env_runner=False,
    )
    return float(sum(counts)), time.perf_counter() - t0


def throughput(args) -> None:
    rows = []
    for k in args.runners:
        config = build_config(k, args.envs, args.train_batch, args.minibatch, args.epochs, args.lr, args.seed, args.env_config)
        algo = config.build_algo()
        try:
            algo.train()  # warm-up: actors up, first weights synced
            it_steps = it_seconds = 0.0
            for _ in range(args.iters):
                r = summarize(algo.train())
                it_steps, it_seconds = it_steps + r["env_steps"], it_seconds + r["seconds"]
            # After the iterations: these samples would otherwise count in the next result.
            steps = seconds = 0.0
            for _ in range(args.sample_repeats):
                n, dt = time_sample(algo, args.sample_steps)
                steps, seconds = steps + n, seconds + dt
            sample_rate = steps / seconds
            row = {
                "runners": k,
                "envs_per_runner": args.envs,
                "sample_env_steps_per_s": sample_rate,
                "ppo_iter_env_steps_per_s": it_steps / it_seconds,
                "ppo_iterations": args.iters,
                "sample_calls": args.sample_repeats,
                "load_1min": os.getloadavg()[0],
            }
        finally:
            algo.stop()
        print(
            f"runners {k}: sample() {row['sample_env_steps_per_s']:.0f} env steps/s, "
            f"PPO iterations {row['ppo_iter_env_steps_per_s']:.0f} env steps/s (load {row['load_1min']:.2f})",
            flush=True,
        )
        rows.append(row)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "rllib_throughput.csv"
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(list(rows[0]))
        for r in rows:
            w.writerow([f"{v:.2f}" if isinstance(v, float) else v for v in r.values()])
    print(f"wrote {path}")


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--runners", type=int, nargs="+", default=[2], help="env runners; several values: throughput sweep")
    p.add_argument("--envs", type=int, default=64, help="native envs per runner")
    p.add_argument("--iters", type=int, default=40, help="training iterations (per runner count when sweeping)")
    p.add_argument("--train-batch", type=int, default=8192)
    p.add_argument("--minibatch", type=int, default=256)
    p.add_argument("--epochs", type=int, default=10)
    p.add_argument("--lr", type=float, default=5e-4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--sample-steps", type=int, default=4096, help="steps per runner per timed sample() (sweep)")
    p.add_argument("--sample-repeats", type=int, default=10, help="timed sample() calls per runner count (sweep)")
    p.add_argument("--env-config", type=json.loads, default={}, help="JSON keywords for the environment")
    p.add_argument("--address", default=None, help="join this Ray cluster (HEAD:6379 or auto)")
    p.add_argument("--num-cpus", type=int, default=2, help="CPUs of the local cluster (without --address)")
    p.add_argument("--throughput", action="store_true", help="sweep even for a single --runners value")
    p.add_argument("--out", default=str(HERE.parent / "docs"))
    p.add_argument("--name", default="rllib_hover_curve")
    args = p.parse_args(argv)
    init_ray(args.address, args.num_cpus)
    if len(args.runners) > 1 or args.throughput:
        throughput(args)
    else:
        train(args)


if __name__ == "__main__":
    main()
