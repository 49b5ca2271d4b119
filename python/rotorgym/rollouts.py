"""Whole expert episodes run inside Rust."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _native

__all__ = ["Rollout", "RolloutBatch", "rollout", "rollout_batch"]


@dataclass(frozen=True)
class Rollout:
    """One expert episode. Row k: time ``t[k] = k Ts``, the state there, the reference
    position there, the thrust applied from it (N), the step's reward and the solve time (s)."""

    t: np.ndarray
    state: np.ndarray
    reference: np.ndarray
    thrust: np.ndarray
    reward: np.ndarray
    solve_time: np.ndarray
    final_state: np.ndarray
    terminated: bool
    termination: str | None
    fallbacks: int

    @property
    def rms(self) -> np.ndarray:
        """RMS position error per axis (x, y, z), m."""
        rms: npt.NDArray[np.float64] = np.sqrt(np.mean((self.state[:, :3] - self.reference) ** 2, axis=0))
        return rms

    @property
    def average_rms(self) -> float:
        """Mean of the three per-axis RMS errors, m (thesis Table 4.2's 'Average RMS')."""
        return float(self.rms.mean())


def rollout(
    scenario: str,
    controller: str,
    seed: int = 0,
    rrd: str | Path | None = None,
    controller_options: dict[str, Any] | None = None,
    **env_kwargs: Any,
) -> Rollout:
    """Fly ``scenario`` (a Track scenario or ``"hover"``) with expert ``controller`` in Rust.

    ``rrd`` writes a rerun recording of the episode. ``controller_options`` override the
    expert's defaults; other keywords override environment parameters.
    """
    out = _native.rollout(
        scenario,
        controller,
        seed,
        None if rrd is None else str(rrd),
        env_kwargs or None,
        controller_options or None,
    )
    return Rollout(**out)


@dataclass(frozen=True)
class RolloutBatch:
    """Many expert episodes, stacked: arrays (episodes, steps, ...) laid out as
    :class:`Rollout`'s, NaN after each episode's end (``length[k]`` rows are real);
    ``batch[k]`` is episode k as a :class:`Rollout`."""

    scenario: list[str]
    seed: list[int]
    t: np.ndarray
    state: np.ndarray
    reference: np.ndarray
    thrust: np.ndarray
    reward: np.ndarray
    solve_time: np.ndarray
    length: np.ndarray
    final_state: np.ndarray
    terminated: np.ndarray
    termination: list[str | None]
    fallbacks: np.ndarray

    def __len__(self) -> int:
        return len(self.seed)

    def __getitem__(self, k: int) -> Rollout:
        n = int(self.length[k])
        return Rollout(
            t=self.t[k, :n],
            state=self.state[k, :n],
            reference=self.reference[k, :n],
            thrust=self.thrust[k, :n],
            reward=self.reward[k, :n],
            solve_time=self.solve_time[k, :n],
            final_state=self.final_state[k],
            terminated=bool(self.terminated[k]),
            termination=self.termination[k],
            fallbacks=int(self.fallbacks[k]),
        )

    @property
    def rms(self) -> np.ndarray:
        """RMS position error per episode and axis (episodes, 3), m."""
        err = (self.state[:, :, :3] - self.reference) ** 2
        rms: npt.NDArray[np.float64] = np.sqrt(np.nanmean(err, axis=1))
        return rms

    @property
    def average_rms(self) -> np.ndarray:
        """Mean of the three per-axis RMS errors per episode (episodes,), m."""
        average: npt.NDArray[np.float64] = self.rms.mean(axis=1)
        return average


def rollout_batch(
    scenarios: str | Sequence[str],
    controller: str,
    seeds: Sequence[int],
    controller_options: dict[str, Any] | None = None,
    **env_kwargs: Any,
) -> RolloutBatch:
    """Fly episode k of ``scenarios[k]`` (or of one scenario for every seed) seeded
    ``seeds[k]`` with a fresh expert ``controller``, all in parallel inside Rust on every core.
    Episode k equals ``rollout(scenarios[k], controller, seeds[k], ...)`` float for float
    (solve times, which are wall-clock measurements, aside)."""
    seeds = [int(s) for s in seeds]
    if any(s < 0 for s in seeds):
        raise ValueError(f"seeds must be non-negative integers, got {seeds}")
    names = [scenarios] * len(seeds) if isinstance(scenarios, str) else [str(s) for s in scenarios]
    out = _native.rollout_batch(names, seeds, controller, env_kwargs or None, controller_options or None)
    return RolloutBatch(scenario=names, seed=seeds, **out)
