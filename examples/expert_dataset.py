"""Collect an imitation-learning dataset from an expert on random references, fast.

    python examples/expert_dataset.py --expert nmpc --episodes 256 --num-envs 64 --out expert_nmpc.npz

Each row is (observation, expert action) from rotorgym/Track-v0 with scenario="random";
the file also holds rewards, episode ids and episode starts (each episode's rows are
contiguous, in time order). ``--num-envs`` episodes fly at
a time in the native vector env, labelled by the batched expert in Rust on every core.
Load it with ``numpy.load``. For a Minari dataset (offline-RL libraries, env recovery,
DAgger labels), use ``python -m rotorgym dataset`` instead.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import rotorgym


def collect(expert_name: str, episodes: int, num_envs: int, seed: int) -> dict[str, np.ndarray]:
    """Rows of ``episodes`` whole episodes flown ``num_envs`` at a time (env i starts at
    seed + i and continues its own random stream at each autoreset)."""
    n = min(num_envs, episodes)
    venv = gym.make_vec("rotorgym/Track-v0", n, vectorization_mode="vector_entry_point", scenario="random")
    expert = rotorgym.experts.make(expert_name, venv)
    obs, info = venv.reset(seed=seed)
    episode_of = np.arange(n)
    next_episode = n
    first = np.ones(n, bool)
    resetting = np.zeros(n, bool)  # the next step is an autoreset step (its action is ignored)
    rows: dict[str, list[np.ndarray]] = {"observations": [], "actions": [], "rewards": [], "episode": [], "start": []}
    while True:
        labels = expert(obs, info)
        live = ~resetting & (episode_of < episodes)
        if not live.any() and not (resetting.any() and next_episode < episodes):
            break
        rows["observations"].append(obs[live])
        rows["actions"].append(labels[live])
        rows["episode"].append(episode_of[live])
        rows["start"].append(first[live])
        obs, reward, terminated, truncated, info = venv.step(labels)
        rows["rewards"].append(reward[live])
        ended = terminated | truncated
        first = resetting.copy()
        for i in np.flatnonzero(resetting):
            episode_of[i] = next_episode
            next_episode += 1
        resetting = ended
        first &= ~resetting
    venv.close()
    # Rows were gathered step by step across envs; store each episode contiguously, in order.
    order = np.argsort(np.concatenate(rows["episode"]), kind="stable")
    return {
        "observations": np.concatenate(rows["observations"])[order].astype(np.float32),
        "actions": np.concatenate(rows["actions"])[order].astype(np.float32),
        "rewards": np.concatenate(rows["rewards"])[order],
        "episode": np.concatenate(rows["episode"])[order],
        "episode_starts": np.concatenate(rows["start"])[order],
    }


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--expert", default="nmpc", choices=rotorgym.experts.NAMES)
    parser.add_argument("--episodes", type=int, default=64)
    parser.add_argument("--num-envs", type=int, default=64)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="expert_dataset.npz")
    args = parser.parse_args()
    start = time.perf_counter()
    data = collect(args.expert, args.episodes, args.num_envs, args.seed)
    wall = time.perf_counter() - start
    np.savez_compressed(args.out, **data)
    print(
        f"{len(data['actions'])} samples from {args.episodes} episodes -> {args.out} "
        f"({wall:.1f} s, {len(data['actions']) / wall:.0f} labelled steps/s)"
    )


if __name__ == "__main__":
    main()
