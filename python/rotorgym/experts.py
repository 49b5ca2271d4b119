"""Expert policies: the thesis controllers, in Rust, acting in an environment's action space.

    expert = rotorgym.experts.make("nmpc", env)
    obs, info = env.reset(seed=0)
    action = expert(obs, info)

Names: ``mpc`` (linear MPC, ch. 3), ``sdre`` (ch. 4), ``nmpc`` (SDC-based nonlinear MPC,
ch. 5), ``blended`` (alpha NMPC + (1 - alpha) SDRE, ch. 6). Keyword overrides: ``q``, ``r``,
``q_diag`` (12), ``r_diag`` (4), ``horizon``, ``control_horizon``, ``alpha``, ``max_iter``,
``clarabel_every_step``, ``qp_solver`` (``"clarabel"``, the default, or ``"active_set"``: the
exact active-set solve of the box-constrained QP, certified by its KKT conditions, about 4x
cheaper for the NMPC on random references), ``max_roll``, ``max_pitch``, ``max_yaw_error`` (rad, default 0.3: the
largest yaw error the controllers act on; they plan in the quadrotor's heading frame, so any
initial yaw is recovered), ``pitch_guard`` (rad, default 1.3: from this |theta| on the
fallback law acts). With sensor noise in the environment the expert sees only
``info["measurement"]`` and filters it with a Kalman observer.

Episodes and the applied input: the expert resets itself at the first step of every episode,
and within an episode takes ``info["thrust"]`` (or :meth:`Expert.observe`) as the input that
was applied, so that under DAgger its previous input and observer follow the student's
actions. On lagging motors (``motor_time_constant`` > 0) it also takes ``info["rotor_speed"]``
(thrusts F = k_f omega^2) as the rotors' state it plans from, in place of its own estimate,
which under DAgger would echo its own commands instead of the student's. Every state gives a
finite action in the action space; what the controller cannot
act on goes through its fallback (saturated hover LQR), counted in ``diagnostics``.

On a native vector env (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``
or :class:`rotorgym.vector.QuadrotorVectorEnv`), :func:`make` returns a :class:`BatchExpert`:
one expert per env, all labelled in one call inside Rust on every core with the GIL released,
each env's action equal bit for bit to a single expert's on that env alone::

    venv = gym.make_vec("rotorgym/Track-v0", 1024, vectorization_mode="vector_entry_point", scenario="random")
    expert = rotorgym.experts.make("nmpc", venv)
    obs, info = venv.reset(seed=0)
    actions = expert(obs, info)          # (1024, 4)

Experts act in the environment's action mode: in ``ctbr`` and ``attitude`` they command what
makes the inner loops reproduce their planned rotor thrusts. Under ``randomize=`` they plan
on the nominal plant; ``known_plant=True`` makes a privileged expert that plans on each
episode's true plant (its controller is rebuilt when the plant changes).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, cast

import gymnasium as gym
import numpy as np

from . import _native
from .envs import QuadrotorEnv
from .vector import QuadrotorVectorEnv

__all__ = ["NAMES", "BatchExpert", "Expert", "make"]

#: Expert names accepted by :func:`make`.
NAMES: tuple[str, ...] = tuple(_native.CONTROLLERS)


def _inputs(
    info: dict[str, Any], as_array: Callable[..., np.ndarray]
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """The expert's inputs from an env's ``info``, as float64 arrays made by ``as_array``: the
    state it sees (the measurement when there is one), the applied thrust and the rotor
    speeds (each ``None`` where the info has none)."""
    state = as_array(info.get("measurement", info["state"]), dtype=np.float64)
    applied = info.get("thrust")
    if applied is not None:
        applied = as_array(applied, dtype=np.float64)
    speed = info.get("rotor_speed")
    if speed is not None:
        speed = as_array(speed, dtype=np.float64)
    return state, applied, speed


class Expert:
    """A controller acting on ``(obs, info)``; see :func:`make`."""

    def __init__(self, name: str, env: gym.Env, known_plant: bool = False, **overrides: Any) -> None:
        base = env.unwrapped
        if not isinstance(base, QuadrotorEnv):
            raise TypeError(f"experts need a rotorgym environment, got {type(base).__name__}")
        self._env = base
        self._native = _native.NativeExpert(name, base._native, known_plant, **overrides)
        self.name = name
        self.known_plant = known_plant

    def __call__(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The action (float32, in [-1, 1]^4) for the state in ``info`` at ``info["t"]``.

        At the first step of an episode (after ``env.reset()``) the expert starts afresh by
        itself, as :meth:`reset` would. Within an episode it takes ``info["thrust"]`` (the
        rotor thrusts really applied over the last step, e.g. a student's action under
        DAgger) as its previous input and as its observer's input, and on lagging motors
        ``info["rotor_speed"]`` as the rotor thrusts it plans from; ask it once per step.
        Any state gives a finite action: one the controller cannot act on (NaN or inf,
        |theta| beyond its guard) takes the fallback law, counted in :attr:`diagnostics`."""
        state, applied, speed = _inputs(info, np.asarray)
        action, _thrust = self._native.act(self._env._native, state, float(info["t"]), applied, speed)
        return action

    def observe(self, applied_thrust: np.ndarray) -> None:
        """Report the rotor thrusts (N) applied since the expert's last action, for an info
        without ``"thrust"``; the next action in the episode takes them as its previous
        input (``info["thrust"]``, when given, is reported the same way)."""
        self._native.observe(np.asarray(applied_thrust, dtype=np.float64))

    def reset(self) -> None:
        """Forget the previous input, the state estimate and the diagnostics (done by itself
        at the first step of every episode)."""
        self._native.reset()

    @property
    def planned_rotor_thrust(self) -> np.ndarray | None:
        """The rotor thrusts (N) the last action was planned from, for an expert planning
        with lagging motors (measured, ``info["rotor_speed"]``, or its own estimate); None
        otherwise or before the first action."""
        return self._native.planned_rotor_thrust

    @property
    def last_solve_time(self) -> float:
        """Wall time of the last solve, s."""
        return self._native.last_solve_time

    @property
    def solve_times(self) -> np.ndarray:
        """Wall time of every solve since reset (the last 65,536 at most), s."""
        return self._native.solve_times

    @property
    def diagnostics(self) -> dict[str, Any]:
        """Last solve time (s), iterations, solver status, fallback flag and count."""
        return _diagnostics(
            self._native, ("last_solve_time", "iterations", "status", "last_was_fallback", "fallback_count")
        )


