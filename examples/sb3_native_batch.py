"""SB3 PPO on rotorgym/Hover-v0: ``rotorgym.sb3.VecEnv`` against ``make_vec_env``.

    python examples/sb3_native_batch.py --n-envs 8 --seed 0 --max-steps 600000

Trains PPO (SB3 defaults apart from ``n_envs``) twice with the same seed and number of
envs: on ``rotorgym.sb3.VecEnv`` (wrapped in ``VecMonitor``) and on SB3's
``make_vec_env`` (``DummyVecEnv`` of ``Monitor``-wrapped single envs). After every rollout
the policy flies 20 deterministic evaluation episodes (fixed seeds, the same for both); a
run has *learned* when none of them crashes and their median final position error is at
most 5 cm. The script prints and writes (docs/sb3_native_batch.csv) the training wall
time (evaluations excluded) and steps to that point for both. The two envs give the same
observations and rewards step for step, so both runs should learn at the same step count;
only the wall time may differ.
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import time
from pathlib import Path

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecMonitor

import rotorgym  # noqa: F401
from rotorgym.sb3 import VecEnv

ENV_ID = "rotorgym/Hover-v0"
EVAL_EPISODES = 20
EVAL_SEED = 10_000
MAX_ERROR_M = 0.05


def evaluate(model, episodes: int = EVAL_EPISODES, seed: int = EVAL_SEED) -> tuple[float, float, float]:
    """Crash rate, median final position error (m) and mean return of one deterministic
    episode in each of ``episodes`` envs seeded ``seed + i``."""
    env = VecEnv(ENV_ID, num_envs=episodes, seed=seed)
    obs = env.reset()
    finished = np.zeros(episodes, bool)
    crashed = np.zeros(episodes, bool)
    errors = np.zeros(episodes)
    returns = np.zeros(episodes)
    while not finished.all():
        action, _ = model.predict(obs, deterministic=True)
        obs, reward, done, infos = env.step(action)
        returns += np.where(finished, 0.0, reward)
        for i in np.flatnonzero(done & ~finished):
            finished[i] = True
            crashed[i] = not infos[i]["TimeLimit.truncated"]
            errors[i] = float(np.linalg.norm(infos[i]["state"][:3] - infos[i]["reference"]))
    env.close()
    return float(crashed.mean()), float(np.median(errors)), float(returns.mean())


class Criterion(BaseCallback):
    """Evaluates after every rollout; stops training once the criterion holds. Keeps the
    training wall time with the evaluations' time left out."""

    def __init__(self, label: str):
        super().__init__()
        self.label = label
        self.train_time = 0.0
        self.learned_at: int | None = None
        self.learned_time: float | None = None
        self.last: tuple[float, float, float] | None = None
        self._t0 = 0.0

    def _on_training_start(self) -> None:
        self._t0 = time.perf_counter()

    def _on_step(self) -> bool:
        return self.learned_at is None

    def _on_rollout_end(self) -> None:
        # Called after collecting, before the update; evaluate the policy that collected.
        self.train_time += time.perf_counter() - self._t0
        crash, err, ret = self.last = evaluate(self.model)
        print(
            f"{self.label:>13}  steps {self.num_timesteps:>7}  train {self.train_time:7.1f} s  "
            f"crash {crash:4.2f}  median final error {err:6.3f} m  return {ret:7.1f}",
            flush=True,
        )
        if crash == 0.0 and err <= MAX_ERROR_M:
            self.learned_at = self.num_timesteps
            self.learned_time = self.train_time
        self._t0 = time.perf_counter()

    def _on_training_end(self) -> None:
        self.train_time += time.perf_counter() - self._t0


def run(label: str, env, seed: int, max_steps: int) -> dict:
    model = PPO("MlpPolicy", env, seed=seed, device="cpu", verbose=0)
    crit = Criterion(label)
    wall0 = time.perf_counter()
    model.learn(total_timesteps=max_steps, callback=crit)
    wall = time.perf_counter() - wall0
    env.close()
    crash, err, ret = crit.last if crit.last else (float("nan"),) * 3
    return {
        "env": label,
        "n_envs": env.num_envs,
        "seed": seed,
        "learned": crit.learned_at is not None,
        "steps": crit.learned_at if crit.learned_at is not None else model.num_timesteps,
        # Up to the rollout that met the criterion (not the update PPO runs after it).
        "train_wall_s": round(crit.learned_time if crit.learned_time is not None else crit.train_time, 1),
        "total_wall_s": round(wall, 1),
        "crash_rate": crash,
        "median_final_error_m": round(err, 4),
        "mean_return": round(ret, 1),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--n-envs", type=int, default=8)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--max-steps", type=int, default=600_000, help="give up after this many steps")
    p.add_argument("--only", choices=["native", "make_vec_env"], help="run one of the two")
    p.add_argument("--out", type=Path, default=Path(__file__).resolve().parent.parent / "docs")
    p.add_argument("--note", default="", help="free text for the csv (e.g. machine load)")
    args = p.parse_args()
    torch.set_num_threads(1)

    rows = []
    if args.only in (None, "native"):
        env = VecMonitor(VecEnv(ENV_ID, num_envs=args.n_envs, seed=args.seed))
        rows.append(run("sb3.VecEnv", env, args.seed, args.max_steps))
    if args.only in (None, "make_vec_env"):
        env = make_vec_env(ENV_ID, n_envs=args.n_envs, seed=args.seed)
        rows.append(run("make_vec_env", env, args.seed, args.max_steps))
    for r in rows:
        r["note"] = args.note
        r["machine"] = f"{platform.machine()} {os.cpu_count()} cpus, load {os.getloadavg()[0]:.1f} at end"
        print(
            f"{r['env']:>13}: {'learned' if r['learned'] else 'NOT learned'} at {r['steps']} steps, "
            f"{r['train_wall_s']} s training wall time ({r['total_wall_s']} s with evaluations)"
        )
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "sb3_native_batch.csv"
    new = not path.exists()
    with open(path, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        if new:
            w.writeheader()
        w.writerows(rows)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
