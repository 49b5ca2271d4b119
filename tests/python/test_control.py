"""dare/lqr against scipy, and the expert and rollout API."""

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import scipy.linalg

import rotorgym

FIXTURES = Path(__file__).parents[1] / "fixtures"


def _hover():
    ref = json.loads((FIXTURES / "lqr_hover_reference.json").read_text())
    return {k: np.array(ref[k]) for k in ("A_d", "B_d", "Q", "R", "P", "K")}


def _rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


def test_dare_and_lqr_match_scipy_on_the_hover_model():
    h = _hover()
    A, B, Q, R = h["A_d"], h["B_d"], h["Q"], h["R"]
    p_scipy = scipy.linalg.solve_discrete_are(A, B, Q, R)
    assert _rel(rotorgym.control.dare(A, B, Q, R), p_scipy) < 1e-9
    K, P = rotorgym.control.lqr(A, B, Q, R)
    k_scipy = np.linalg.solve(R + B.T @ p_scipy @ B, B.T @ p_scipy @ A)
    assert _rel(K, k_scipy) < 1e-9 and _rel(P, p_scipy) < 1e-9


@pytest.mark.parametrize("seed", range(10))
def test_dare_matches_scipy_on_random_stabilizable_systems(seed):
    rng = np.random.default_rng(seed)
    n, m = rng.integers(2, 9), rng.integers(1, 4)
    A = rng.normal(size=(n, n))
    A *= 1.2 / max(abs(np.linalg.eigvals(A)))  # some unstable modes
    B = rng.normal(size=(n, m))
    G = rng.normal(size=(n, n))
    Q = G @ G.T + 0.1 * np.eye(n)
    H = rng.normal(size=(m, m))
    R = H @ H.T + 0.5 * np.eye(m)
    p = rotorgym.control.dare(A, B, Q, R)
    assert _rel(p, scipy.linalg.solve_discrete_are(A, B, Q, R)) < 1e-9


def test_dare_errors_are_clear():
    with pytest.raises(ValueError):
        rotorgym.control.dare(np.eye(2), np.ones((3, 1)), np.eye(2), np.eye(1))
    # An unstable mode that the input cannot reach has no stabilizing solution.
    A = np.diag([1.5, 0.5])
    B = np.array([[0.0], [1.0]])
    with pytest.raises(RuntimeError):
        rotorgym.control.dare(A, B, np.eye(2), np.eye(1))


@pytest.mark.parametrize("name", rotorgym.experts.NAMES)
def test_experts_act_inside_the_action_space_and_track(name):
    env = gym.make("rotorgym/Track-v0", scenario="helix")
    expert = rotorgym.experts.make(name, env)
    obs, info = env.reset(seed=0)
    errors = []
    for _ in range(300):
        action = expert(obs, info)
        assert env.action_space.contains(action)
        obs, _, terminated, truncated, info = env.step(action)
        assert not terminated
        errors.append(info["state"][:3] - info["reference"])
    assert np.sqrt(np.mean(np.square(errors))) < 0.1
    assert len(expert.solve_times) == 300 and expert.last_solve_time > 0
    assert expert.diagnostics["fallback_count"] == 0


def test_expert_rejects_unknown_names_and_options():
    env = gym.make("rotorgym/Track-v0")
    with pytest.raises(ValueError, match="unknown controller"):
        rotorgym.experts.make("pid", env)
    with pytest.raises(ValueError, match="unknown controller option"):
        rotorgym.experts.make("mpc", env, horizn=10)
    with pytest.raises(ValueError, match="alpha"):
        rotorgym.experts.make("blended", env, alpha=1.5)


def test_forced_solver_failure_falls_back_without_nan():
    r = rotorgym.rollout("smooth", "nmpc", controller_options={"max_iter": 0, "clarabel_every_step": True})
    assert r.fallbacks > 0
    assert np.all(np.isfinite(r.thrust)) and np.all((r.thrust >= 0) & (r.thrust <= 2.5))
    assert not r.terminated


