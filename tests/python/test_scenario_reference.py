"""rotorgym.scenario_reference: the thesis scenarios' reference, held to the env's own
reference and observation and to its own derivatives (central differences)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import rotorgym
from rotorgym import _native


def _world_velocity(info):
    w, x, y, z = info["quaternion"]
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    return r @ np.asarray(info["state"][6:9])


@pytest.mark.parametrize("scenario", rotorgym.THESIS_SCENARIOS)
def test_the_reference_is_the_envs(scenario):
    """info["reference"] equals the position bit for bit at every step; the observation's
    velocity error and preview equal the float32 of the ones built from the reference."""
    env = gym.make("rotorgym/Track-v0", scenario=scenario)
    obs, info = env.reset(seed=0)
    dt = env.unwrapped.dt
    preview_times = np.asarray(_native.OBS_PREVIEW_TIMES)
    action = np.zeros(4, np.float32)  # the reference does not depend on the flight
    for k in range(60):
        t = k * dt
        ref = rotorgym.scenario_reference(scenario, np.concatenate([[t], t + preview_times]))
        np.testing.assert_array_equal(info["reference"], ref["position"][0])
        p = np.asarray(info["state"][0:3])
        v = _world_velocity(info)
        expected_velocity = ((v - ref["velocity"][0]) * _native.OBS_VELOCITY_SCALE).astype(np.float32)
        np.testing.assert_allclose(obs[3:6], expected_velocity, rtol=0, atol=2e-7)
        expected_preview = (ref["position"][1:] - p).reshape(-1).astype(np.float32)
        np.testing.assert_allclose(obs[22:34], expected_preview, rtol=0, atol=1e-6)
        obs, _, terminated, truncated, info = env.step(action)
        assert not (terminated or truncated)


@pytest.mark.parametrize("scenario", rotorgym.THESIS_SCENARIOS)
def test_velocity_and_acceleration_are_the_positions_derivatives(scenario):
    h = 1e-5
    duration = rotorgym.scenario_reference(scenario, [0.0])["duration"]
    t = np.linspace(0.01, duration - 0.01, 200)
    r = rotorgym.scenario_reference(scenario, t)
    plus, minus = rotorgym.scenario_reference(scenario, t + h), rotorgym.scenario_reference(scenario, t - h)
    np.testing.assert_allclose(r["velocity"], (plus["position"] - minus["position"]) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(r["acceleration"], (plus["velocity"] - minus["velocity"]) / (2 * h), atol=1e-5)
    after = rotorgym.scenario_reference(scenario, [duration + 1.0])
    np.testing.assert_array_equal(after["position"][0], rotorgym.scenario_reference(scenario, [duration])["position"][0])
    assert not after["velocity"].any() and not after["acceleration"].any()


def test_bad_requests_say_what_is_wrong():
    with pytest.raises(ValueError, match="drawn per episode"):
        rotorgym.scenario_reference("random", [0.0])
    with pytest.raises(ValueError, match="nope"):
        rotorgym.scenario_reference("nope", [0.0])
    with pytest.raises(ValueError, match="finite"):
        rotorgym.scenario_reference("helix", [0.0, float("nan")])
    with pytest.raises(ValueError, match="finite"):
        rotorgym.scenario_reference("helix", [-0.1])
    with pytest.raises(ValueError, match="1-D"):
        rotorgym.scenario_reference("helix", [[0.0]])
    empty = rotorgym.scenario_reference("helix", [])
    assert empty["position"].shape == (0, 3)
