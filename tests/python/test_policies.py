"""rotorgym.policies.MlpPolicy against a float64 numpy forward pass (np.tanh), batch against
single calls, and bad input."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import rotorgym
from rotorgym.policies import MlpPolicy


def random_layers(rng: np.random.Generator, sizes=(34, 256, 256, 4)):
    return [
        (rng.normal(0.0, 1.0 / np.sqrt(a), (a, b)).astype(np.float32), rng.normal(0.0, 0.1, b).astype(np.float32))
        for a, b in zip(sizes[:-1], sizes[1:])
    ]


def reference(layers, obs, lo, hi, activation):
    z = np.clip(np.asarray(obs, np.float64), lo, hi)
    for k, (w, b) in enumerate(layers):
        z = z @ w.astype(np.float64) + b.astype(np.float64)
        if k < len(layers) - 1:
            z = np.tanh(z) if activation == "tanh" else np.maximum(z, 0.0)
    return np.clip(z, -1.0, 1.0)


@pytest.mark.parametrize("activation", ["tanh", "relu"])
def test_forward_matches_float64_numpy(activation):
    rng = np.random.default_rng(0)
    layers = random_layers(rng)
    lo, hi = -np.full(34, 2.0), np.full(34, 2.5)
    policy = MlpPolicy(layers, activation, obs_low=lo, obs_high=hi)
    obs = rng.normal(0.0, 2.0, (500, 34))
    got = policy(obs)
    assert got.shape == (500, 4) and got.dtype == np.float32
    want = reference(layers, obs, lo, hi, activation)
    assert np.max(np.abs(got - want)) < 2e-5
    # Outputs reach the action box's edges and are clipped there.
    assert np.all(np.abs(got) <= 1.0)


def test_batch_rows_equal_single_calls_bit_for_bit():
    rng = np.random.default_rng(1)
    policy = MlpPolicy(random_layers(rng), obs_low=-10.0, obs_high=10.0)
    obs = rng.normal(0.0, 1.0, (257, 34)).astype(np.float32)
    batch = policy(obs)
    single = np.stack([policy(o) for o in obs])
    assert batch.tobytes() == single.tobytes()
    # float64 input is converted, not refused
    assert policy(obs.astype(np.float64)).tobytes() == batch.tobytes()


def test_flies_an_environment_step():
    env = gym.make("rotorgym/Hover-v0")
    obs, _ = env.reset(seed=0)
    policy = MlpPolicy(random_layers(np.random.default_rng(2)))
    action = policy(obs)
    assert env.action_space.contains(action)
    env.step(action)
    env.close()


def test_bad_input_says_what_is_wrong():
    rng = np.random.default_rng(3)
    policy = MlpPolicy(random_layers(rng))
    with pytest.raises(ValueError, match="expected 34 values"):
        policy(np.zeros(33))
    bad = np.zeros((3, 34))
    bad[2, 7] = np.nan
    with pytest.raises(ValueError, match=r"component 7 \(row 2\)"):
        policy(bad)
    with pytest.raises(ValueError, match="shape"):
        policy(np.zeros((2, 3, 34)))
    with pytest.raises(ValueError, match="shape \\(n, 34\\)"):
        policy(np.zeros((2, 30)))
    w, b = random_layers(rng)[0]
    with pytest.raises(ValueError, match="layer 1 takes 4 inputs"):
        MlpPolicy([(w, b), (np.zeros((4, 2)), np.zeros(2))])
    with pytest.raises(ValueError, match="finite"):
        MlpPolicy([(np.full((34, 4), np.inf), np.zeros(4))])
    with pytest.raises(ValueError, match="unknown activation"):
        MlpPolicy([(w, b)], activation="gelu")
    with pytest.raises(ValueError, match="must not exceed"):
        MlpPolicy([(w, b)], action_low=1.0, action_high=-1.0)


def test_every_input_form_gives_the_same_action():
    # float32 arrays go straight to Rust, anything else through numpy: same bits either way,
    # strided arrays included.
    rng = np.random.default_rng(4)
    policy = MlpPolicy(random_layers(rng))
    obs = rng.standard_normal((3, 34)).astype(np.float32)
    expected = policy.act(obs[1])
    for form in (obs[1], obs[1].astype(np.float64), obs[1].tolist(), np.asfortranarray(obs)[1]):
        assert np.array_equal(policy(form), expected)
    assert np.array_equal(policy(obs.tolist()), policy.act_batch(obs))
    assert np.array_equal(policy(obs[:, ::-1][:, ::-1]), policy.act_batch(obs))
    assert repr(policy) == "MlpPolicy(34 -> 4, 3 layers, tanh)"
    # The native class alone takes float32 arrays only, and says so.
    layers = [(w.astype(np.float32), b.astype(np.float32)) for w, b in random_layers(rng)]
    native = rotorgym._native.NativeMlpPolicy(layers)
    assert np.array_equal(native(obs[0]), native.act(obs[0]))
    with pytest.raises(ValueError, match="float32 numpy array"):
        native(obs[0].tolist())


def test_exported():
    assert rotorgym.policies.MlpPolicy is MlpPolicy
