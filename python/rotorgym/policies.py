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

A PyTorch ``nn.Linear`` stores ``weight`` as (outputs, inputs): pass ``weight.T``, or let
:func:`from_torch` (an ``nn.Sequential`` of ``Linear`` and ``Tanh``/``ReLU``) or
:func:`from_sb3` (a Stable-Baselines3 PPO/A2C ``MlpPolicy``'s deterministic action) read the
weights. The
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

__all__ = ["MlpPolicy", "from_sb3", "from_torch"]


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


#: PyTorch activation module names and the activation they are.
_TORCH_ACTIVATIONS = {"Tanh": "tanh", "ReLU": "relu"}


def _linears(modules: Sequence[Any], where: str) -> tuple[list[tuple[np.ndarray, np.ndarray]], str | None]:
    """The (weight.T, bias) of each ``Linear`` in ``modules`` and the one activation between
    them; refuses any other module, and mixed activations."""
    layers: list[tuple[np.ndarray, np.ndarray]] = []
    activations: set[str] = set()
    for k, module in enumerate(modules):
        kind = type(module).__name__
        if kind == "Linear":
            weight = module.weight.detach().cpu().numpy().astype(np.float32)
            bias = module.bias
            b = np.zeros(weight.shape[0], np.float32) if bias is None else bias.detach().cpu().numpy()
            layers.append((weight.T, b.astype(np.float32)))
        elif kind in _TORCH_ACTIVATIONS:
            activations.add(_TORCH_ACTIVATIONS[kind])
        else:
            raise ValueError(f"{where}[{k}] is a {kind}: only Linear, Tanh and ReLU layers are exported")
    if len(activations) > 1:
        raise ValueError(f"{where} mixes activations {sorted(activations)}: an MlpPolicy has one")
    return layers, (activations.pop() if activations else None)


def from_torch(
    module: Any,
    obs_low: npt.ArrayLike | None = None,
    obs_high: npt.ArrayLike | None = None,
    action_low: npt.ArrayLike | None = -1.0,
    action_high: npt.ArrayLike | None = 1.0,
) -> MlpPolicy:
    """The :class:`MlpPolicy` of a PyTorch ``nn.Sequential`` of ``Linear`` layers with one kind
    of activation (``Tanh`` or ``ReLU``) between them; the boxes as in :class:`MlpPolicy`."""
    layers, activation = _linears(list(module), "module")
    if not layers:
        raise ValueError("module has no Linear layer")
    return MlpPolicy(layers, activation or "tanh", obs_low, obs_high, action_low, action_high)


def from_sb3(model: Any) -> MlpPolicy:
    """The deterministic action of a Stable-Baselines3 on-policy model (PPO, A2C) with an
    ``MlpPolicy`` on a flat Box observation, as an :class:`MlpPolicy`: the policy branch of
    its MLP extractor, then its action head, clipped to the action space as
    ``model.predict(obs, deterministic=True)`` clips. Refuses shared layers, observation
    normalization inside the policy and anything but ``Linear``/``Tanh``/``ReLU``."""
    policy = model.policy
    extractor = policy.mlp_extractor
    if len(getattr(extractor, "shared_net", [])) > 0:
        raise ValueError("the SB3 policy has shared layers (net_arch with a shared part): not exported")
    if len(model.observation_space.shape) != 1:
        raise ValueError(f"only flat Box observations are exported, not shape {model.observation_space.shape}")
    if type(policy.features_extractor).__name__ != "FlattenExtractor":
        raise ValueError(f"the SB3 features extractor is a {type(policy.features_extractor).__name__}: not exported")
    hidden, activation = _linears(list(extractor.policy_net), "mlp_extractor.policy_net")
    head, _ = _linears([policy.action_net], "action_net")
    space = model.action_space
    return MlpPolicy(hidden + head, activation or "tanh", None, None, space.low, space.high)
