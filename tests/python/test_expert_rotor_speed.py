"""Experts on lagging motors take the measured rotor speeds (info["rotor_speed"]) as the rotor
state they plan from, so that under DAgger it is the plant's and not the echo of their own
commands."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import rotorgym

KF = rotorgym.AIRFRAMES["cf2x"]["parameters"]["thrust_coefficient"]
CF2X = {"airframe": "cf2x", "scenario": "random"}


def measured_thrust(info: dict) -> np.ndarray:
    """F = k_f omega^2 from the env's rotor speeds, with the preset's k_f."""
    return KF * np.asarray(info["rotor_speed"]) ** 2


def without_speed(info: dict) -> dict:
    return {k: v for k, v in info.items() if k != "rotor_speed"}


@pytest.mark.parametrize("name", ["mpc", "nmpc", "blended"])
def test_expert_plans_from_the_measured_rotors_under_another_policy(name):
    """Random actions fly the Crazyflie (ctbr) while the expert labels every state: from the
    second step on it plans from k_f omega^2 of the plant's rotors, whereas an expert told
    only info["thrust"] plans from its own estimate, which follows its unapplied commands."""
    env = gym.make("rotorgym/Track-v0", action_mode="ctbr", **CF2X)
    fed = rotorgym.experts.make(name, env)
    echo = rotorgym.experts.make(name, env)
    obs, info = env.reset(seed=4)
    rng = np.random.default_rng(0)
    gaps = []
    for k in range(25):
        a_fed = fed(obs, info)
        a_echo = echo(obs, without_speed(info))
        if k == 0:
            # The episode starts at hover, where both start.
            np.testing.assert_array_equal(a_fed, a_echo)
            np.testing.assert_array_equal(fed.planned_rotor_thrust, echo.planned_rotor_thrust)
        else:
            np.testing.assert_allclose(fed.planned_rotor_thrust, measured_thrust(info), rtol=1e-12, atol=0)
            gaps.append(np.abs(echo.planned_rotor_thrust - measured_thrust(info)).max())
        obs, _, term, trunc, info = env.step(rng.uniform(-0.3, 0.3, 4).astype(np.float32))
        assert not (term or trunc)
    # The echo is wrong by a sizeable share of the 0.066 N hover thrust.
    assert min(gaps[5:]) > 2e-3, gaps


def test_measured_rotors_equal_the_estimate_when_the_expert_flies_itself():
    """In motor mode the rotors follow the expert's own commands through the lag it models,
    so the plant's rotor thrusts (physics substeps, rotor-speed lag) and the expert's exact
    lag of its commands agree: the measured and the estimated rotor state, and the actions
    planned from them, agree to the float32 rounding of the actions (3.7e-7 N, 9e-5 in the
    action, measured). info["thrust"], the period's mean thrust, is not the rotors' state:
    it misses them by 4 mN."""
    env = gym.make("rotorgym/Track-v0", action_mode="motor", **CF2X)
    fed = rotorgym.experts.make("nmpc", env)
    echo = rotorgym.experts.make("nmpc", env)
    obs, info = env.reset(seed=2)
    mean_gap = 0.0
    for k in range(200):
        a = fed(obs, info)
        b = echo(obs, without_speed(info))
        np.testing.assert_allclose(fed.planned_rotor_thrust, echo.planned_rotor_thrust, rtol=0, atol=5e-7)
        np.testing.assert_allclose(a, b, rtol=0, atol=1.2e-4)
        if k > 0:
            mean_gap = max(mean_gap, np.abs(measured_thrust(info) - info["thrust"]).max())
        obs, _, term, trunc, info = env.step(a)
        assert not (term or trunc)
    assert mean_gap > 3e-3


def test_rotor_speeds_are_ignored_without_motor_lag():
    env = gym.make("rotorgym/Track-v0", motor_time_constant=0.0, **CF2X)
    fed = rotorgym.experts.make("nmpc", env)
    echo = rotorgym.experts.make("nmpc", env)
    obs, info = env.reset(seed=1)
    assert "rotor_speed" in info
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = fed(obs, {**info, "rotor_speed": 2.0 * np.asarray(info["rotor_speed"])})
        np.testing.assert_array_equal(a, echo(obs, without_speed(info)))
        assert fed.planned_rotor_thrust is None
        obs, _, _, _, info = env.step(rng.uniform(-0.2, 0.2, 4).astype(np.float32))


def test_bad_rotor_speeds():
    env = gym.make("rotorgym/Hover-v0", airframe="cf2x")
    expert = rotorgym.experts.make("sdre", env)
    obs, info = env.reset(seed=0)
    with pytest.raises(ValueError, match="4 rotor speeds"):
        expert(obs, {**info, "rotor_speed": np.zeros(3)})
    obs, _, _, _, info = env.step(expert(obs, info))
    # Non-finite speeds are ignored: the expert keeps its estimate.
    a = expert(obs, {**info, "rotor_speed": np.full(4, np.nan)})
    assert np.all(np.isfinite(a))
    assert np.all(np.isfinite(expert.planned_rotor_thrust))
    venv = gym.make_vec("rotorgym/Hover-v0", 2, vectorization_mode="vector_entry_point", airframe="cf2x")
    batch = rotorgym.experts.make("sdre", venv)
    obs, info = venv.reset(seed=0)
    with pytest.raises(ValueError, match="rotor_speed"):
        batch(obs, {**info, "rotor_speed": np.zeros((2, 3))})
