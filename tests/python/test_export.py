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
    # Measured 1.13e-6 at most (the 256-wide student), float32 against float64.
    assert np.max(np.abs(out - reference(layers, obs, lo, hi, activation))) <= 1.25 * 1.13e-6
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
    # single-precision rounding of the float64 pass (at most 1.32e-6 apart measured on these
    # shapes), not within each other's last bits.
    assert np.max(np.abs(got - policy(obs))) <= 1.25 * 1.32e-6
    assert np.max(np.abs(got - reference(layers, obs, lo, hi, activation))) <= 1.25 * 1.19e-6
    (one,) = session.run(None, {"obs": obs[:1]})
    np.testing.assert_array_equal(one, got[:1])


def test_observation_module_refuses_what_the_env_refuses(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="not_a_keyword"):
        rotorgym.export.observation_module({"not_a_keyword": 1}, tmp_path / "a.py")
    with pytest.raises(ValueError, match="observation_delay"):
        rotorgym.export.observation_module({"observation_delay": 101}, tmp_path / "b.py")
    with pytest.raises(TypeError, match="JSON"):
        rotorgym.export.observation_module({"wind": object()}, tmp_path / "c.py")
    assert not list(tmp_path.iterdir())


def test_export_refuses_what_is_not_an_mlp_policy(tmp_path: Path) -> None:
    with pytest.raises(TypeError, match="MlpPolicy"):
        rotorgym.export.c(lambda obs: obs, tmp_path)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="MlpPolicy"):
        rotorgym.export.onnx(object(), tmp_path / "x.onnx")  # type: ignore[arg-type]


# --- the observation outside rotorgym -------------------------------------------------

#: x east, y north, z up <-> x north, y east, z down (the same map both ways).
ENU_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: body x forward, y left, z up <-> x forward, y right, z down.
FLU_FRD = np.diag([1.0, -1.0, -1.0])


def flown_states(env_kwargs: dict, steps: int = 150, seed: int = 3):
    """(estimate in NED/FRD, set point, last action, the env's observation) at the reset and
    after each step of random actions on Hover-v0, from the env's own truth."""
    import gymnasium as gym

    env = gym.make("rotorgym/Hover-v0", **env_kwargs)
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    last = np.zeros(4, np.float32)
    out = []
    for _ in range(steps):
        s, q = info["state"], info["quaternion"]
        estimate = {"position": s[0:3], "velocity": matrix(q) @ s[6:9], "quaternion": q, "rates": s[9:12]}
        out.append((estimate, info["reference"], last.copy(), obs))
        last = rng.uniform(-0.3, 0.3, 4).astype(np.float32)
        obs, _, terminated, truncated, info = env.step(last)
        if terminated or truncated:
            break
    env.close()
    return out


