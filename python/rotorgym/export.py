"""Trained policies for use outside rotorgym: an :class:`~rotorgym.policies.MlpPolicy` as
self-contained C99 for a flight controller, and as an ONNX model for inference runtimes.

    policy = rotorgym.policies.MlpPolicy(layers, obs_low=lo, obs_high=hi)
    rotorgym.export.c(policy, "firmware/policy")        # rotorgym_policy.h and .c
    rotorgym.export.onnx(policy, "policy.onnx")
    rotorgym.export.observation_module({"airframe": "cf2x"}, "observation.py")

Both compute what the policy computes: the observation clipped to its box, the layers with
the hidden activation between them, the action clipped to its box. The C function is
``void rotorgym_policy(const float *obs, float *action)``: float32, the parameters in
``static const`` arrays, two buffers of the widest layer on the stack, no allocation, no
state, ``tanhf`` the only library call (link with ``-lm``). The ONNX model (opset 13) takes
``obs`` float32 ``[batch, obs_dim]`` and returns ``action`` float32 ``[batch, action_dim]``,
the clips inside the graph. Neither needs rotorgym, numpy or a Python runtime to run.

The observation the policy reads is built outside rotorgym by ``rotorgym_observation`` in
the C files (from a flight controller's state estimate, with the ENU/FLU to NED/FRD
conversions beside it) or by the numpy-only module :func:`observation_module` writes.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym

from . import _native
from .policies import MlpPolicy

__all__ = ["CExport", "c", "observation_module", "onnx"]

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
    header, source, parameter_bytes, stack_bytes = _native.export_c(_checked(policy))
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    (out / C_HEADER).write_text(header)
    (out / C_SOURCE).write_text(source)
    return CExport(out / C_HEADER, out / C_SOURCE, parameter_bytes, stack_bytes)


def onnx(policy: MlpPolicy, path: str | os.PathLike[str]) -> Path:
    """Writes ``policy`` as the ONNX model ``path`` (replaced if it exists) and returns the path."""
    model = _native.export_onnx(_checked(policy))
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_bytes(model)
    return out


_OBSERVATION_MODULE = '''"""rotorgym's observation, built outside rotorgym from a state estimate (numpy only; it
does not import rotorgym). Written by rotorgym.export.observation_module (rotorgym
{version}) for the environment keywords in ENV_KWARGS.

    obs, memory = build(estimate, setpoint, last_action, memory)

estimate: a dict, all in world NED / body FRD: "position" (m), "velocity" (m/s),
"quaternion" ([w, x, y, z], attitude body FRD -> world NED), "rates" (gyro p, q, r, rad/s).
setpoint: the reference position (NED, m) of a set point at rest; or a dict with
"position", "velocity" (m/s) and "preview" (the reference positions at t + PREVIEW_TIMES,
shape (4, 3)) for a moving reference. last_action: the action last given to the policy's
plant (the policy's previous output; zeros at the start). memory: what the observation
keeps between steps, returned for the next call: None at the episode's first call (the
reset), then what the previous call returned. With a delay d > 0 (OBSERVATION_DELAY, the
environment's observation_delay, unless delay= says otherwise) it holds the last d
observations, and build returns the one of d calls ago (the first call's until then), as the
environment does. The delay stands for the latency of a state estimate: an estimate that
already arrives late on the drone is built with delay=0, not delayed a second time.
"""

import numpy as np

ENV_KWARGS = {env_kwargs}
OBS_DIM = {obs_dim}
OBS_HIGH = np.array({obs_high}, dtype=np.float32)
PREVIEW_TIMES = {preview_times}
VELOCITY_SCALE = {velocity_scale!r}
RATE_SCALE = {rate_scale!r}
OBSERVATION_DELAY = {observation_delay}


def rotation(quaternion):
    """The rotation matrix of a quaternion [w, x, y, z] (normalized here)."""
    w, x, y, z = np.asarray(quaternion, dtype=np.float64) / np.linalg.norm(quaternion)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def build(estimate, setpoint, last_action, memory=None, delay=None):
    """(observation float32 (OBS_DIM,), memory) for one control step."""
    delay = OBSERVATION_DELAY if delay is None else int(delay)
    p = np.asarray(estimate["position"], dtype=np.float64)
    v = np.asarray(estimate["velocity"], dtype=np.float64)
    rates = np.asarray(estimate["rates"], dtype=np.float64)
    if isinstance(setpoint, dict):
        ref = np.asarray(setpoint["position"], dtype=np.float64)
        ref_velocity = np.asarray(setpoint.get("velocity", np.zeros(3)), dtype=np.float64)
        preview = np.asarray(setpoint.get("preview", np.tile(ref, (len(PREVIEW_TIMES), 1))), dtype=np.float64)
    else:
        ref = np.asarray(setpoint, dtype=np.float64)
        ref_velocity = np.zeros(3)
        preview = np.tile(ref, (len(PREVIEW_TIMES), 1))
    obs = np.concatenate(
        [
            p - ref,
            (v - ref_velocity) * VELOCITY_SCALE,
            rotation(estimate["quaternion"]).reshape(9),
            rates * RATE_SCALE,
            np.asarray(last_action, dtype=np.float64).reshape(4),
            (preview.reshape(len(PREVIEW_TIMES), 3) - p).reshape(-1),
        ]
    ).astype(np.float32)
    obs = np.clip(obs, -OBS_HIGH, OBS_HIGH)
    if delay == 0:
        return obs, memory
    queue = [obs] * delay if memory is None else list(memory)
    queue.append(obs)
    return queue.pop(0), tuple(queue)
'''


def observation_module(env_kwargs: Mapping[str, Any], path: str | os.PathLike[str]) -> Path:
    """Writes a numpy-only Python module that builds the observation of an environment made
    with ``env_kwargs`` from a state estimate: ``build(estimate, setpoint, last_action,
    memory=None) -> (obs, memory)`` (its docstring gives the inputs, NED/FRD). Its output
    equals the environment's observation for the same state. ``env_kwargs`` are recorded in
    the module (``ENV_KWARGS``) and must be JSON data; keywords the environment refuses are
    refused here, with its error."""
    try:
        kwargs_text = json.dumps(dict(env_kwargs), sort_keys=True)
    except TypeError as e:
        raise TypeError(f"env_kwargs must be JSON data (they are recorded in the module): {e}") from None
    env_id = "rotorgym/Track-v0" if "scenario" in env_kwargs else "rotorgym/Hover-v0"
    gym.make(env_id, **env_kwargs).close()
    text = _OBSERVATION_MODULE.format(
        version=_native.__version__,
        env_kwargs=repr(json.loads(kwargs_text)),
        obs_dim=_native.OBS_DIM,
        obs_high=[float(h) for h in _native.OBS_HIGH],
        preview_times=tuple(_native.OBS_PREVIEW_TIMES),
        velocity_scale=_native.OBS_VELOCITY_SCALE,
        rate_scale=_native.OBS_RATE_SCALE,
        observation_delay=int(env_kwargs.get("observation_delay", 0)),
    )
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    return out
