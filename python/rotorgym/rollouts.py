"""Whole expert episodes run inside Rust."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import _native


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
        return np.sqrt(np.mean((self.state[:, :3] - self.reference) ** 2, axis=0))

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
