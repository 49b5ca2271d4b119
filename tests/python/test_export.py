"""rotorgym.export: the C99 sources compiled by the system's C compiler and the ONNX model run
by onnxruntime, each held to MlpPolicy (and to a float64 numpy forward pass) on 10,000
observations, inside and outside the observation box."""

from __future__ import annotations

import ctypes
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from test_policies import random_layers, reference

import rotorgym
from rotorgym.policies import MlpPolicy

#: The shipped students' shapes: the thesis student and the Crazyflie student.
SHAPES = [((34, 64, 64, 4), "tanh"), ((38, 256, 256, 4), "tanh"), ((34, 32, 4), "relu")]
N_OBS = 10_000


def policy_and_layers(sizes: tuple[int, ...], activation: str, seed: int = 0):
    rng = np.random.default_rng(seed)
    layers = random_layers(rng, sizes)
    lo = np.full(sizes[0], -3.0, np.float32)
    hi = np.full(sizes[0], 3.0, np.float32)
    lo[0], hi[1] = -np.inf, np.inf  # an open end on two components
    return MlpPolicy(layers, activation=activation, obs_low=lo, obs_high=hi), layers, lo, hi


def observations(dim: int, seed: int = 1) -> np.ndarray:
    # Wider than the box, so both clips act.
    return np.random.default_rng(seed).normal(0.0, 2.5, (N_OBS, dim)).astype(np.float32)


def compile_c(directory: Path) -> Path:
    cc = shutil.which("cc")
    if cc is None:  # pragma: no cover - every supported machine has one
        pytest.skip("no system C compiler (cc) on PATH")
    flags = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wdouble-promotion", "-Wvla"]
    obj = directory / "rotorgym_policy.o"
    lib = directory / "librotorgym_policy.so"
    subprocess.run([cc, *flags, "-fPIC", "-c", str(directory / "rotorgym_policy.c"), "-o", str(obj)], check=True)
    subprocess.run([cc, "-shared", str(obj), "-o", str(lib), "-lm"], check=True)
    return obj


@pytest.mark.parametrize(("sizes", "activation"), SHAPES)
def test_c_equals_the_policy(tmp_path: Path, sizes: tuple[int, ...], activation: str) -> None:
    policy, layers, lo, hi = policy_and_layers(sizes, activation)
    written = rotorgym.export.c(policy, tmp_path / "out")
    assert written.header.name == "rotorgym_policy.h" and written.source.exists()
    obj = compile_c(tmp_path / "out")
    # What the object needs from outside: tanhf for a tanh network, nothing for a ReLU one
    # (no allocation, no other library call).
    undefined = subprocess.run(["nm", "-u", str(obj)], check=True, capture_output=True, text=True).stdout.split()
    symbols = {s for s in undefined if s not in ("U", "w")}
    assert symbols <= {"tanhf"}, symbols
    assert (activation == "tanh") == ("tanhf" in symbols)

    lib = ctypes.CDLL(str(tmp_path / "out" / "librotorgym_policy.so"))
    fn = lib.rotorgym_policy
    fn.restype = None
    fn.argtypes = [ctypes.POINTER(ctypes.c_float), ctypes.POINTER(ctypes.c_float)]
    obs = observations(sizes[0])
    out = np.empty((N_OBS, sizes[-1]), np.float32)
    for k in range(N_OBS):
        fn(obs[k].ctypes.data_as(ctypes.POINTER(ctypes.c_float)), out[k].ctypes.data_as(ctypes.POINTER(ctypes.c_float)))
    assert np.max(np.abs(out - policy(obs))) <= 1e-6
    assert np.max(np.abs(out - reference(layers, obs, lo, hi, activation))) <= 2e-6
    # Sizes: every parameter is counted once, and two buffers of the widest layer.
    n_params = sum(w.size + b.size for w, b in layers) + 2 * (sizes[0] + sizes[-1])
    assert written.parameter_bytes == 4 * n_params
    assert written.stack_bytes == 2 * 4 * max(sizes)


@pytest.mark.parametrize(("sizes", "activation"), SHAPES)
def test_onnx_equals_the_policy(tmp_path: Path, sizes: tuple[int, ...], activation: str) -> None:
    ort = pytest.importorskip("onnxruntime")
    policy, layers, lo, hi = policy_and_layers(sizes, activation)
    path = rotorgym.export.onnx(policy, tmp_path / "policy.onnx")
    session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    (inp,), (outp,) = session.get_inputs(), session.get_outputs()
    assert (inp.name, outp.name) == ("obs", "action")
    assert inp.type == outp.type == "tensor(float)"
    assert inp.shape[1] == sizes[0] and outp.shape[1] == sizes[-1]
    assert isinstance(inp.shape[0], str), "the batch dimension is symbolic"
    obs = observations(sizes[0])
    (got,) = session.run(None, {"obs": obs})
    assert got.dtype == np.float32 and got.shape == (N_OBS, sizes[-1])
    # onnxruntime's MatMul sums in its own blocked order: both it and MlpPolicy are within
    # single-precision rounding of the float64 pass (at most 1.4e-6 apart measured on these
    # shapes), not within each other's last bits.
    assert np.max(np.abs(got - policy(obs))) <= 2e-6
    assert np.max(np.abs(got - reference(layers, obs, lo, hi, activation))) <= 2e-6
    (one,) = session.run(None, {"obs": obs[:1]})
    np.testing.assert_array_equal(one, got[:1])


def test_export_refuses_what_is_not_an_mlp_policy(tmp_path: Path) -> None:
    with pytest.raises(TypeError, match="MlpPolicy"):
        rotorgym.export.c(lambda obs: obs, tmp_path)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="MlpPolicy"):
        rotorgym.export.onnx(object(), tmp_path / "x.onnx")  # type: ignore[arg-type]
