"""Flies an exported rotorgym policy, unchanged, in RotorPy's Crazyflie.

Run by ``benchmarks/transfer_sim.py`` with the Python of RotorPy's own venv (``make sims``
builds it from ``requirements-sims.txt``). It imports neither rotorgym nor anything of this
package: the policy is ``DIR/policy.onnx`` (onnxruntime), its observation is built by
``DIR/observation.py`` (numpy only, written by ``rotorgym.export.observation_module``), and
``DIR/recipe.json`` gives the action mapping.

    python benchmarks/_rotorpy_fly.py < job.json > result.json     # what transfer_sim.py does
    python benchmarks/_rotorpy_fly.py --check DIR                  # the frame checks alone

Frames. RotorPy's world is z up and its body frame FLU: gravity is ``[0, 0, -m g]`` in
``Multirotor._s_dot_fn``, rotor thrust acts along ``+z_body``, rotor 1 sits at
``d (+1/√2, +1/√2, 0)`` (front left), and its ArduPilot bridge
(``rotorpy/vehicles/ardupilot_multirotor.py``) names the frames ENU and "GLU" (FLU). Its
attitude ``q`` is scipy's scalar-last ``[x, y, z, w]`` of body FLU → world ENU, and ``w``
the body rates in FLU. The conversions are rotorgym's own (``rotorgym_enu_to_ned``,
``rotorgym_flu_to_frd``, ``rotorgym_quaternion_enu_flu_to_ned_frd`` of the exported C):

* positions and velocities, ENU → NED: (x, y, z) → (y, x, −z);
* body vectors (rates), FLU → FRD: (x, y, z) → (x, −y, −z);
* attitude: q_NED,FRD = q_a ⊗ q ⊗ q_b with q_a a half turn about (1, 1, 0)/√2 and q_b a
  half turn about x (R_NED,FRD = T R_ENU,FLU D). Each map is its own inverse, so the same
  formulas take a rotorgym start (NED/FRD) into RotorPy.

So RotorPy's identity attitude (body x along world x, east) is rotorgym's yaw +90°, and
a RotorPy quadrotor that faces world +y (north) is level at yaw 0 in rotorgym.

The command. A ctbr action a ∈ [−1, 1]⁴ (rotorgym's mapping, ``src/flight/command.rs``):
collective T = (a0 + 1)/2 · 4 f_max N and body rates (p, q, r) = a[1:4] ⊙ rate_limits rad/s in
FRD, given to RotorPy's ``cmd_ctbr`` as ``cmd_thrust`` = T and ``cmd_w`` = (p, −q, −r) (FLU).
RotorPy's rate loop (``Multirotor.get_cmd_motor_speeds``) is a P loop: the commanded moment
is I · (−k_w (ω − ω_cmd)), allocated to rotor thrusts by its own mixer and to rotor speeds
through k_eta, clipped to [rotor_speed_min, rotor_speed_max], evaluated once per
``Multirotor.step`` call. ``rate_gain`` sets ``k_w``; every other parameter of its Crazyflie
(``rotorpy.vehicles.crazyflie_params``) is used unchanged, aerodynamics on.

Gusts: RotorPy's Dryden model (``rotorpy.wind.dryden_utils.DrydenWind``, the model its
``DrydenGust`` wraps), zero mean wind, updated before every physics step as
``rotorpy.simulate`` does (``DrydenGust.update`` is ``DrydenWind.getWind(dt)``, called
directly: ``rotorpy.wind.dryden_winds`` needs torch at class definition for its batched
variants, so ``DrydenWind`` is imported from ``dryden_utils`` with a placeholder ``torch``
module where torch is not installed). Its filters are driven by one U(−1, 1) sample per
step, not by white noise scaled to the step, so the gust's standard deviation is not its
``sig_wind`` argument but sig_wind × s(dt), s = 0.0146 at 500 Hz (0.3 m/s gives 4.4 mm/s).
By default (``calibrate``) the argument is therefore sig_wind = σ / s(dt), s computed
exactly from the filter's own coefficients (the impulse response's energy × 1/3), so that
each axis has the stationary standard deviation σ; and the filter runs for five of its
time constants (2 L/V; 154 s horizontally at RotorPy's 2 m altitude and V = 1 m/s) before
the episode starts, so the episode sees the stationary process rather than a gust growing
from zero.

A crash (rotorgym's termination, ``src/env/termination.rs``, where RotorPy's state allows):
a non-finite state; the ground (a corner of rotorgym's collider box for the airframe at or
below z = 0: RotorPy's own ground handling is off, so the vehicle would pass through it);
outside the flight volume (|x|, |y| > half width, altitude > ceiling); farther than the
tracking limit from the set point; or tilted past 90° (body z pointing above the horizon).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import sys
import time
import types
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from _transfer_metrics import episode_figures, reference_position, setpoint

Vec = npt.NDArray[np.float64]

#: Half turn about (1, 1, 0)/√2, [w, x, y, z]: ENU → NED.
Q_ENU_TO_NED = np.array([0.0, math.sqrt(0.5), math.sqrt(0.5), 0.0])
#: Half turn about x, [w, x, y, z]: FRD → FLU (and back).
Q_HALF_TURN_X = np.array([0.0, 1.0, 0.0, 0.0])
#: The same as matrices: T (ENU ↔ NED) and D (FLU ↔ FRD).
T_ENU_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
D_FLU_FRD = np.diag([1.0, -1.0, -1.0])


# ----------------------------------------------------------------------------- frames


def enu_to_ned(v: npt.ArrayLike) -> Vec:
    """World ENU (x east, y north, z up) → NED: (y, x, −z). Its own inverse."""
    x, y, z = np.asarray(v, dtype=np.float64)
    return np.array([y, x, -z])


def flu_to_frd(v: npt.ArrayLike) -> Vec:
    """Body FLU (x forward, y left, z up) → FRD: (x, −y, −z). Its own inverse."""
    x, y, z = np.asarray(v, dtype=np.float64)
    return np.array([x, -y, -z])


def quaternion_product(a: npt.ArrayLike, b: npt.ArrayLike) -> Vec:
    """a ⊗ b, quaternions [w, x, y, z]."""
    aw, ax, ay, az = np.asarray(a, dtype=np.float64)
    bw, bx, by, bz = np.asarray(b, dtype=np.float64)
    return np.array(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
    )


def _canonical(q: Vec) -> Vec:
    q = q / np.linalg.norm(q)
    return -q if q[0] < 0.0 else q


def rotorpy_to_ned_frd(q_xyzw: npt.ArrayLike) -> Vec:
    """RotorPy's attitude (scalar-last [x, y, z, w], body FLU → world ENU) as rotorgym's
    ([w, x, y, z], body FRD → world NED): q_a ⊗ q ⊗ q_b."""
    x, y, z, w = np.asarray(q_xyzw, dtype=np.float64)
    q = np.array([w, x, y, z])
    return _canonical(quaternion_product(quaternion_product(Q_ENU_TO_NED, q), Q_HALF_TURN_X))


def ned_frd_to_rotorpy(q_wxyz: npt.ArrayLike) -> Vec:
    """The inverse of :func:`rotorpy_to_ned_frd` (the same product: both half turns are
    their own inverse up to sign), scalar-last for RotorPy."""
    q = _canonical(quaternion_product(quaternion_product(Q_ENU_TO_NED, np.asarray(q_wxyz)), Q_HALF_TURN_X))
    return np.array([q[1], q[2], q[3], q[0]])


def rotation(q_wxyz: npt.ArrayLike) -> Vec:
    """The rotation matrix of a quaternion [w, x, y, z] (the observation module's formula)."""
    w, x, y, z = np.asarray(q_wxyz, dtype=np.float64) / np.linalg.norm(q_wxyz)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def rotation_xyzw(q_xyzw: npt.ArrayLike) -> Vec:
    """The rotation matrix of a scalar-last quaternion (RotorPy's)."""
    x, y, z, w = np.asarray(q_xyzw, dtype=np.float64)
    return rotation([w, x, y, z])


def estimate(state: Mapping[str, Any]) -> dict[str, Vec]:
    """The observation module's estimate (world NED, body FRD) of a RotorPy state."""
    return {
        "position": enu_to_ned(state["x"]),
        "velocity": enu_to_ned(state["v"]),
        "quaternion": rotorpy_to_ned_frd(state["q"]),
        "rates": flu_to_frd(state["w"]),
    }


def rotorpy_state(start: Mapping[str, Any], rotor_speed: float) -> dict[str, Vec]:
    """A RotorPy state (ENU, FLU) from a rotorgym start (NED, FRD; see transfer_sim.py),
    the rotors spinning at ``rotor_speed`` rad/s."""
    return {
        "x": enu_to_ned(start["position_ned"]),
        "v": enu_to_ned(start["velocity_ned"]),
        "q": ned_frd_to_rotorpy(start["quaternion_ned_frd"]),
        "w": flu_to_frd(start["rates_frd"]),
        "wind": np.zeros(3),
        "rotor_speeds": np.full(4, rotor_speed),
    }


def ctbr_command(action: npt.ArrayLike, f_max: float, rate_limits: Sequence[float]) -> dict[str, Any]:
    """RotorPy's ``cmd_ctbr`` control for a normalized rotorgym ctbr action: collective
    (a0 + 1)/2 · 4 f_max N, body rates a[1:4] ⊙ rate_limits (FRD) as FLU."""
    a = np.asarray(action, dtype=np.float64)
    collective = (a[0] + 1.0) / 2.0 * 4.0 * f_max
    rates_frd = a[1:4] * np.asarray(rate_limits, dtype=np.float64)
    return {"cmd_thrust": collective, "cmd_w": flu_to_frd(rates_frd)}


# ----------------------------------------------------------------------------- crash rule


@dataclass(frozen=True)
class CrashRule:
    """rotorgym's termination (NED, m) plus a tilt past 90°."""

    half_width: float
    ceiling: float
    max_tracking_error: float
    #: The collider box (x, y, z extents, m), centred on the centre of mass.
    collider: tuple[float, float, float]

    def corners(self) -> Vec:
        hx, hy, hz = (0.5 * e for e in self.collider)
        return np.array([[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])

    def cause(self, p_ned: Vec, r_ned_frd: Vec, setpoint: Vec) -> str | None:
        if not (np.all(np.isfinite(p_ned)) and np.all(np.isfinite(r_ned_frd))):
            return "non_finite"
        lowest = float(np.max(p_ned[2] + self.corners() @ r_ned_frd[2]))
        if lowest >= 0.0:
            return "ground_contact"
        if abs(p_ned[0]) > self.half_width or abs(p_ned[1]) > self.half_width or -p_ned[2] > self.ceiling:
            return "out_of_bounds"
        if float(np.linalg.norm(p_ned - setpoint)) > self.max_tracking_error:
            return "lost_reference"
        if r_ned_frd[2, 2] < 0.0:
            return "tilt_over_90"
        return None


# ----------------------------------------------------------------------------- RotorPy


def dryden_wind_class() -> type:
    """RotorPy's numpy Dryden model, ``rotorpy.wind.dryden_utils.DrydenWind`` (its module
    imports torch for the batched variants only; a placeholder stands in where torch is
    missing, removed again after the import)."""
    try:
        import torch  # noqa: F401
    except ImportError:
        sys.modules["torch"] = types.ModuleType("torch")
        try:
            from rotorpy.wind.dryden_utils import DrydenWind
        finally:
            del sys.modules["torch"]
    else:
        from rotorpy.wind.dryden_utils import DrydenWind
    return DrydenWind  # type: ignore[no-any-return]


def unit_gust_std(gust: Any, h: float) -> float:
    """The stationary standard deviation of one of RotorPy's discrete gust filters
    (``GustModelBase``, its coefficients as ``run`` computes them) at step ``h``: its input
    is one U(−1, 1) sample per step (variance 1/3), so the output variance is the impulse
    response's energy / 3."""
    from scipy.signal import lfilter

    c1 = 1.0 + 2 * gust.delta / h + 4 * gust.gamma / h / h
    c2 = 2.0 - 8 * gust.gamma / h / h
    c3 = 1.0 - 2 * gust.delta / h + 4 * gust.gamma / h / h
    b = [gust.alpha + 2 * gust.beta / h, 2 * gust.alpha, gust.alpha - 2 * gust.beta / h]
    n = max(100_000, round(40 * gust.delta / h))  # 20 time constants of the (1 + c s)^2 poles
    impulse = np.zeros(n)
    impulse[0] = 1.0
    response = lfilter(b, [c1, c2, c3], impulse)
    return float(np.sqrt(np.sum(response**2) / 3.0))


@dataclass
class Gusts:
    """RotorPy's Dryden wind at one physics step ``h``: ``sample()`` is ``getWind(h)``."""

    sigma: float
    altitude: float
    h: float
    calibrate: bool = True
    warm_up_time_constants: float = 5.0

    def __post_init__(self) -> None:
        wind_class = dryden_wind_class()
        unit = wind_class(0.0, 0.0, 0.0, 1.0, 1.0, 1.0, self.altitude)
        gusts = (unit.wx_gust, unit.wy_gust, unit.wz_gust)
        #: Standard deviation per unit of RotorPy's sig_wind, per axis, at this step.
        self.unit_std = [unit_gust_std(g, self.h) for g in gusts]
        #: What RotorPy's sig_wind is given.
        self.sig_wind = [self.sigma / s if self.calibrate else self.sigma for s in self.unit_std]
        #: Longest filter time constant, s.
        self.time_constant = max(g.delta / 2.0 for g in gusts)
        self.wind = wind_class(0.0, 0.0, 0.0, *self.sig_wind, self.altitude)

    @property
    def warm_up_s(self) -> float:
        """How long the filters run before an episode (none uncalibrated: RotorPy's own start), s."""
        return self.warm_up_time_constants * self.time_constant if self.calibrate else 0.0

    def warm_up(self) -> None:
        for _ in range(round(self.warm_up_s / self.h)):
            self.wind.getWind(self.h)

    def sample(self) -> Vec:
        return np.asarray(self.wind.getWind(self.h), dtype=np.float64)

    def describe(self) -> dict[str, Any]:
        return {
            "sigma_m_s": self.sigma,
            "altitude_m": self.altitude,
            "physics_step_s": self.h,
            "calibrated": self.calibrate,
            "rotorpy_std_per_unit_sig_wind": self.unit_std,
            "rotorpy_sig_wind": self.sig_wind,
            "stationary_std_m_s": [s * k for s, k in zip(self.sig_wind, self.unit_std)],
            "longest_time_constant_s": self.time_constant,
            "warm_up_s": self.warm_up_s,
        }


def crazyflie_params() -> dict[str, Any]:
    """RotorPy's Crazyflie parameters (a copy)."""
    from rotorpy.vehicles.crazyflie_params import quad_params

    return dict(quad_params)


def hover_rotor_speed(params: Mapping[str, Any]) -> float:
    """The rotor speed (rad/s) at which four rotors carry RotorPy's Crazyflie."""
    return math.sqrt(params["mass"] * 9.81 / (params["num_rotors"] * params["k_eta"]))


def params_json(params: Mapping[str, Any]) -> dict[str, Any]:
    """The parameters as JSON data, with the arm length and thrust bound derived."""
    out: dict[str, Any] = {}
    for k, v in params.items():
        if isinstance(v, dict):
            out[k] = {kk: np.asarray(vv).tolist() for kk, vv in v.items()}
        else:
            out[k] = np.asarray(v).tolist()
    out["arm_m"] = float(np.linalg.norm(next(iter(params["rotor_pos"].values()))))
    out["f_max_per_rotor_N"] = float(params["k_eta"] * params["rotor_speed_max"] ** 2)
    out["hover_rotor_speed_rad_s"] = hover_rotor_speed(params)
    return out


def make_vehicle(params: Mapping[str, Any], rate_gain: float, tau_m: float | None = None) -> Any:
    """RotorPy's Multirotor with its Crazyflie, ``cmd_ctbr``, aerodynamics on, and the
    rate-loop P gain ``k_w`` = ``rate_gain`` (1/s); ``tau_m`` (s) replaces its motor time
    constant where given."""
    from rotorpy.vehicles.multirotor import Multirotor

    p = dict(params)
    p["k_w"] = float(rate_gain)
    if tau_m is not None:
        p["tau_m"] = float(tau_m)
    return Multirotor(p, control_abstraction="cmd_ctbr", aero=True, enable_ground=False)


def load_observation(policy_dir: Path) -> types.ModuleType:
    """The policy's ``observation.py`` as a module."""
    spec = importlib.util.spec_from_file_location("rotorgym_policy_observation", policy_dir / "observation.py")
    if spec is None or spec.loader is None:
        raise FileNotFoundError(policy_dir / "observation.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def load_policy(policy_dir: Path) -> Callable[[npt.NDArray[np.float32]], npt.NDArray[np.float32]]:
    """``DIR/policy.onnx`` on one CPU thread: obs (obs_dim,) → action (4,)."""
    import onnxruntime as ort

    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    options.inter_op_num_threads = 1
    session = ort.InferenceSession(str(policy_dir / "policy.onnx"), options, providers=["CPUExecutionProvider"])

    def act(obs: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]:
        out = session.run(["action"], {"obs": np.asarray(obs, np.float32).reshape(1, -1)})
        return np.asarray(out[0][0], np.float32)

    return act


# ----------------------------------------------------------------------------- checks


def check_frames(observation: types.ModuleType | None = None) -> dict[str, float]:
    """Holds the conversions to what they must mean; raises AssertionError otherwise.
    Returns the largest deviations found. With ``observation`` (the policy's module) the
    static cases go through its ``build`` too."""
    from scipy.spatial.transform import Rotation

    worst: dict[str, float] = {}

    def close(name: str, got: npt.ArrayLike, want: npt.ArrayLike, tol: float = 1e-12) -> None:
        err = float(np.max(np.abs(np.asarray(got, dtype=np.float64) - np.asarray(want, dtype=np.float64))))
        worst[name] = max(worst.get(name, 0.0), err)
        assert err <= tol, f"{name}: off by {err:.3g}\n got {np.asarray(got)}\n want {np.asarray(want)}"

    rng = np.random.default_rng(0)
    for _ in range(200):  # the quaternion map is the matrix change of frames, and invertible
        q = Rotation.random(random_state=rng).as_quat()  # scalar-last
        close("R_ned_frd = T R_enu_flu D", rotation(rotorpy_to_ned_frd(q)), T_ENU_NED @ rotation_xyzw(q) @ D_FLU_FRD)
        back = ned_frd_to_rotorpy(rotorpy_to_ned_frd(q))
        close("round trip", rotation_xyzw(back), rotation_xyzw(q))
        v = rng.normal(size=3)
        close("vectors round trip", enu_to_ned(enu_to_ned(v)), v)
        close("T matrix", enu_to_ned(v), T_ENU_NED @ v)
        close("D matrix", flu_to_frd(v), D_FLU_FRD @ v)

    north = Rotation.from_euler("z", 90.0, degrees=True)  # body x along world +y (north)
    level: dict[str, Any] = {"x": np.array([1.0, 2.0, 1.5]), "v": np.zeros(3), "q": north.as_quat(), "w": np.zeros(3)}
    est = estimate(level)
    close("level north: attitude", rotation(est["quaternion"]), np.eye(3))
    close("level north: position", est["position"], [2.0, 1.0, -1.5])
    close("level north: rates", est["rates"], np.zeros(3))
    est = estimate({**level, "q": np.array([0.0, 0.0, 0.0, 1.0])})  # RotorPy's identity faces east
    close(
        "identity faces east (yaw +90°)",
        rotation(est["quaternion"]),
        Rotation.from_euler("z", 90, degrees=True).as_matrix(),
    )

    phi = 0.3  # roll right in FRD: the right side (FRD +y, FLU −y) goes down
    rolled = {**level, "q": (north * Rotation.from_euler("x", phi)).as_quat(), "w": np.array([0.7, 0.0, 0.0])}
    est = estimate(rolled)
    r = rotation(est["quaternion"])
    close("roll right: attitude", r, Rotation.from_euler("x", phi).as_matrix())
    assert r[2, 1] > 0.0, "roll right: the FRD y axis must point down (positive NED z)"
    close("roll right: rate", est["rates"], [0.7, 0.0, 0.0])
    right_flu = rotation_xyzw(rolled["q"]) @ np.array([0.0, -1.0, 0.0])  # RotorPy's body right, in ENU
    assert right_flu[2] < 0.0, "roll right: RotorPy's right side must be below its centre"
    close("pitch up, yaw right: rates", estimate({**level, "w": np.array([0.0, -0.4, -0.2])})["rates"], [0.0, 0.4, 0.2])

    if observation is not None:
        obs, _ = observation.build(estimate(level), enu_to_ned(level["x"]), np.zeros(4), delay=0)
        block = np.asarray(obs[6:15], dtype=np.float64).reshape(3, 3)
        close("observation: level north rotation block", block, np.eye(3), 1e-7)
        close("observation: level north rates", obs[15:18], np.zeros(3))
        close("observation: at the set point", obs[0:3], np.zeros(3))
        obs, _ = observation.build(estimate(rolled), enu_to_ned(level["x"]), np.zeros(4), delay=0)
        close("observation: roll right block", np.asarray(obs[6:15]).reshape(3, 3), r, 1e-7)
        assert obs[15] > 0.0 and obs[11] < 0.0 and obs[13] > 0.0, "observation: roll right signs"

    params = crazyflie_params()
    hover = hover_rotor_speed(params)
    start = {
        "position_ned": np.array([0.0, 0.0, -1.0]),
        "velocity_ned": np.zeros(3),
        "quaternion_ned_frd": np.array([1.0, 0.0, 0.0, 0.0]),
        "rates_frd": np.zeros(3),
    }
    mg = params["mass"] * 9.81
    # An FRD rate command of +1 rad/s on one axis, sent as FLU, from level hover at yaw 0:
    # the gyro (FRD) must show it, and the quadrotor drift east (roll right), drift south
    # (pitch up, thrust tilted back) or turn its nose east (yaw right, clockwise from above).
    for axis, (name, moved, sign) in enumerate(
        (("roll right", "east velocity", 1.0), ("pitch up", "north velocity", -1.0), ("yaw right", "heading", 1.0))
    ):
        vehicle = make_vehicle(params, 200.0)
        s = rotorpy_state(start, hover)
        assert np.allclose(rotation(estimate(s)["quaternion"]), np.eye(3)), "start: level at yaw 0"
        rates = np.zeros(3)
        rates[axis] = 1.0
        control = {"cmd_thrust": mg, "cmd_w": flu_to_frd(rates)}
        for _ in range(100):  # 0.2 s at 500 Hz
            s = vehicle.step(s, control, 0.002)
        e = estimate(s)
        seen = {"east velocity": e["velocity"][1], "north velocity": e["velocity"][0]}
        seen["heading"] = rotation(e["quaternion"])[1, 0]  # sin ψ
        assert e["rates"][axis] > 0.5 and sign * seen[moved] > 0.0, f"RotorPy flown by an FRD {name} command: {e}"
    vehicle = make_vehicle(params, 200.0)
    s = rotorpy_state(start, hover)
    for _ in range(100):
        s = vehicle.step(s, {"cmd_thrust": 0.0, "cmd_w": np.zeros(3)}, 0.002)
    assert estimate(s)["velocity"][2] > 0.5, "RotorPy without thrust must fall (NED z velocity down)"
    return worst


# ----------------------------------------------------------------------------- flight


def fly(
    start: Mapping[str, Any],
    *,
    act: Callable[[npt.NDArray[np.float32]], npt.NDArray[np.float32]],
    observation: types.ModuleType,
    params: Mapping[str, Any],
    rate_gain: float,
    tau_m: float | None,
    gust_sigma: float,
    wind_altitude: float,
    calibrate_gusts: bool,
    physics_hz: float,
    dt: float,
    steps: int,
    f_max: float,
    rate_limits: Sequence[float],
    rule: CrashRule,
) -> dict[str, Any]:
    """One episode from ``start`` (a Hover-v0 start, or a Track-v0 start with its reference;
    see ``_transfer_metrics.py``): the policy's command held over each control period of
    ``dt`` s, RotorPy integrating at ``physics_hz``. Errors are p − p_ref at the start and
    after each control step (as rotorgym's info["state"] after each env step)."""
    steps = int(start.get("steps", steps))  # a Track-v0 start has its scenario's length
    substeps = round(dt * physics_hz)
    if substeps < 1 or abs(substeps / physics_hz - dt) > 1e-12:
        raise ValueError(f"dt = {dt} s is not a whole number of {physics_hz:g} Hz physics steps")
    h = dt / substeps
    seed = int(start["seed"])
    np.random.seed(seed)  # RotorPy's Dryden model and motor noise draw from numpy's global stream
    wind = Gusts(gust_sigma, wind_altitude, h, calibrate_gusts) if gust_sigma else None
    if wind is not None:
        wind.warm_up()
    vehicle = make_vehicle(params, rate_gain, tau_m)
    state = rotorpy_state(start, hover_rotor_speed(params))
    if wind is not None:
        state["wind"] = wind.sample()
    last_action = np.zeros(4, np.float32)
    memory = None
    errors: list[Vec] = [enu_to_ned(state["x"]) - reference_position(start, 0)]
    winds: list[Vec] = []
    max_tilt = 0.0
    cause: str | None = None
    saturated = 0
    for k in range(steps):
        obs, memory = observation.build(estimate(state), setpoint(start, k), last_action, memory)
        action = act(obs)
        control = ctbr_command(action, f_max, rate_limits)
        saturated += int(np.any(np.abs(action) >= 1.0))
        for _ in range(substeps):
            if wind is not None:
                state["wind"] = wind.sample()
                winds.append(state["wind"])
            state = vehicle.step(state, control, h)
        last_action = action
        est = estimate(state)
        r = rotation(est["quaternion"])
        max_tilt = max(max_tilt, math.degrees(math.acos(max(-1.0, min(1.0, r[2, 2])))))
        ref = reference_position(start, k + 1)
        cause = rule.cause(est["position"], r, ref)
        errors.append(est["position"] - ref)
        if cause is not None:
            break
    out: dict[str, Any] = {
        "seed": seed,
        **({"scenario": start["scenario"]} if "scenario" in start else {}),
        **episode_figures(errors, steps, cause),
        "t_end": round((len(errors) - 1) * dt, 9),
        "max_tilt_deg": max_tilt,
        "saturated_steps": saturated,
    }
    if winds:
        w = np.array(winds)
        out["wind_mean_m_s"] = w.mean(axis=0).tolist()  # ENU
        out["wind_rms_m_s"] = np.sqrt(np.mean(w**2, axis=0)).tolist()
    return out


def run(job: Mapping[str, Any]) -> dict[str, Any]:
    """Every configuration of ``job`` (see transfer_sim.py) on every start."""
    from importlib.metadata import version

    policy_dir = Path(job["policy_dir"])
    observation = load_observation(policy_dir)
    act = load_policy(policy_dir)
    checks = check_frames(observation)
    params = crazyflie_params()
    rule = CrashRule(**job["crash_rule"])
    rows = []
    for config in job["configs"]:
        tick = time.perf_counter()
        episodes = [
            fly(
                start,
                act=act,
                observation=observation,
                params=params,
                rate_gain=config["rate_gain"],
                tau_m=config.get("tau_m"),
                gust_sigma=config["gust_sigma"],
                wind_altitude=job["wind_altitude"],
                calibrate_gusts=job.get("calibrate_gusts", True),
                physics_hz=job["physics_hz"],
                dt=job["dt"],
                steps=job["steps"],
                f_max=job["f_max"],
                rate_limits=job["rate_limits"],
                rule=rule,
            )
            for start in job["starts"]
        ]
        row = {**config, "episodes": episodes, "wall_s": time.perf_counter() - tick}
        if config["gust_sigma"]:
            h = job["dt"] / round(job["dt"] * job["physics_hz"])
            row["gusts"] = Gusts(
                config["gust_sigma"], job["wind_altitude"], h, job.get("calibrate_gusts", True)
            ).describe()
            winds = np.array([e["wind_rms_m_s"] for e in episodes])
            row["gusts"]["flown_rms_m_s"] = np.sqrt(np.mean(winds**2, axis=0)).tolist()
        rows.append(row)
    return {
        "rotorpy_version": version("rotorpy"),
        "onnxruntime_version": version("onnxruntime"),
        "numpy_version": np.__version__,
        "scipy_version": version("scipy"),
        "python": sys.version.split()[0],
        "crazyflie_params": params_json(params),
        "integrator": "scipy.integrate.solve_ivp RK45 (Multirotor's default) over each physics step",
        "frame_checks": checks,
        "rows": rows,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--check", type=Path, default=None, metavar="DIR", help="run the frame checks only")
    args = parser.parse_args()
    if args.check is not None:
        worst = check_frames(load_observation(args.check))
        print(json.dumps({"frame_checks": worst}))
        return
    print(json.dumps(run(json.load(sys.stdin))))


if __name__ == "__main__":
    main()
