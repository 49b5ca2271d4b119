"""Train Stable-Baselines3 PPO (default hyper-parameters) on rotorgym/Hover-v0.

    pip install -e '.[examples]'   # stable-baselines3, matplotlib
    python examples/train_ppo.py --steps 150000 --seed 0 --out runs/seed0
    python examples/train_ppo.py --plot runs/seed0 runs/seed1 runs/seed2 --out docs

Every ``--eval-every`` steps the current policy flies ``--eval-episodes`` deterministic
episodes on fresh seeds; the script prints and saves (docs/ppo_hover_curve.csv and .png)
the mean return and the crash rate against training steps. ``--plot DIR ...`` merges the
curves of several runs (one per seed) into docs/ppo_hover_curve.{csv,png}.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback

import rotorgym  # noqa: F401


def evaluate(model, episodes: int, seed: int) -> tuple[float, float, float]:
    env = gym.make("rotorgym/Hover-v0")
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


def plot(run_dirs: list[Path], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker  # noqa: F401

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 3.4))
    merged = []
    for k, run in enumerate(run_dirs):
        with open(run / "ppo_hover_curve.csv") as f:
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
    fig.suptitle("PPO (Stable-Baselines3 defaults) on rotorgym/Hover-v0: 20 evaluation episodes per point")
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "ppo_hover_curve.png", dpi=110)
    with open(out / "ppo_hover_curve.csv", "w", newline="") as f:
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
    args = parser.parse_args()
    if args.plot:
        plot(args.plot, args.out)
        return
    torch.set_num_threads(1)
    env = gym.make("rotorgym/Hover-v0")
    model = PPO("MlpPolicy", env, seed=args.seed, verbose=0, device="cpu")
    curve = Curve(args.eval_every, args.eval_episodes)
    model.learn(total_timesteps=args.steps, callback=curve)
    ret, crash, err = evaluate(model, args.eval_episodes, seed=10_000)
    curve.rows.append((model.num_timesteps, ret, crash, err))
    print(f"final: mean return {ret:.1f}, crash rate {crash:.2f}, median final error {err:.3f} m")
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "ppo_hover_curve.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["seed", "steps", "mean_return", "crash_rate", "median_final_error_m"])
        w.writerows((args.seed, *row) for row in curve.rows)
    plot([args.out], args.out)


if __name__ == "__main__":
    main()
