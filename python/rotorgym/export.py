"""Trained policies for use outside rotorgym: an :class:`~rotorgym.policies.MlpPolicy` as
self-contained C99 for a flight controller, and as an ONNX model for inference runtimes.

    policy = rotorgym.policies.MlpPolicy(layers, obs_low=lo, obs_high=hi)
    rotorgym.export.c(policy, "firmware/policy")        # rotorgym_policy.h and .c
    rotorgym.export.onnx(policy, "policy.onnx")

Both compute what the policy computes: the observation clipped to its box, the layers with
the hidden activation between them, the action clipped to its box. The C function is
``void rotorgym_policy(const float *obs, float *action)``: float32, the parameters in
``static const`` arrays, two buffers of the widest layer on the stack, no allocation, no
state, ``tanhf`` the only library call (link with ``-lm``). The ONNX model (opset 13) takes
``obs`` float32 ``[batch, obs_dim]`` and returns ``action`` float32 ``[batch, action_dim]``,
the clips inside the graph. Neither needs rotorgym, numpy or a Python runtime to run.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from .policies import MlpPolicy

__all__ = ["CExport", "c", "onnx"]

#: File names :func:`c` writes.
C_HEADER, C_SOURCE = "rotorgym_policy.h", "rotorgym_policy.c"


@dataclass(frozen=True)
class CExport:
    """What :func:`c` wrote and what it occupies on the target."""

    #: ``rotorgym_policy.h``: the dimensions and the declaration.
    header: Path
    #: ``rotorgym_policy.c``: the parameters and the function.
    source: Path
    #: Bytes of constant parameters (weights, biases, the two boxes; flash on a microcontroller).
    parameter_bytes: int
    #: Bytes of activation buffers on the stack during one call.
    stack_bytes: int


def _checked(policy: object) -> MlpPolicy:
    if not isinstance(policy, MlpPolicy):
        raise TypeError(f"export needs a rotorgym.policies.MlpPolicy, got {type(policy).__name__}")
    return policy


def c(policy: MlpPolicy, directory: str | os.PathLike[str]) -> CExport:
    """Writes ``policy`` as ``rotorgym_policy.h`` and ``rotorgym_policy.c`` into
    ``directory`` (created if missing; existing files of those names are replaced)."""
    header, source, parameter_bytes, stack_bytes = _checked(policy).export_c()
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    (out / C_HEADER).write_text(header)
    (out / C_SOURCE).write_text(source)
    return CExport(out / C_HEADER, out / C_SOURCE, parameter_bytes, stack_bytes)


def onnx(policy: MlpPolicy, path: str | os.PathLike[str]) -> Path:
    """Writes ``policy`` as the ONNX model ``path`` (replaced if it exists) and returns the path."""
    model = _checked(policy).export_onnx()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_bytes(model)
    return out
