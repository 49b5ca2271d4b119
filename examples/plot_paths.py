"""Reference against flown path for every scenario and controller (docs/paths.png).

    python examples/plot_paths.py [--out docs/paths.png]

Each panel is one scenario seen from above (north up, east right) and from the side
(altitude against time), with the reference in black and each expert's flown path in
colour. Data come from ``rotorgym.rollout``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import rotorgym  # noqa: E402

SCENARIOS = ("smooth", "helix", "lines", "spiral")
COLOURS = {"mpc": "tab:blue", "sdre": "tab:orange", "nmpc": "tab:green", "blended": "tab:red"}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--out", type=Path, default=Path("docs/paths.png"))
    args = parser.parse_args()
    fig, axes = plt.subplots(2, 4, figsize=(16, 7.5), gridspec_kw={"height_ratios": [3, 1.3]})
    for col, scenario in enumerate(SCENARIOS):
        top, side = axes[0, col], axes[1, col]
        runs = {c: rotorgym.rollout(scenario, c) for c in COLOURS}
        ref = next(iter(runs.values())).reference
        t = next(iter(runs.values())).t
        top.plot(ref[:, 1], ref[:, 0], "k-", lw=3, alpha=0.25, label="reference")
        side.plot(t, -ref[:, 2], "k-", lw=3, alpha=0.25)
        for name, r in runs.items():
            label = f"{name} ({r.average_rms * 100:.1f} cm)"
            top.plot(r.state[:, 1], r.state[:, 0], "-", color=COLOURS[name], lw=1, label=label)
            side.plot(r.t, -r.state[:, 2], "-", color=COLOURS[name], lw=1)
        top.set_title(f"{scenario}: top view")
        top.set_xlabel("east y (m)")
        top.set_ylabel("north x (m)")
        top.set_aspect("equal", adjustable="datalim")
        top.legend(fontsize=7, loc="best")
        side.set_xlabel("t (s)")
        side.set_ylabel("altitude -z (m)")
    fig.suptitle("rotorgym experts on rapier physics: reference (grey) and flown paths; average RMS in brackets")
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=90)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
