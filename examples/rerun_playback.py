"""Record episodes for the rerun viewer, then play them back.

    python examples/rerun_playback.py --out episodes.rrd          # record, summarize
    python examples/rerun_playback.py --out episodes.rrd --view   # and open the viewer

Flies an expert through the helix scenario with ``render_mode="rerun"`` (two episodes, one
recording each), prints what the file holds per entity, and with ``--view`` starts the
``rerun`` viewer from the rerun-sdk package (``pip install rerun-sdk==0.36.3``).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
from collections import Counter

import gymnasium as gym

import rotorgym


def record(path: str, episodes: int) -> None:
    env = gym.make("rotorgym/Track-v0", scenario="helix", render_mode="rerun", rrd_path=path)
    expert = rotorgym.experts.make("nmpc", env)
    for seed in range(episodes):
        obs, info = env.reset(seed=seed)
        expert.reset()
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(expert(obs, info))
            done = terminated or truncated
    env.close()  # completes the file


def summarize(path: str) -> None:
    import rerun.experimental as rrx  # from rerun-sdk

    reader = rrx.RrdReader(path)
    for k, entry in enumerate(reader.recordings()):
        rows: Counter[str] = Counter()
        for chunk in reader.stream(store=entry):
            if not chunk.is_static:
                rows[chunk.entity_path.lstrip("/")] += chunk.num_rows
        print(f"recording {k}: {rows['world/quad']} steps; entities: {', '.join(sorted(rows))}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="episodes.rrd")
    parser.add_argument("--episodes", type=int, default=2)
    parser.add_argument("--view", action="store_true", help="open the rerun viewer on the file")
    args = parser.parse_args()
    record(args.out, args.episodes)
    print(f"wrote {args.out}")
    summarize(args.out)
    if args.view:
        viewer = shutil.which("rerun")
        if viewer is None:
            raise SystemExit("no `rerun` viewer on PATH: pip install rerun-sdk==0.36.3")
        subprocess.run([viewer, args.out], check=False)


if __name__ == "__main__":
    main()