@pytest.mark.parametrize(
    "env_kwargs", [{}, {"airframe": "cf2x", "action_mode": "ctbr"}, {"airframe": "cf2x", "observation_delay": 3}]
)
def test_observation_module_equals_the_env_observation(tmp_path: Path, env_kwargs: dict) -> None:
    import importlib.util
    import sys

    path = rotorgym.export.observation_module(env_kwargs, tmp_path / "observation.py")
    # It runs where rotorgym is not installed: nothing of rotorgym is imported by it.
    check = f"import runpy, sys; runpy.run_path({str(path)!r}); assert not [m for m in sys.modules if 'rotorgym' in m]"
    subprocess.run([sys.executable, "-I", "-c", check], check=True)
    spec = importlib.util.spec_from_file_location("exported_observation", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.ENV_KWARGS == env_kwargs
    states = flown_states(env_kwargs)
    assert len(states) > 100
    memory = None
    for estimate, setpoint, last, obs in states:
        # A moving reference given at rest is the set point.
        still = {"position": setpoint, "velocity": np.zeros(3), "preview": np.tile(setpoint, (4, 1))}
        np.testing.assert_array_equal(
            module.build(estimate, still, last, memory)[0], module.build(estimate, setpoint, last, memory)[0]
        )
        undelayed, _ = module.build(estimate, setpoint, last, None, delay=0)
        built, memory = module.build(estimate, setpoint, last, memory)
        if module.OBSERVATION_DELAY == 0:
            np.testing.assert_array_equal(undelayed, built)
        assert built.dtype == np.float32
        assert (memory is None) == (env_kwargs.get("observation_delay", 0) == 0)
        # The same float64 arithmetic as the environment's, cast once: equal.
        np.testing.assert_array_equal(built, obs)


#: Half turns: about (1, 1, 0)/sqrt 2 (ENU <-> NED) and about x (FLU <-> FRD).
Q_ENU_NED = np.array([0.0, 1 / np.sqrt(2), 1 / np.sqrt(2), 0.0])
Q_X = np.array([0.0, 1.0, 0.0, 0.0])


@pytest.mark.parametrize("world", ["enu", "zup_forward"])
def test_c_observation_equals_the_env_observation_from_z_up_frames(tmp_path: Path, world: str) -> None:
    policy, _, _, _ = policy_and_layers((34, 64, 64, 4), "tanh")
    rotorgym.export.c(policy, tmp_path)
    compile_c(tmp_path)
    lib = ctypes.CDLL(str(tmp_path / "librotorgym_policy.so"))
    f = ctypes.POINTER(ctypes.c_float)

    def ptr(a: np.ndarray):
        return a.ctypes.data_as(f)

    for name in (
        "rotorgym_enu_to_ned",
        "rotorgym_flu_to_frd",
        "rotorgym_quaternion_enu_flu_to_ned_frd",
        "rotorgym_quaternion_flu_to_frd",
    ):
        getattr(lib, name).argtypes = [f, f]
    lib.rotorgym_observation.argtypes = [f] * 9
    # The world map (its own inverse), its C helper and the attitude's.
    if world == "enu":
        t_world, to_ned, q_to_ned = ENU_NED, lib.rotorgym_enu_to_ned, lib.rotorgym_quaternion_enu_flu_to_ned_frd
        q_a = Q_ENU_NED
    else:
        t_world, to_ned, q_to_ned = FLU_FRD, lib.rotorgym_flu_to_frd, lib.rotorgym_quaternion_flu_to_frd
        q_a = Q_X
    for estimate, setpoint, last, obs in flown_states({"airframe": "cf2x", "action_mode": "ctbr"}):
        # The estimate as a z-up flight stack keeps it (the inverse of the C conversion: the
        # half turns are their own inverses up to sign), then converted by the C helpers.
        q_up = quat_product(quat_product(q_a, np.asarray(estimate["quaternion"], np.float64)), Q_X)
        up = {
            "position": (t_world @ estimate["position"]).astype(np.float32),
            "velocity": (t_world @ estimate["velocity"]).astype(np.float32),
            "rates": (FLU_FRD @ estimate["rates"]).astype(np.float32),
            "quaternion": q_up.astype(np.float32),
        }
        ned = {k: np.empty(4 if k == "quaternion" else 3, np.float32) for k in up}
        to_ned(ptr(up["position"]), ptr(ned["position"]))
        to_ned(ptr(up["velocity"]), ptr(ned["velocity"]))
        lib.rotorgym_flu_to_frd(ptr(up["rates"]), ptr(ned["rates"]))
        q_to_ned(ptr(up["quaternion"]), ptr(ned["quaternion"]))
        built = np.empty(34, np.float32)
        lib.rotorgym_observation(
            ptr(ned["position"]),
            ptr(ned["velocity"]),
            ptr(ned["quaternion"]),
            ptr(ned["rates"]),
            ptr(np.asarray(setpoint, np.float32)),
            None,
            None,
            ptr(np.asarray(last, np.float32)),
            ptr(built),
        )
        # Float32 arithmetic on float32 inputs against the env's float64 cast once:
        # measured 1.5e-7 at most.
        np.testing.assert_allclose(built, obs, rtol=0, atol=1.25 * 1.5e-7)


def quat_product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b of quaternions [w, x, y, z]."""
    w1, v1, w2, v2 = a[0], np.asarray(a[1:]), b[0], np.asarray(b[1:])
    return np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])


def test_quaternion_conversions_are_the_frame_changes() -> None:
    """The C conversions' formulas, q_ned_frd = q_enu_to_ned * q * q_frd_to_flu and
    qx * q * qx, are the frame changes ENU_NED R FLU_FRD and FLU_FRD R FLU_FRD for random
    attitudes."""
    rng = np.random.default_rng(0)
    for _ in range(100):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        enu = quat_product(quat_product(Q_ENU_NED, q), Q_X)
        np.testing.assert_allclose(matrix(enu), ENU_NED @ matrix(q) @ FLU_FRD, atol=1e-12)
        zup = quat_product(quat_product(Q_X, q), Q_X)
        np.testing.assert_allclose(matrix(zup), FLU_FRD @ matrix(q) @ FLU_FRD, atol=1e-12)


def matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
