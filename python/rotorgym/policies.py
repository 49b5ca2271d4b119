"""Learned policies evaluated natively: a dense MLP in Rust (single precision, vectorized,
batches on every core with the GIL released), for a student distilled from an expert
(``examples/distill.py``) or any tanh/ReLU MLP trained elsewhere.

    policy = rotorgym.policies.MlpPolicy(
        [(w0, b0), (w1, b1), (w2, b2)],       # w: (inputs, outputs) as in x @ w, b: (outputs,)
        activation="tanh",
        obs_low=lo, obs_high=hi,              # the observation is clipped to this box first
        action_low=-1.0, action_high=1.0,     # the output is clipped to this box
    )
    action = policy(obs)                      # (34,) -> (4,) float32
    actions = policy(obs_batch)               # (n, 34) -> (n, 4), rows in parallel

A PyTorch ``nn.Linear`` stores ``weight`` as (outputs, inputs): pass ``weight.T``. The
activation follows every layer but the last. Each row of a batch gets the same float32 bits
as a single call on it. Observations must be finite: a NaN, an infinity or a wrong shape
raises ``ValueError`` saying which component is wrong.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _native

__all__ = ["MlpPolicy"]


def _box(
    low: npt.ArrayLike | None, high: npt.ArrayLike | None, dim: int
) -> tuple[list[float] | None, list[float] | None]:
    if low is None and high is None:
        return None, None
    lo = np.broadcast_to(np.asarray(-np.inf if low is None else low, np.float32), (dim,))
    hi = np.broadcast_to(np.asarray(np.inf if high is None else high, np.float32), (dim,))
    return lo.tolist(), hi.tolist()


class MlpPolicy(_native.NativeMlpPolicy):
    """A dense MLP policy: clip(obs) -> affine layers with ``activation`` between them ->
    clip to the action box. Callable on one observation or a batch: a float32 array goes
    straight to Rust, anything else is converted with numpy first."""

    #: The activation between layers (``"tanh"`` or ``"relu"``).
    activation: str

    def __new__(
        cls,
        layers: Sequence[tuple[npt.ArrayLike, npt.ArrayLike]],
        activation: str = "tanh",
        obs_low: npt.ArrayLike | None = None,
        obs_high: npt.ArrayLike | None = None,
        action_low: npt.ArrayLike | None = -1.0,
        action_high: npt.ArrayLike | None = 1.0,
    ) -> MlpPolicy:
        arrays = [
            (np.ascontiguousarray(w, np.float32), np.ascontiguousarray(b, np.float32).reshape(-1)) for w, b in layers
        ]
        for k, (w, _) in enumerate(arrays):
            if w.ndim != 2:
                raise ValueError(f"layer {k}: weights must be a 2-D (inputs, outputs) array, got shape {w.shape}")
        if not arrays:
            raise ValueError("an MLP policy needs at least one layer")
        obs_dim, act_dim = arrays[0][0].shape[0], arrays[-1][0].shape[1]
        in_lo, in_hi = _box(obs_low, obs_high, obs_dim)
        out_lo, out_hi = _box(action_low, action_high, act_dim)
        self = super().__new__(cls, arrays, activation, in_lo, in_hi, out_lo, out_hi)
        self.activation = activation
        return self

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """Built by ``__new__`` (the native part needs the weights at creation)."""

    @property
    def obs_dim(self) -> int:
        """Length of an observation."""
        return self.input_dim

    @property
    def action_dim(self) -> int:
        """Length of an action."""
        return self.output_dim

    def _convert_and_call(self, obs: npt.ArrayLike) -> npt.NDArray[np.float32]:
        # Reached from the native __call__ for anything but a float32 ndarray.
        x = np.asarray(obs, np.float32)
        if x.ndim == 1:
            return self.act(x)
        if x.ndim == 2:
            return self.act_batch(x)
        raise ValueError(f"observations must have shape ({self.obs_dim},) or (n, {self.obs_dim}), got {x.shape}")

    def __repr__(self) -> str:
        return f"MlpPolicy({self.obs_dim} -> {self.action_dim}, {self.depth} layers, {self.activation})"
