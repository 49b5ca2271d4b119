"""examples/train_transfer.py: a short run of the transfer recipe writes the policy directory
of DESIGN §9, and each file in it reproduces the trained policy and the env's observation.

Needs torch (skipped without it). Nothing here is timed or held to a learning figure: the
run is a few thousand env steps, enough to write every file.
"""

from __future__ import annotations

import importlib.util
import json

import gymnasium as gym
import numpy as np
import pytest

torch = pytest.importorskip("torch")

import rotorgym  # noqa: E402,F401  (registers the environments)


@pytest.fixture(scope="module")
def policy_dir(load_example, tmp_path_factory):
    tt = load_example("train_transfer")
    out = tmp_path_factory.mktemp("transfer")
    recipe = tt.train("hover", "transfer", out, seed=0, budget_seconds=None, max_steps=4096)
    return tt, out, recipe


def test_the_directory_holds_what_design_9_lists(policy_dir):
    tt, out, recipe = policy_dir
    for name in ("policy.onnx", "observation.py", "recipe.json", "rotorgym_policy.c", "rotorgym_policy.h"):
        assert (out / name).is_file(), name
    saved = json.loads((out / "recipe.json").read_text())
    assert saved == json.loads(json.dumps(recipe))
    kwargs = saved["env_kwargs"]
    assert kwargs["inner_loop"] == "crazyflie" and kwargs["imu"] == "bmi088" and kwargs["estimator"] == "mocap"
    assert kwargs["randomize"] == tt.RECIPES["transfer"]["randomize"]
    env = gym.make("rotorgym/Hover-v0", **kwargs)
    assert saved["dt"] == env.unwrapped.dt
    assert saved["action"]["f_max"] == env.unwrapped.f_max
    assert saved["action"]["rate_limits"] == list(rotorgym.AIRFRAMES["cf2x"]["parameters"]["rate_limits"])


def _matrix(q):
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def test_the_observation_module_reproduces_the_env(policy_dir):
    """Flies one episode on the recipe's nominal env with the true state sensed (no IMU, no
    estimator noise), checking the numpy-only observation module against the env's
    observation at every step, bit for bit. (The ONNX and C files are held to the policy by
    tests/python/test_export.py, in the package's venv, which has onnxruntime.)"""
    _, out, recipe = policy_dir
    rng = np.random.default_rng(0)
    spec = importlib.util.spec_from_file_location("transfer_observation", out / "observation.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    kwargs = {k: v for k, v in recipe["env_kwargs"].items() if k not in ("imu", "estimator", "randomize")}
    env = gym.make("rotorgym/Hover-v0", **kwargs)
    obs, info = env.reset(seed=3)
    memory, last = None, np.zeros(4, np.float32)
    for _ in range(50):
        q, s = np.asarray(info["quaternion"]), np.asarray(info["state"])
        estimate = {"position": s[0:3], "velocity": _matrix(q) @ s[6:9], "quaternion": q, "rates": s[9:12]}
        built, memory = module.build(estimate, np.asarray(info["reference"]), last, memory)
        np.testing.assert_array_equal(built, obs)
        last = rng.uniform(-0.3, 0.3, 4).astype(np.float32)
        obs, _, terminated, truncated, info = env.step(last)
        if terminated or truncated:
            break


def test_the_training_reward_reaches_the_env(policy_dir):
    """recipe.json records the transfer recipe's training-only action-change weight, and the
    env built with it charges w ‖a − a⁻‖² / 16 (src/env/reward.rs) for a change of action."""
    tt, _, recipe = policy_dir
    weights = recipe["training_reward"]
    assert weights == {k: v for k, v in tt.RECIPES["transfer"].items() if k.startswith("reward_")}
    assert weights["reward_action"] > 0.05  # above the env's default weight
    assert not any(k.startswith("reward_") for k in recipe["env_kwargs"])
    env = gym.make("rotorgym/Hover-v0", **recipe["env_kwargs"], **weights)
    env.reset(seed=0)
    first = np.array([0.1, 0.0, 0.0, 0.0], np.float32)
    second = np.array([-0.2, 0.05, -0.05, 0.1], np.float32)
    env.step(first)
    _, _, _, _, info = env.step(second)
    change = float(np.sum((second.astype(np.float64) - first) ** 2))
    assert info["reward_terms"]["action"] == pytest.approx(-weights["reward_action"] * change / 16.0, rel=1e-6)