def _diagnostics(native: Any, names: tuple[str, ...]) -> dict[str, Any]:
    """The native expert's diagnostics `names`, read as a dict."""
    return {name: getattr(native, name) for name in names}


class BatchExpert:
    """One expert per env of a native vector env, labelled together in Rust; see :func:`make`."""

    def __init__(self, name: str, venv: QuadrotorVectorEnv, known_plant: bool = False, **overrides: Any) -> None:
        self._venv = venv
        self._native = _native.NativeBatchExpert(name, venv._native, known_plant, **overrides)
        self.name = name
        self.known_plant = known_plant
        self.num_envs = venv.num_envs

    def __call__(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The actions (N, 4) float32 in [-1, 1] for the states in the vector env's ``info``
        (``info["measurement"]`` with sensor noise on) at ``info["t"]``.

        As :meth:`Expert.__call__`, env by env: each env's expert starts afresh at that env's
        episode start (autoresets included), takes ``info["thrust"]`` as the input that
        was applied over the last step and, on lagging motors, ``info["rotor_speed"]`` as
        the rotor thrusts it plans from. Ask it once per step."""
        return self.act(info)[0]

    def act(self, info: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
        """(actions (N, 4), planned rotor thrusts (N, 4) in N) for the vector env's ``info``."""
        state, applied, speed = _inputs(info, np.ascontiguousarray)
        t = np.ascontiguousarray(info["t"], dtype=np.float64)
        return self._native.act(self._venv._native, state, t, applied, speed)

    def observe(self, applied_thrust: np.ndarray) -> None:
        """Report the rotor thrusts (N, 4; newtons) applied since the last action, for an
        info without ``"thrust"``."""
        self._native.observe(np.ascontiguousarray(applied_thrust, dtype=np.float64))

    def reset(self) -> None:
        """Forget every env's previous input, state estimate and diagnostics (done by itself
        at each env's episode start)."""
        self._native.reset()

    @property
    def diagnostics(self) -> dict[str, np.ndarray]:
        """Per env (N,): last solve time (s), iterations, fallback flag and count."""
        return _diagnostics(self._native, ("last_solve_time", "iterations", "last_was_fallback", "fallback_count"))


def make(
    name: str, env: gym.Env[Any, Any] | gym.vector.VectorEnv[Any, Any, Any], known_plant: bool = False, **overrides: Any
) -> Expert | BatchExpert:
    """The expert ``name`` (one of :data:`NAMES`) for ``env``: an :class:`Expert` for a
    rotorgym env (wrapped or not), a :class:`BatchExpert` for a native vector env (wrapped or
    not). ``known_plant=True`` plans on each episode's true (randomized) plant."""
    base = getattr(env, "unwrapped", env)
    if isinstance(base, QuadrotorVectorEnv):
        return BatchExpert(name, base, known_plant=known_plant, **overrides)
    return Expert(name, cast("gym.Env[Any, Any]", env), known_plant=known_plant, **overrides)
