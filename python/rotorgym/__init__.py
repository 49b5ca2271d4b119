"""rotorgym: fast quadrotor Gymnasium environments on rapier physics.

``import rotorgym`` registers ``rotorgym/Track-v0`` and ``rotorgym/Hover-v0``.
"""

from __future__ import annotations

import gymnasium as gym

from . import _native, control, experts, policies
from .envs import HoverEnv, QuadrotorEnv, TrackEnv
from .rollouts import Rollout, RolloutBatch, rollout, rollout_batch
from .vector import HoverVectorEnv, QuadrotorVectorEnv, TrackVectorEnv

__all__ = [
    "HoverEnv",
    "HoverVectorEnv",
    "QuadrotorEnv",
    "QuadrotorVectorEnv",
    "TrackEnv",
    "TrackVectorEnv",
    "ACTION_MODES",
    "AIRFRAMES",
    "PARAMETERS",
    "PLANT_PARAMETERS",
    "Rollout",
    "RolloutBatch",
    "control",
    "datasets",
    "experts",
    "policies",
    "rollout",
    "rollout_batch",
    "SCENARIOS",
]

#: Keyword parameters accepted by every environment: name -> meaning and unit.
PARAMETERS: dict[str, str] = dict(_native.PARAMETERS)
#: Airframe presets: name -> {"description", "parameters", "sources"}.
AIRFRAMES: dict[str, dict] = dict(_native.AIRFRAMES)
#: Action modes accepted by ``action_mode=``.
ACTION_MODES: tuple[str, ...] = tuple(_native.ACTION_MODES)
#: Order of ``info["plant_vector"]`` (and the names ``randomize=`` and ``options["plant"]`` take).
PLANT_PARAMETERS: tuple[str, ...] = tuple(_native.PLANT_PARAMETERS)
#: Scenario names accepted by ``rotorgym/Track-v0``.
SCENARIOS: tuple[str, ...] = ("smooth", "helix", "lines", "spiral", "random")


def __getattr__(name: str):
    # rotorgym.datasets (Minari datasets) loads on first use; it imports Minari only when
    # one of its functions runs, so ``import rotorgym`` never needs Minari.
    if name == "datasets":
        import importlib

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