def test_rollout_returns_the_documented_arrays():
    r = rotorgym.rollout("lines", "sdre", seed=0)
    n = 2000
    assert r.t.shape == (n,) and r.state.shape == (n, 12) and r.reference.shape == (n, 3)
    assert r.thrust.shape == (n, 4) and r.reward.shape == (n,) and r.solve_time.shape == (n,)
    np.testing.assert_allclose(r.t, np.arange(n) * 0.01, atol=1e-12)
    # Same as flying the expert step by step through the Python env.
    env = gym.make("rotorgym/Track-v0", scenario="lines")
    expert = rotorgym.experts.make("sdre", env)
    obs, info = env.reset(seed=0)
    for k in range(50):
        np.testing.assert_allclose(info["state"], r.state[k], atol=1e-5)
        obs, *_, info = env.step(expert(obs, info))


def test_rollout_bad_inputs():
    with pytest.raises(ValueError, match="unknown scenario"):
        rotorgym.rollout("loop", "mpc")
    with pytest.raises(ValueError, match="mass"):
        rotorgym.rollout("smooth", "mpc", mass=0.0)


def test_sensor_noise_is_filtered_by_the_expert_observer():
    clean = rotorgym.rollout("helix", "sdre")
    noisy = rotorgym.rollout("helix", "sdre", sensor_noise=1.0)
    assert not noisy.terminated
    assert noisy.average_rms < 3 * clean.average_rms + 0.02
    env = gym.make("rotorgym/Track-v0", scenario="helix", sensor_noise=1.0)
    _, info = env.reset(seed=0)
    assert not np.array_equal(info["measurement"], info["state"])


@pytest.mark.parametrize("scenario", ["helix", "lines"])
def test_tracking_scores_far_above_crashing_or_drifting(scenario):
    """The reward ranks behaviour: an expert that tracks earns far more than a policy that
    hovers in place (and loses the reference) or one that crashes at once."""
    env = gym.make("rotorgym/Track-v0", scenario=scenario)

    def episode_return(policy):
        obs, info = env.reset(seed=0)
        total, done = 0.0, False
        while not done:
            obs, r, term, trunc, info = env.step(policy(obs, info))
            total += r
            done = term or trunc
        return total

    expert = rotorgym.experts.make("nmpc", env)
    hover = np.full(4, 2 * 0.482 * 9.81 / 4 / 2.5 - 1, np.float32)
    tracked = episode_return(expert)
    drifted = episode_return(lambda o, i: hover)
    crashed = episode_return(lambda o, i: np.full(4, -1.0, np.float32))
    assert tracked > 2 * drifted > 0
    assert drifted > crashed
    assert crashed < 0


def test_active_set_qp_solver_flies_the_clarabel_optimum():
    """qp_solver="active_set" solves the same QPs (to clarabel's tolerance): the same tracking."""
    for name in ("mpc", "nmpc"):
        base = rotorgym.rollout("lines", name, 0)
        fast = rotorgym.rollout("lines", name, 0, controller_options={"qp_solver": "active_set"})
        assert not fast.terminated and fast.fallbacks == 0
        assert abs(fast.average_rms - base.average_rms) <= 1e-3 * base.average_rms, name
        assert np.max(np.abs(fast.thrust - base.thrust)) < 0.05, name
    with pytest.raises(ValueError, match="QP solver"):
        rotorgym.rollout("lines", "nmpc", 0, controller_options={"qp_solver": "osqp"})


@pytest.mark.parametrize("solver", ["clarabel", "active_set"])
def test_constrained_solves_report_their_iterations(solver):
    """A 2 m climb saturates the thrust bounds: the QP is solved by the chosen solver, and
    the diagnostics count its iterations (0 only where the unconstrained optimum is feasible)."""
    env = gym.make("rotorgym/Track-v0", scenario="lines")
    expert = rotorgym.experts.make("nmpc", env, qp_solver=solver)
    obs, info = env.reset(seed=0)
    state = np.array(info["state"], dtype=np.float64)
    state[2] += 2.0  # 2 m below the reference (NED)
    action = expert(obs, {**info, "state": state})
    diag = expert.diagnostics
    assert np.all(np.isfinite(action)) and not diag["last_was_fallback"]
    assert diag["iterations"] > 0
    assert np.any(np.abs(action) >= 1.0 - 1e-6)  # a rotor at a bound
