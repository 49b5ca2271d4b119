"""The native vector env against single envs, and the single env in Gymnasium's vector wrappers."""

import pickle
import weakref

import gymnasium as gym
import numpy as np
import pytest

import rotorgym


def _actions(rng, n):
    a = rng.uniform(-0.15, 0.05, size=(n, 4)).astype(np.float32)
    a[0] = -0.7  # env 0 falls, so terminations and autoresets are exercised
    return a


@pytest.mark.parametrize("env_id,kwargs", [("rotorgym/Hover-v0", {}), ("rotorgym/Track-v0", {"scenario": "random"})])
def test_vector_env_equals_single_envs_step_for_step(env_id, kwargs):
    n = 6
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", num_chunks=2, **kwargs)
    assert isinstance(venv, rotorgym.QuadrotorVectorEnv)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    singles = [gym.make(env_id, **kwargs) for _ in range(n)]
    obs, info = venv.reset(seed=10)
    for i, env in enumerate(singles):
        o, inf = env.reset(seed=10 + i)
        assert np.array_equal(obs[i], o)
        assert np.array_equal(info["state"][i], inf["state"])
    rng = np.random.default_rng(0)
    done = np.zeros(n, bool)
    ends = 0
    for _ in range(600):
        a = _actions(rng, n)
        obs, rew, term, trunc, info = venv.step(a)
        for i, env in enumerate(singles):
            if done[i]:
                o, inf = env.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, inf = env.step(a[i])
            assert np.array_equal(obs[i], o), i
            assert rew[i] == r and term[i] == te and trunc[i] == tr, i
            assert np.array_equal(info["state"][i], inf["state"]), i
            assert info["t"][i] == inf["t"]
        done = term | trunc
        ends += int(done.sum())
    assert ends >= 2


def test_dropped_results_are_reused_and_held_ones_never_change():
    """The batch writes into the arrays of an earlier step only once Python has dropped
    every reference to them; anything still held (the arrays, a view, a memoryview, a
    read-only array) keeps its values, and every step's values are the same either way."""
    n = 5
    venv = gym.make_vec("rotorgym/Track-v0", num_envs=n, vectorization_mode="vector_entry_point", scenario="random")
    twin = gym.make_vec("rotorgym/Track-v0", num_envs=n, vectorization_mode="vector_entry_point", scenario="random")
    venv.reset(seed=3)
    twin.reset(seed=3)
    rng = np.random.default_rng(1)
    a = _actions(rng, n)
    first = venv.step(a)
    first_obs = weakref.ref(first[0])
    first_state = weakref.ref(first[4]["state"])
    del first
    second = venv.step(a)
    # Nothing referred to the first step's arrays any more: they hold the second step now.
    assert second[0] is first_obs() and second[4]["state"] is first_state()
    twin.step(a)
    expected = twin.step(a)
    assert np.array_equal(second[0], expected[0])
    assert np.array_equal(second[4]["state"], expected[4]["state"])
    held = {
        "obs": second[0],
        "row view": second[0][1],
        "state": second[4]["state"],
        "term view": second[4]["reward_terms"]["position"],
        "memoryview": memoryview(second[1]),
    }
    frozen = {k: np.array(v, copy=True) for k, v in held.items()}
    read_only = venv.step(a)
    twin.step(a)
    read_only[0].flags.writeable = False
    kept_obs = read_only[0]
    kept_values = kept_obs.copy()
    del second, read_only
    for _ in range(6):
        out = venv.step(_actions(rng, n))
        assert out[0] is not kept_obs and not any(out[0] is v for v in held.values())
    for k, v in held.items():
        assert np.array_equal(np.asarray(v), frozen[k]), k
    assert np.array_equal(kept_obs, kept_values)


def test_vector_env_spaces_seeds_and_errors():
    venv = gym.make_vec("rotorgym/Hover-v0", num_envs=3, vectorization_mode="vector_entry_point")
    assert venv.observation_space.shape == (3, 34) and venv.action_space.shape == (3, 4)
    obs_a, _ = venv.reset(seed=[5, 6, 7])
    obs_b, _ = venv.reset(seed=5)
    assert np.array_equal(obs_a, obs_b)
    assert venv.observation_space.contains(obs_a)
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros((2, 4), np.float32))
    with pytest.raises(ValueError, match="non-negative"):
        venv.reset(seed=[1, -2, 3])
    bad = np.zeros((3, 4), np.float32)
    bad[1, 2] = np.nan
    with pytest.raises(ValueError, match="environment 1"):
        venv.step(bad)
    obs, *_ = venv.step(np.zeros((3, 4), np.float32))
    assert obs.dtype == np.float32 and obs.shape == (3, 34)


def test_initial_state_per_env():
    venv = gym.make_vec("rotorgym/Track-v0", num_envs=2, vectorization_mode="vector_entry_point")
    s = np.zeros((2, 12))
    s[:, 2] = [-1.5, -2.5]
    _, info = venv.reset(seed=0, options={"initial_state": s})
    np.testing.assert_array_equal(info["state"], s)


def test_single_env_pickles_and_runs_in_sync_and_async_vector_envs():
    env = pickle.loads(pickle.dumps(gym.make("rotorgym/Track-v0", scenario="helix").unwrapped))
    assert env.scenario == "helix"
    sync = gym.make_vec("rotorgym/Track-v0", num_envs=2, vectorization_mode="sync", scenario="helix")
    asyn = gym.make_vec("rotorgym/Track-v0", num_envs=2, vectorization_mode="async", scenario="helix")
    try:
        o1, _ = sync.reset(seed=3)
        o2, _ = asyn.reset(seed=3)
        assert np.array_equal(o1, o2)
        a = np.full((2, 4), -0.05, np.float32)
        for _ in range(20):
            r1 = sync.step(a)
            r2 = asyn.step(a)
            assert np.array_equal(r1[0], r2[0]) and np.array_equal(r1[1], r2[1])
    finally:
        asyn.close()
        sync.close()



def test_observation_delay_is_the_same_single_and_vectorized():
    kw = {"airframe": "cf2x", "action_mode": "ctbr", "observation_delay": 2}
    seeds = [1, 2, 3]
    venv = gym.make_vec("rotorgym/Hover-v0", len(seeds), vectorization_mode="vector_entry_point", **kw)
    envs = [gym.make("rotorgym/Hover-v0", **kw) for _ in seeds]
    undelayed = gym.make("rotorgym/Hover-v0", airframe="cf2x", action_mode="ctbr")
    obs, _ = venv.reset(seed=seeds)
    singles = [e.reset(seed=s)[0] for e, s in zip(envs, seeds)]
    history = [undelayed.reset(seed=seeds[0])[0]]
    np.testing.assert_array_equal(obs, np.stack(singles))
    rng = np.random.default_rng(0)
    for k in range(1, 40):
        actions = rng.uniform(-0.2, 0.2, (len(seeds), 4)).astype(np.float32)
        obs, _, term, trunc, _ = venv.step(actions)
        singles = [e.step(a)[0] for e, a in zip(envs, actions)]
        history.append(undelayed.step(actions[0])[0])
        assert not term.any() and not trunc.any()
        np.testing.assert_array_equal(obs, np.stack(singles))
        np.testing.assert_array_equal(obs[0], history[max(0, k - 2)])
    venv.close()
