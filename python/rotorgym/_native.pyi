"""Type stubs of the compiled module ``rotorgym._native``."""

from typing import Any, NamedTuple, final

import numpy as np
import numpy.typing as npt
from typing_extensions import Self, disjoint_base

__all__ = [
    "__version__",
    "ACTION_MODES",
    "AIRFRAMES",
    "BATCH_FIELDS",
    "BATTERIES",
    "BatchReset",
    "BatchStep",
    "CONTROLLERS",
    "CONTROLLER_OPTIONS",
    "NativeBatchEnv",
    "NativeBatchExpert",
    "NativeEnv",
    "NativeExpert",
    "NativeMlpPolicy",
    "NativeRenderer",
    "OBS_DIM",
    "OBS_HIGH",
    "OBS_PREVIEW_TIMES",
    "OBS_RATE_SCALE",
    "OBS_VELOCITY_SCALE",
    "PARAMETERS",
    "PLANT_PARAMETERS",
    "RERUN",
    "REWARD_TERMS",
    "ROTOR_LAYOUTS",
    "SCENARIOS",
    "TASKS",
    "THESIS_RMS",
    "THESIS_SCENARIOS",
    "dare",
    "export_c",
    "export_onnx",
    "lqr",
    "rollout",
    "rollout_batch",
    "scenario_reference",
]

__version__: str
OBS_DIM: int
RERUN: bool
OBS_HIGH: list[float]
OBS_PREVIEW_TIMES: list[float]
OBS_VELOCITY_SCALE: float
OBS_RATE_SCALE: float
REWARD_TERMS: list[str]
PARAMETERS: list[tuple[str, str]]
CONTROLLERS: list[str]
SCENARIOS: list[str]
THESIS_SCENARIOS: list[str]
TASKS: list[str]
THESIS_RMS: dict[str, dict[str, tuple[float, float, float, float]]]
CONTROLLER_OPTIONS: list[str]
AIRFRAMES: dict[str, dict[str, Any]]
BATTERIES: dict[str, dict[str, Any]]
ACTION_MODES: list[str]
ROTOR_LAYOUTS: list[str]
PLANT_PARAMETERS: list[str]
BATCH_FIELDS: list[tuple[str, str, int, str]]

_F32 = npt.NDArray[np.float32]
_F64 = npt.NDArray[np.float64]
_BOOL = npt.NDArray[np.bool_]

class BatchStep(NamedTuple):
    observation: _F32
    reward: _F64
    terminated: _BOOL
    truncated: _BOOL
    state: _F64
    t: _F64
    reference: _F64
    thrust: _F64
    reward_terms: _F64
    quaternion: _F64
    rotor_speed: _F64
    plant: _F32
    measurement: _F64 | None
    imu: _F64 | None
    battery_voltage: _F64 | None

class BatchReset(NamedTuple):
    observation: _F32
    state: _F64
    t: _F64
    reference: _F64
    thrust: _F64
    quaternion: _F64
    rotor_speed: _F64
    plant: _F32
    measurement: _F64 | None
    imu: _F64 | None
    battery_voltage: _F64 | None

