"""Type stubs of the compiled module ``rotorgym._native``."""

from typing import Any

import numpy as np
import numpy.typing as npt

OBS_DIM: int
RERUN: bool
OBS_HIGH: list[float]
REWARD_TERMS: list[str]
PARAMETERS: list[tuple[str, str]]

_F32 = npt.NDArray[np.float32]
_F64 = npt.NDArray[np.float64]

class NativeEnv:
    def __init__(self, task: str, seed: int = 0, **kwargs: Any) -> None: ...
    def reset(
        self, seed: int | None = None, initial_state: _F64 | None = None
    ) -> tuple[_F32, _F64, _F64, float, _F64, _F64]: ...
    def step(
        self, action: _F32
    ) -> tuple[_F32, _F64, _F64, float, _F64, _F64, float, bool, bool, _F64, str | None]: ...
    def record(self, rrd: str | None = None, address: str | None = None) -> None: ...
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

class NativeBatchEnv:
    def __init__(self, task: str, num_envs: int, seed: int = 0, num_chunks: int = 0, **kwargs: Any) -> None: ...
    def reset(
        self, seeds: list[int | None], initial_states: _F64 | None = None
    ) -> tuple[_F32, _F64, _F64, _F64, _F64]: ...
    def step(
        self, actions: _F32
    ) -> tuple[
        _F32, _F64, npt.NDArray[np.bool_], npt.NDArray[np.bool_], _F64, _F64, _F64, _F64, _F64
    ]: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def num_chunks(self) -> int: ...
