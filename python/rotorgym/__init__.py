"""rotorgym: fast quadrotor Gymnasium environments on rapier physics.

``import rotorgym`` registers ``rotorgym/Track-v0`` and ``rotorgym/Hover-v0``.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt

from . import _native, control, experts, export, policies
from .envs import HoverEnv, QuadrotorEnv, TrackEnv
from .rollouts import Rollout, RolloutBatch, rollout, rollout_batch
from .vector import HoverVectorEnv, QuadrotorVectorEnv, TrackVectorEnv

__all__ = [
    "ACTION_MODES",
    "AIRFRAMES",
    "BATTERIES",
    "CONTROLLERS",
    "PARAMETERS",
    "PLANT_PARAMETERS",
    "SCENARIOS",
    "TASKS",
    "THESIS_RMS",
    "THESIS_SCENARIOS",
    "HoverEnv",
    "HoverVectorEnv",
    "QuadrotorEnv",
    "QuadrotorVectorEnv",
    "Rollout",
    "RolloutBatch",
    "TrackEnv",
    "TrackVectorEnv",
    "__version__",
    "control",
    "datasets",
    "experts",
    "export",
    "policies",
    "rollout",
    "rollout_batch",
    "scenario_reference",
]

#: The package version: the crate's, which is also the distribution's (pyproject takes it from Cargo.toml).
__version__: str = _native.__version__
#: Keyword parameters accepted by every environment: name -> meaning and unit.
PARAMETERS: dict[str, str] = dict(_native.PARAMETERS)
#: Airframe presets: name -> {"description", "parameters", "sources"}.
AIRFRAMES: dict[str, dict[str, Any]] = dict(_native.AIRFRAMES)
#: Battery presets of ``battery=``: name -> {"parameters", "sources"}.
BATTERIES: dict[str, dict[str, Any]] = dict(_native.BATTERIES)
#: Action modes accepted by ``action_mode=``.
ACTION_MODES: tuple[str, ...] = tuple(_native.ACTION_MODES)
#: Order of ``info["plant_vector"]`` (and the names ``randomize=`` and ``options["plant"]`` take).
PLANT_PARAMETERS: tuple[str, ...] = tuple(_native.PLANT_PARAMETERS)
#: Scenario names accepted by ``rotorgym/Track-v0``.
SCENARIOS: tuple[str, ...] = tuple(_native.SCENARIOS)
#: The thesis's four scenarios (DESIGN §3), the ones :data:`THESIS_RMS` has figures for.
THESIS_SCENARIOS: tuple[str, ...] = tuple(_native.THESIS_SCENARIOS)
#: Every task: the scenario names, then ``"hover"`` (``rotorgym/Hover-v0``).
TASKS: tuple[str, ...] = tuple(_native.TASKS)
#: Expert controller names (:func:`rotorgym.experts.make`, :func:`rotorgym.rollout`).
CONTROLLERS: tuple[str, ...] = tuple(_native.CONTROLLERS)
#: The thesis's RMS position errors (m), controller -> scenario -> (x, y, z, average):
#: Tables 4.2 (SDRE), 5.2 (NMPC) and 6.2 (blend). The linear MPC has no such table.
THESIS_RMS: dict[str, dict[str, tuple[float, float, float, float]]] = dict(_native.THESIS_RMS)


def scenario_reference(scenario: str, times: npt.ArrayLike) -> dict[str, Any]:
    """The reference trajectory of a thesis scenario (DESIGN §3) at ``times`` (s from its
    start): ``{"position", "velocity", "acceleration"}``, each ``(N, 3)`` float64 in the world
    NED frame (m, m/s, m/s²), and ``"duration"`` (s; after it the final point is held at
    rest, as in ``rotorgym/Track-v0``). At ``t`` plus the observation's preview times (the
    ``PREVIEW_TIMES`` of the module ``rotorgym.export.observation_module`` writes) the positions
    are the observation's preview points: what a flight computer needs to build a tracking
    policy's observation (``rotorgym.export.observation_module``'s ``setpoint`` dict).

    ``"random"`` is refused (its reference is drawn per episode; read ``info["reference"]``);
    an unknown name, a negative or non-finite time raises ``ValueError``.
    """
    t = np.ascontiguousarray(times, dtype=np.float64)
    if t.ndim != 1:
        raise ValueError(f"times must be a 1-D array of seconds, got shape {t.shape}")
    position, velocity, acceleration, duration = _native.scenario_reference(str(scenario), t)
    return {"position": position, "velocity": velocity, "acceleration": acceleration, "duration": duration}


def __getattr__(name: str) -> ModuleType:
    # rotorgym.datasets (Minari datasets) loads on first use; it imports Minari only when
    # one of its functions runs, so ``import rotorgym`` never needs Minari.
    if name == "datasets":
        return importlib.import_module(".datasets", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


gym.register(
    id="rotorgym/Track-v0",
    entry_point="rotorgym.envs:TrackEnv",
    vector_entry_point="rotorgym.vector:TrackVectorEnv",
)
gym.register(
    id="rotorgym/Hover-v0",
    entry_point="rotorgym.envs:HoverEnv",
    vector_entry_point="rotorgym.vector:HoverVectorEnv",
)