@final
class NativeEnv:
    def __new__(cls, task: str, seed: int = 0, **kwargs: Any) -> Self: ...
    def reset(
        self, seed: int | None = None, initial_state: _F64 | None = None, plant: dict[str, Any] | None = None
    ) -> tuple[_F32, _F64, _F64 | None, float, _F64, _F64, _F64, _F64 | None, _F64 | None, float | None, _F64]: ...
    def step(
        self, action: _F32
    ) -> tuple[
        _F32,
        _F64,
        _F64 | None,
        float,
        _F64,
        _F64,
        _F64,
        _F64 | None,
        _F64 | None,
        float | None,
        float,
        bool,
        bool,
        _F64,
        str | None,
    ]: ...
    def record(self, rrd: str | None = None, address: str | None = None, manifest: bool = True) -> None: ...
    @property
    def recording(self) -> bool: ...
    def close(self) -> None: ...
    @property
    def t(self) -> float: ...
    @property
    def max_steps(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def f_max(self) -> float: ...
    @property
    def action_mode(self) -> str: ...
    @property
    def has_rotor_speed(self) -> bool: ...
    @property
    def has_measurement(self) -> bool: ...

@final
class NativeBatchEnv:
    def __new__(cls, task: str, num_envs: int, seed: int = 0, num_chunks: int = 0, **kwargs: Any) -> Self: ...
    def reset(
        self, seeds: list[int | None], initial_states: _F64 | None = None, plant: dict[str, Any] | None = None
    ) -> BatchReset: ...
    def reset_envs(self, envs: list[int], seeds: list[int | None] | None = None) -> BatchReset: ...
    def step(self, actions: _F32) -> BatchStep: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def num_chunks(self) -> int: ...
    @property
    def t(self) -> list[float]: ...
    @property
    def max_steps(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def f_max(self) -> float: ...
    @property
    def action_mode(self) -> str: ...
    @property
    def has_rotor_speed(self) -> bool: ...
    @property
    def has_measurement(self) -> bool: ...
    def record(
        self, envs: list[int], rrd: str | None = None, address: str | None = None, manifest: bool = True
    ) -> None: ...
    @property
    def recorded_envs(self) -> list[int]: ...
    def close(self) -> None: ...

@final
class NativeExpert:
    def __new__(cls, name: str, env: NativeEnv, known_plant: bool = False, **kwargs: Any) -> Self: ...
    def act(
        self, env: NativeEnv, state: _F64, t: float, applied: _F64 | None = None, rotor_speed: _F64 | None = None
    ) -> tuple[_F32, _F64]: ...
    def observe(self, applied: _F64) -> None: ...
    def reset(self) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def planned_rotor_thrust(self) -> _F64 | None: ...
    @property
    def last_solve_time(self) -> float: ...
    @property
    def solve_times(self) -> _F64: ...
    @property
    def iterations(self) -> int: ...
    @property
    def status(self) -> str: ...
    @property
    def last_was_fallback(self) -> bool: ...
    @property
    def fallback_count(self) -> int: ...

@final
class NativeBatchExpert:
    def __new__(cls, name: str, env: NativeBatchEnv, known_plant: bool = False, **kwargs: Any) -> Self: ...
    def act(
        self, env: NativeBatchEnv, state: _F64, t: _F64, applied: _F64 | None = None, rotor_speed: _F64 | None = None
    ) -> tuple[_F32, _F64]: ...
    def observe(self, applied: _F64) -> None: ...
    def reset(self) -> None: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def last_solve_time(self) -> _F64: ...
    @property
    def iterations(self) -> npt.NDArray[np.uint32]: ...
    @property
    def last_was_fallback(self) -> npt.NDArray[np.bool_]: ...
    @property
    def fallback_count(self) -> npt.NDArray[np.uint64]: ...

def dare(a: _F64, b: _F64, q: _F64, r: _F64) -> _F64: ...
def lqr(a: _F64, b: _F64, q: _F64, r: _F64) -> tuple[_F64, _F64]: ...
def rollout(
    scenario: str,
    controller: str,
    seed: int = 0,
    rrd: str | None = None,
    env_kwargs: dict[str, Any] | None = None,
    controller_kwargs: dict[str, Any] | None = None,
) -> dict[str, Any]: ...
def rollout_batch(
    scenarios: list[str],
    seeds: list[int],
    controller: str,
    env_kwargs: dict[str, Any] | None = None,
    controller_kwargs: dict[str, Any] | None = None,
) -> dict[str, Any]: ...

@final
class NativeRenderer:
    def __new__(cls, env: NativeEnv, width: int = 480, height: int = 360) -> Self: ...
    def begin(self, env: NativeEnv, state: _F64) -> None: ...
    def push(self, state: _F64, thrust: _F64) -> None: ...
    def frame(self) -> npt.NDArray[np.uint8]: ...

@disjoint_base
class NativeMlpPolicy:
    def __new__(
        cls,
        layers: list[tuple[_F32, _F32]],
        activation: str = "tanh",
        input_low: list[float] | None = None,
        input_high: list[float] | None = None,
        output_low: list[float] | None = None,
        output_high: list[float] | None = None,
    ) -> Self: ...
    def __call__(self, obs: _F32) -> _F32: ...
    def act(self, obs: _F32) -> _F32: ...
    def act_batch(self, obs: _F32) -> _F32: ...
    @property
    def input_dim(self) -> int: ...
    @property
    def output_dim(self) -> int: ...
    @property
    def depth(self) -> int: ...

def scenario_reference(name: str, times: npt.NDArray[np.float64]) -> tuple[_F64, _F64, _F64, float]: ...
def export_c(policy: NativeMlpPolicy) -> tuple[str, str, int, int]: ...
def export_onnx(policy: NativeMlpPolicy) -> bytes: ...
