"""Batched experts and batched rollouts against their one-at-a-time counterparts."""

import gymnasium as gym
import numpy as np
import pytest

import rotorgym
from rotorgym.experts import BatchExpert, Expert


def _student(rng, labels, k):
    """A student that is the expert plus noise, and drives env 0 into the ground from step
    60 on (so the batch's autoreset and the expert's episode restart are exercised)."""
    a = np.clip(labels + rng.normal(0.0, 0.05, labels.shape), -1.0, 1.0).astype(np.float32)
    if k >= 60:
        a[0] = -1.0
    return a


def _labels_match_single_experts(name, env_id, steps, **kwargs):
    n = 4
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", num_chunks=2, **kwargs)
    batch = rotorgym.experts.make(name, venv)
    assert isinstance(batch, BatchExpert) and batch.num_envs == n
    singles = [gym.make(env_id, **kwargs) for _ in range(n)]
    experts = [rotorgym.experts.make(name, env) for env in singles]
    assert all(isinstance(e, Expert) for e in experts)
    obs, info = venv.reset(seed=30)
    infos = [env.reset(seed=30 + i)[1] for i, env in enumerate(singles)]
    rng = np.random.default_rng(1)
    done = np.zeros(n, bool)
    restarts = 0
    for k in range(steps):
        labels = batch(obs, info)
        assert labels.shape == (n, 4) and labels.dtype == np.float32
        assert np.all(np.isfinite(labels)) and np.all(np.abs(labels) <= 1.0)
        for i in range(n):
            single = experts[i](None, infos[i])
            assert np.array_equal(labels[i], single), (name, k, i)
        actions = _student(rng, labels, k)
        obs, _, term, trunc, info = venv.step(actions)
        for i, env in enumerate(singles):
            if done[i]:
                _, infos[i] = env.reset()
                restarts += 1
            else:
                _, _, _, _, infos[i] = env.step(actions[i])
            assert np.array_equal(info["state"][i], infos[i]["state"])
            if "measurement" in infos[i]:
                assert np.array_equal(info["measurement"][i], infos[i]["measurement"])
        done = term | trunc
    assert restarts >= 1
    fallbacks = batch.diagnostics["fallback_count"]
    assert fallbacks.shape == (n,)
    assert list(fallbacks) == [e.diagnostics["fallback_count"] for e in experts]


@pytest.mark.parametrize("name", rotorgym.experts.NAMES)
def test_batch_expert_equals_single_experts_under_a_student(name):
    """Env by env, bit for bit: the applied (student's) thrust, the episode restart after an
    autoreset and the fallbacks of a falling env all as a single expert sees them."""
    _labels_match_single_experts(name, "rotorgym/Track-v0", 140, scenario="random")


@pytest.mark.parametrize("name", rotorgym.experts.NAMES)
def test_batch_expert_equals_single_experts_on_the_crazyflie(name):
    """The lag-augmented experts (cf2x, motor lag 0.15 s, ctbr) under a student: each env's
    label equals a single expert's, the measured rotor speeds (info["rotor_speed"]) they
    plan from included."""
    _labels_match_single_experts(name, "rotorgym/Track-v0", 140, scenario="random", airframe="cf2x",
                                 action_mode="ctbr")


def test_batch_expert_with_sensor_noise_uses_each_envs_measurement():
    venv = gym.make_vec("rotorgym/Hover-v0", num_envs=2, vectorization_mode="vector_entry_point", sensor_noise=1.0)
    _, info = venv.reset(seed=3)
    assert info["measurement"].shape == (2, 12)
    assert not np.array_equal(info["measurement"], info["state"])
    _labels_match_single_experts("nmpc", "rotorgym/Hover-v0", 120, sensor_noise=1.0)


def test_batch_expert_refuses_wrong_shapes_and_survives_bad_states():
    venv = gym.make_vec("rotorgym/Hover-v0", num_envs=3, vectorization_mode="vector_entry_point")
    expert = rotorgym.experts.make("sdre", venv)
    obs, info = venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(3, 12\)"):
        expert(obs, {**info, "state": info["state"][:2]})
    with pytest.raises(ValueError, match=r"shape \(3, 4\)"):
        expert.observe(np.zeros((3, 3)))
    bad = info["state"].copy()
    bad[0] = np.nan
    bad[1, 4] = 2.0  # pitch beyond the guard
    labels = expert(obs, {**info, "state": bad})
    assert np.all(np.isfinite(labels)) and np.all(np.abs(labels) <= 1.0)
    flags = expert.diagnostics["last_was_fallback"]
    assert flags.tolist() == [True, True, False]


def test_rollout_batch_equals_single_rollouts():
    scenarios = ["smooth", "lines", "hover", "random"]
    seeds = [0, 1, 2, 3]
    batch = rotorgym.rollout_batch(scenarios, "sdre", seeds)
    assert len(batch) == 4
    steps = batch.t.shape[1]
    for k, (scenario, seed) in enumerate(zip(scenarios, seeds)):
        one = rotorgym.rollout(scenario, "sdre", seed)
        got = batch[k]
        n = len(one.t)
        assert batch.length[k] == n and steps >= n
        for field in ("t", "state", "reference", "thrust", "reward"):
            assert np.array_equal(getattr(got, field), getattr(one, field)), (scenario, field)
        assert np.all(np.isnan(batch.state[k, n:]))
        assert np.array_equal(got.final_state, one.final_state)
        assert got.terminated == one.terminated and got.fallbacks == one.fallbacks
        assert batch.average_rms[k] == pytest.approx(one.average_rms, rel=1e-12)
    with pytest.raises(ValueError, match="one scenario per seed"):
        rotorgym._native.rollout_batch(["smooth"], [0, 1], "sdre")
    with pytest.raises(ValueError, match="scenario"):
        rotorgym.rollout_batch("nowhere", "sdre", [0])
