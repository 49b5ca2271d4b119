"""What both sides of ``benchmarks/transfer_sim.py`` share (numpy only: it is imported in
rotorgym's venv and in RotorPy's): the set point a start gives at each control step, and the
figures of a flown episode.

A start (see ``transfer_sim.py``) is a Hover-v0 start, with ``setpoint_ned`` held, or a
Track-v0 start, with ``reference``: the reference position, velocity and preview points
(NED, m and m/s) at the start of each control step k = 0..N (``rotorgym.scenario_reference``
at t = k dt and t = k dt + the observation's preview times).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

Vec = npt.NDArray[np.float64]


def reference_position(start: Mapping[str, Any], k: int) -> Vec:
    """The reference position (NED, m) at the start of control step ``k``."""
    if "reference" in start:
        return np.asarray(start["reference"]["position"][k], dtype=np.float64)
    return np.asarray(start["setpoint_ned"], dtype=np.float64)


def setpoint(start: Mapping[str, Any], k: int) -> Vec | dict[str, Vec]:
    """The ``setpoint`` argument of the observation module's ``build`` at step ``k``: the
    held set point (Hover), or the reference's position, velocity and preview (Track)."""
    if "reference" not in start:
        return reference_position(start, k)
    ref = start["reference"]
    return {
        "position": np.asarray(ref["position"][k], dtype=np.float64),
        "velocity": np.asarray(ref["velocity"][k], dtype=np.float64),
        "preview": np.asarray(ref["preview"][k], dtype=np.float64),
    }


def episode_figures(errors: Sequence[Vec], steps: int, cause: str | None) -> dict[str, Any]:
    """The figures of an episode of ``steps`` control steps from ``errors``: p − p_ref (NED,
    m) at the start and after each step flown (one more than the steps flown).

    Hover: the final error ‖e‖ after the last step and the RMS of ‖e‖ over the second half
    of the steps. Track (thesis convention, as ``rotorgym.Rollout.rms``): the RMS of each
    axis over the rows at the start of each step, and their average. None where the episode
    crashed.
    """
    e = np.asarray(errors, dtype=np.float64)
    norms = np.linalg.norm(e[1:], axis=1)
    crashed = cause is not None
    rms_axes = np.sqrt(np.mean(np.square(e[:-1]), axis=0))
    return {
        "crashed": crashed,
        "cause": cause,
        "final_error_m": None if crashed else float(norms[-1]),
        "rms_last_half_m": None if crashed else float(np.sqrt(np.mean(np.square(norms[steps // 2 :])))),
        "rms_axes_m": None if crashed else rms_axes.tolist(),
        "rms_average_m": None if crashed else float(np.mean(rms_axes)),
    }
