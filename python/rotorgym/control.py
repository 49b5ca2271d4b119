"""Linear-quadratic tools from the Rust core."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from . import _native

__all__ = ["dare", "lqr"]

_Matrix = npt.NDArray[np.float64]


def _f64(m: npt.ArrayLike) -> _Matrix:
    a = np.ascontiguousarray(m, dtype=np.float64)
    if a.ndim != 2:
        raise ValueError(f"expected a 2-D matrix, got shape {a.shape}")
    return a


def dare(A: npt.ArrayLike, B: npt.ArrayLike, Q: npt.ArrayLike, R: npt.ArrayLike) -> _Matrix:
    """Solve the discrete algebraic Riccati equation (thesis eq. 4.5).

    ``A'PA - P - A'PB (B'PB + R)^-1 B'PA + Q = 0``. Raises ``ValueError`` on mismatched
    shapes and ``RuntimeError`` when no stabilizing solution exists.
    """
    return _native.dare(_f64(A), _f64(B), _f64(Q), _f64(R))


def lqr(A: npt.ArrayLike, B: npt.ArrayLike, Q: npt.ArrayLike, R: npt.ArrayLike) -> tuple[_Matrix, _Matrix]:
    """The discrete LQR gain ``K = (B'PB + R)^-1 B'PA`` (eq. 4.6) and ``P``; ``u = -K x``."""
    return _native.lqr(_f64(A), _f64(B), _f64(Q), _f64(R))
