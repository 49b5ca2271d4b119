"""Train Stable-Baselines3 PPO (default hyper-parameters) on rotorgym/Hover-v0.

    pip install -e '.[examples]'   # stable-baselines3, matplotlib
    python examples/train_ppo.py --steps 150000

Every ``--eval-every`` steps the current policy flies ``--eval-episodes`` deterministic
episodes on fresh seeds; the script prints and saves (docs/ppo_hover_curve.csv and .png)
the mean return and the crash rate against training steps.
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=150_000)
    parser.add_argument("--eval-every", type=int, default=10_000)
    parser.add_argument("--eval-episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("docs"))
    args = parser.parse_args()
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
        w.writerow(["steps", "mean_return", "crash_rate", "median_final_error_m"])
        w.writerows(curve.rows)
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        rows = np.array(curve.rows)
        fig, ax = plt.subplots(figsize=(6, 3.2))
        ax.plot(rows[:, 0], rows[:, 1], "o-", color="tab:blue")
        ax.set_xlabel("training steps")
        ax.set_ylabel("mean evaluation return", color="tab:blue")
        ax2 = ax.twinx()
        ax2.plot(rows[:, 0], rows[:, 2], "s--", color="tab:red")
        ax2.set_ylabel("crash rate", color="tab:red")
        ax2.set_ylim(-0.05, 1.05)
        ax.set_title("PPO (SB3 defaults) on rotorgym/Hover-v0")
        fig.tight_layout()
        fig.savefig(args.out / "ppo_hover_curve.png", dpi=120)
    except ImportError:
        pass


if __name__ == "__main__":
    main()
