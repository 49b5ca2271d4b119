"""Train Stable-Baselines3 PPO (default hyper-parameters) on rotorgym/Hover-v0.

    pip install -e '.[examples]'   # stable-baselines3, matplotlib
    python examples/train_ppo.py --steps 150000 --seed 0 --out runs/seed0
    python examples/train_ppo.py --plot runs/seed0 runs/seed1 runs/seed2 --out docs
    # A Crazyflie on rate commands with its motor lag and a randomized plant:
    python examples/train_ppo.py --steps 1000000 --name ppo_cf2x_ctbr_curve --out runs/cf2x \
        --env-kwargs '{"airframe": "cf2x", "action_mode": "ctbr",
                       "randomize": {"mass": 0.2, "inertia": 0.2, "f_max": 0.2}}'

Every ``--eval-every`` steps the current policy flies ``--eval-episodes`` deterministic
episodes on fresh seeds; the script prints and saves (docs/ppo_hover_curve.csv and .png)
the mean return and the crash rate against training steps. ``--plot DIR ...`` merges the
curves of several runs (one per seed) into docs/ppo_hover_curve.{csv,png}. ``--env-kwargs``
(JSON) configures both the training and the evaluation environments; ``--name`` names the
curve files.
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback

import rotorgym  # noqa: F401


ENV_KWARGS: dict = {}
NAME = "ppo_hover_curve"


def evaluate(model, episodes: int, seed: int) -> tuple[float, float, float]:
    env = gym.make("rotorgym/Hover-v0", **ENV_KWARGS)
    returns, crashes, final_errors = [], 0, []
    for k in range(episodes):
        obs, info = env.reset(seed=seed + k)
        total, done = 0.0, False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, info = env.step(action)
            total += reward
            done = terminated or truncated
        crashes += int(terminated)
        returns.append(total)
        final_errors.append(float(np.linalg.norm(info["state"][:3] - info["reference"])))
    return float(np.mean(returns)), crashes / episodes, float(np.median(final_errors))


class Curve(BaseCallback):
    def __init__(self, every: int, episodes: int):
        super().__init__()
        self.every, self.episodes, self.rows, self.next = every, episodes, [], 0

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.next:
            ret, crash, err = evaluate(self.model, self.episodes, seed=10_000)
            self.rows.append((self.num_timesteps, ret, crash, err))
            print(f"steps {self.num_timesteps:>7}  mean return {ret:8.1f}  crash rate {crash:4.2f}  final error {err:.3f} m", flush=True)
            self.next += self.every
        return True


def plot(run_dirs: list[Path], out: Path, title: str = "rotorgym/Hover-v0") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker  # noqa: F401

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 3.4))
    merged = []
    for k, run in enumerate(run_dirs):
        with open(run / f"{NAME}.csv") as f:
            rows = [r for r in csv.DictReader(f)]
        seed = rows[0].get("seed", str(k))
        steps = [int(r["steps"]) for r in rows]
        ax.plot(steps, [float(r["mean_return"]) for r in rows], "o-", ms=3, label=f"seed {seed}")
        ax2.plot(steps, [float(r["crash_rate"]) for r in rows], "o-", ms=3, label=f"seed {seed}")
        merged += [{**r, "seed": seed} for r in rows]
    for a in (ax, ax2):
        a.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v / 1000:.0f}k"))
        a.set_xlabel("training steps")
        a.grid(alpha=0.3)
    ax.set_ylabel("mean evaluation return")
    ax2.set_ylabel("crash rate")
    ax2.set_ylim(-0.05, 1.05)
    ax.legend(fontsize=8)
    fig.suptitle(f"PPO (Stable-Baselines3 defaults) on {title}: 20 evaluation episodes per point", fontsize=9)
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / f"{NAME}.png", dpi=110)
    with open(out / f"{NAME}.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["seed", "steps", "mean_return", "crash_rate", "median_final_error_m"])
        w.writeheader()
        w.writerows(merged)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=150_000)
    parser.add_argument("--eval-every", type=int, default=10_000)
    parser.add_argument("--eval-episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("docs"))
    parser.add_argument("--plot", type=Path, nargs="+", default=None, help="merge and plot these runs")
    parser.add_argument("--env-kwargs", type=json.loads, default={}, help="JSON keyword arguments of gym.make")
    parser.add_argument("--name", default="ppo_hover_curve", help="stem of the curve files")
    args = parser.parse_args()
    global ENV_KWARGS, NAME
    ENV_KWARGS, NAME = args.env_kwargs, args.name
    title = "rotorgym/Hover-v0" + (f"\n{json.dumps(ENV_KWARGS)}" if ENV_KWARGS else "")
    if args.plot:
        plot(args.plot, args.out, title)
        return
    torch.set_num_threads(1)
    env = gym.make("rotorgym/Hover-v0", **ENV_KWARGS)
    model = PPO("MlpPolicy", env, seed=args.seed, verbose=0, device="cpu")
    curve = Curve(args.eval_every, args.eval_episodes)
    model.learn(total_timesteps=args.steps, callback=curve)
    ret, crash, err = evaluate(model, args.eval_episodes, seed=10_000)
    curve.rows.append((model.num_timesteps, ret, crash, err))
    print(f"final: mean return {ret:.1f}, crash rate {crash:.2f}, median final error {err:.3f} m")
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / f"{NAME}.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["seed", "steps", "mean_return", "crash_rate", "median_final_error_m"])
        w.writerows((args.seed, *row) for row in curve.rows)
    plot([args.out], args.out, title)


if __name__ == "__main__":
    main()
