"""Collect an imitation-learning dataset from an expert on random references.

    python examples/expert_dataset.py --expert nmpc --episodes 20 --out expert_nmpc.npz

Each row is (observation, expert action) from rotorgym/Track-v0 with scenario="random";
the file also holds rewards and episode starts. Load it with ``numpy.load``.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import rotorgym


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--expert", default="nmpc", choices=rotorgym.experts.NAMES)
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="expert_dataset.npz")
    args = parser.parse_args()

    env = gym.make("rotorgym/Track-v0", scenario="random")
    expert = rotorgym.experts.make(args.expert, env)
    obs_rows, act_rows, rewards, starts = [], [], [], []
    for episode in range(args.episodes):
        obs, info = env.reset(seed=args.seed + episode)
        expert.reset()
        done, first = False, True
        while not done:
            action = expert(obs, info)
            obs_rows.append(obs)
            act_rows.append(action)
            starts.append(first)
            obs, reward, terminated, truncated, info = env.step(action)
            rewards.append(reward)
            done, first = terminated or truncated, False
    np.savez_compressed(
        args.out,
        observations=np.array(obs_rows, np.float32),
        actions=np.array(act_rows, np.float32),
        rewards=np.array(rewards),
        episode_starts=np.array(starts),
    )
    times = expert.solve_times
    print(f"{len(obs_rows)} samples from {args.episodes} episodes -> {args.out}; "
          f"mean return {np.sum(rewards) / args.episodes:.1f}; median solve {np.median(times) * 1e3:.3f} ms")


if __name__ == "__main__":
    main()
