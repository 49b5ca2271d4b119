"""Everything that needs Stable-Baselines3: its env checker on every environment, airframe
and action mode, its make_vec_env, rotorgym.sb3.VecEnv against SB3's own
DummyVecEnv(make_vec_env(...)), and SB3's PPO on top of it.

SB3 and PyTorch are installed only in the trainers' venv: `make train-test` (part of
`make test`) runs this file there, and a missing SB3 fails it rather than skipping.
tests/python/conftest.py keeps it out of the main venv's run.
"""

import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import EvalCallback
from stable_baselines3.common.env_checker import check_env as sb3_check_env
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

import rotorgym
from rotorgym.sb3 import VecEnv

IDS = [("rotorgym/Track-v0", {"scenario": s}) for s in rotorgym.SCENARIOS] + [("rotorgym/Hover-v0", {})]
RANDOMIZE = {"mass": 0.2, "inertia": 0.2, "f_max": 0.2, "motor_time_constant": [0.05, 0.2]}

HOVER = -0.054  # about m g / 4 per rotor, normalized (see conftest.hover_action)


@pytest.mark.parametrize("env_id,kwargs", IDS)
def test_sb3_env_checker_accepts_every_environment(env_id, kwargs):
    env = gym.make(env_id, **kwargs)
    sb3_check_env(env.unwrapped, warn=True)
    env.close()


@pytest.mark.parametrize("mode", ["motor", "ctbr", "attitude"])
def test_sb3_env_checker_accepts_every_mode_on_the_randomized_cf2x(mode):
    env = gym.make("rotorgym/Hover-v0", airframe="cf2x", action_mode=mode, randomize=RANDOMIZE)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        sb3_check_env(env)
    env.close()


def test_sb3_make_vec_env_steps_rotorgym():
    venv = make_vec_env("rotorgym/Hover-v0", n_envs=2, seed=0)
    obs = venv.reset()
    assert obs.shape == (2, 34)
    obs, rew, done, info = venv.step(np.zeros((2, 4), np.float32))
    assert obs.shape == (2, 34) and rew.shape == (2,) and done.shape == (2,)
    assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rew)) and not done.any()
    venv.close()


def _actions(rng, n, mode):
    if mode == "attitude":
        # Level attitude at about hover thrust: most envs fly the full 500 steps (truncation).
        a = np.zeros((n, 4), np.float32)
        a[:, 0] = HOVER
        a += rng.normal(0.0, 0.01, (n, 4)).astype(np.float32)
    else:
        a = rng.uniform(-0.15, 0.05, size=(n, 4)).astype(np.float32)
    a[0] = -0.7  # low thrust: env 0 crashes again and again (terminations)
    return a


def _assert_same_step(ours, ref, n, where):
    obs, rew, done, infos = ours
    r_obs, r_rew, r_done, r_infos = ref
    assert np.array_equal(obs, r_obs), where
    assert obs.dtype == r_obs.dtype and rew.dtype == r_rew.dtype, where
    assert np.array_equal(rew, r_rew), where
    assert np.array_equal(done, r_done), where
    for i in range(n):
        assert infos[i]["TimeLimit.truncated"] == r_infos[i]["TimeLimit.truncated"], (where, i)
        assert ("terminal_observation" in infos[i]) == ("terminal_observation" in r_infos[i]), (where, i)
        if done[i]:
            assert np.array_equal(infos[i]["terminal_observation"], r_infos[i]["terminal_observation"]), (where, i)
        for key in ("state", "reference", "thrust", "quaternion"):
            assert np.array_equal(infos[i][key], r_infos[i][key]), (where, i, key)
        assert infos[i]["t"] == r_infos[i]["t"], (where, i)
        assert infos[i]["reward_terms"] == r_infos[i]["reward_terms"], (where, i)


def _run_against_dummy(ours, n, mode, env_kwargs, steps, seed):
    ref = make_vec_env("rotorgym/Hover-v0", n_envs=n, seed=seed, env_kwargs=env_kwargs)
    assert isinstance(ref, DummyVecEnv)
    assert np.array_equal(ours.reset(), ref.reset())
    for i in range(n):
        assert np.array_equal(ours.reset_infos[i]["state"], ref.reset_infos[i]["state"])
    rng = np.random.default_rng(1)
    terminations = truncations = 0
    for k in range(steps):
        a = _actions(rng, n, mode)
        out = ours.step(a)
        _assert_same_step(out, ref.step(a), n, k)
        for i in np.flatnonzero(out[2]):
            assert np.array_equal(ours.reset_infos[i]["state"], ref.reset_infos[i]["state"]), (k, i)
            assert np.array_equal(ours.reset_infos[i]["plant_vector"], ref.reset_infos[i]["plant_vector"])
            if out[3][i]["TimeLimit.truncated"]:
                truncations += 1
            else:
                terminations += 1
    ours.close()
    ref.close()
    return terminations, truncations


@pytest.mark.parametrize("mode", ["motor", "attitude"])
def test_sb3_vec_env_equals_dummy_vec_env_step_for_step(mode):
    n = 5
    env_kwargs = {} if mode == "motor" else {"action_mode": "attitude"}
    ours = VecEnv("rotorgym/Hover-v0", num_envs=n, seed=7, **env_kwargs)
    terminations, truncations = _run_against_dummy(ours, n, mode, env_kwargs, 1100, seed=7)
    assert terminations >= 3
    if mode == "attitude":
        assert truncations >= 2  # Hover-v0 truncates at 500 steps


def test_wrapping_an_existing_vector_env_equals_dummy_vec_env():
    """``from_vector_env`` steps the given env's Rust batch, resetting ended envs alone."""
    n = 4
    venv = gym.make_vec("rotorgym/Hover-v0", num_envs=n, vectorization_mode="vector_entry_point")
    ours = VecEnv.from_vector_env(venv, seed=3)
    assert ours._native is venv.unwrapped._native
    assert ours.get_attr("dt") == [0.01] * n
    terminations, _ = _run_against_dummy(ours, n, "motor", {}, 600, seed=3)
    assert terminations >= 3


def test_from_vector_env_needs_a_rotorgym_vector_env():
    with pytest.raises(TypeError):
        VecEnv.from_vector_env(gym.make("rotorgym/Hover-v0"))


def test_seed_and_options_follow_the_sb3_contract():
    env = VecEnv("rotorgym/Hover-v0", num_envs=3)
    assert env.seed(11) == [11, 12, 13]
    first = env.reset()
    assert env._seeds == [None] * 3 and env._options == [{}] * 3  # used once, then cleared
    second = env.reset()  # unseeded: each env continues its own random stream
    assert not np.array_equal(first, second)
    env.seed(11)
    assert np.array_equal(env.reset(), first)
    assert env.observation_space.shape == (34,) and env.action_space.shape == (4,)
    assert env.observation_space.contains(first[0])

    start = np.array([0.5, -0.5, -1.5, 0, 0, 0, 0, 0, 0, 0, 0, 0], dtype=np.float64)
    env.set_options({"initial_state": start, "plant": {"mass": 0.6}})
    env.reset()
    for i in range(3):
        assert np.allclose(env.reset_infos[i]["state"], start)
    mass = list(rotorgym.PLANT_PARAMETERS).index("mass")
    assert env.reset_infos[0]["plant_vector"][mass] == pytest.approx(0.6)
    assert env._options == [{}] * 3
    env.set_options({"initial_stat": start})
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset()
    env.set_options([{"initial_state": start}, {}, {}])
    with pytest.raises(ValueError, match="every env or for none"):
        env.reset()
    env.set_options([{"plant": {"mass": 0.6}}, {}, {}])
    with pytest.raises(ValueError, match="same for every env"):
        env.reset()
    env.seed(-1)
    with pytest.raises(ValueError, match="non-negative"):
        env.reset()
    env.close()
    env.close()  # idempotent


def test_seed_none_is_random_like_make_vec_env():
    a = VecEnv("rotorgym/Hover-v0", num_envs=2).reset()
    b = VecEnv("rotorgym/Hover-v0", num_envs=2).reset()
    assert not np.array_equal(a, b)


def test_attributes_methods_render_and_infos():
    n = 3
    env = VecEnv("rotorgym/Hover-v0", num_envs=n, seed=0)
    assert env.get_attr("dt") == [0.01] * n
    assert env.get_attr("max_steps", indices=[0, 2]) == [500, 500]
    assert env.get_attr("render_mode") == [None] * n and env.render_mode is None
    assert env.get_attr("task") == ["hover"] * n
    assert env.env_method("get_wrapper_attr", "f_max", indices=1) == env.get_attr("f_max", indices=1)
    assert env.has_attr("dt") and not env.has_attr("no_such_attribute")
    with pytest.raises(AttributeError, match="no per-env attribute"):
        env.get_attr("no_such_attribute")
    with pytest.raises(NotImplementedError, match="native batch"):
        env.set_attr("mass", 1.0)
    with pytest.raises(NotImplementedError, match="not supported"):
        env.env_method("reset")
    assert env.env_is_wrapped(gym.Wrapper) == [False] * n
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert env.render() is None
        assert env.get_images() == [None] * n
    env.reset()
    _, _, _, infos = env.step(np.zeros((n, 4), np.float32))
    assert len(infos) == n
    for key in ("state", "t", "reference", "thrust", "quaternion", "reward_terms", "TimeLimit.truncated"):
        assert all(key in info for info in infos), key
    assert infos[0]["state"].shape == (12,) and infos[0]["quaternion"].shape == (4,)
    # Rows of the batch's arrays, not copies.
    assert infos[0]["state"].base is not None and infos[0]["state"].base is infos[1]["state"].base
    env.close()

    cf = VecEnv("rotorgym/Hover-v0", num_envs=2, seed=0, airframe="cf2x")
    cf.reset()
    _, _, _, infos = cf.step(np.zeros((2, 4), np.float32))
    assert infos[0]["rotor_speed"].shape == (4,)
    cf.close()


def test_vec_normalize_and_vec_monitor_match_dummy_vec_env():
    n = 4
    ours = VecMonitor(VecNormalize(VecEnv("rotorgym/Hover-v0", num_envs=n, seed=5)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # VecMonitor over Monitor-wrapped envs warns
        ref = VecMonitor(VecNormalize(make_vec_env("rotorgym/Hover-v0", n_envs=n, seed=5)))
    assert np.array_equal(ours.reset(), ref.reset())
    rng = np.random.default_rng(2)
    episodes = 0
    for k in range(400):
        a = _actions(rng, n, "motor")
        obs, rew, done, infos = ours.step(a)
        r_obs, r_rew, r_done, r_infos = ref.step(a)
        assert np.allclose(obs, r_obs) and np.allclose(rew, r_rew) and np.array_equal(done, r_done), k
        for i in np.flatnonzero(done):
            episodes += 1
            assert np.allclose(infos[i]["terminal_observation"], r_infos[i]["terminal_observation"])
            assert infos[i]["episode"]["l"] == r_infos[i]["episode"]["l"]
            assert infos[i]["episode"]["r"] == pytest.approx(r_infos[i]["episode"]["r"], rel=1e-5)
    assert episodes >= 3
    ours.close()
    ref.close()


def test_ppo_learns_with_eval_callback(tmp_path):
    torch.set_num_threads(1)
    env = VecMonitor(VecEnv("rotorgym/Hover-v0", num_envs=4, seed=0))
    eval_env = VecMonitor(VecEnv("rotorgym/Hover-v0", num_envs=1, seed=100))
    callback = EvalCallback(
        eval_env, n_eval_episodes=2, eval_freq=256, deterministic=True, log_path=str(tmp_path), verbose=0
    )
    model = PPO("MlpPolicy", env, n_steps=256, batch_size=256, n_epochs=2, seed=0, device="cpu", verbose=0)
    model.learn(total_timesteps=3072, callback=callback)
    assert model.num_timesteps >= 3072
    assert len(callback.evaluations_timesteps) >= 2  # every 256 calls of 4 envs
    assert np.isfinite(callback.last_mean_reward)
    assert all(len(lengths) == 2 for lengths in callback.evaluations_length)
    assert len(model.ep_info_buffer) > 0  # VecMonitor's episode infos reached PPO
    env.close()
    eval_env.close()


def _random_observations(n=2000, seed=0):
    env = gym.make("rotorgym/Hover-v0", airframe="cf2x", action_mode="ctbr")
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    out = []
    while len(out) < n:
        obs, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
        out.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()
    return np.stack(out)


def test_from_sb3_equals_the_models_deterministic_action():
    env = gym.make("rotorgym/Hover-v0", airframe="cf2x", action_mode="ctbr")
    model = PPO("MlpPolicy", env, n_steps=256, batch_size=64, seed=0, device="cpu")
    model.learn(512)
    with torch.no_grad():  # weights far from the initial ones, so every unit matters
        gen = torch.Generator().manual_seed(0)
        for p in model.policy.parameters():
            p.add_(0.3 * torch.randn(p.shape, generator=gen))
    policy = rotorgym.policies.from_sb3(model)
    obs = _random_observations()
    want, _ = model.predict(obs, deterministic=True)
    got = policy(obs)
    assert np.abs(want).max() == 1.0 and 0 < np.mean(np.abs(want) < 1.0) < 1, "both clipped and free actions"
    # Float32 rounding apart (torch sums in its own order): measured 1.85e-6 at most.
    np.testing.assert_allclose(got, want, rtol=0, atol=1.25 * 1.85e-6)
    env.close()


def test_from_torch_equals_the_module():
    torch.manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Linear(34, 48), torch.nn.ReLU(), torch.nn.Linear(48, 4))
    obs = _random_observations(500)
    with torch.no_grad():
        want = net(torch.as_tensor(obs)).clamp(-1, 1).numpy()
    # Measured 2.4e-7 at most (float32 rounding).
    np.testing.assert_allclose(rotorgym.policies.from_torch(net)(obs), want, rtol=0, atol=1.25 * 2.4e-7)
    with pytest.raises(ValueError, match="Dropout"):
        rotorgym.policies.from_torch(torch.nn.Sequential(torch.nn.Linear(34, 4), torch.nn.Dropout()))
    with pytest.raises(ValueError, match="mixes"):
        rotorgym.policies.from_torch(
            torch.nn.Sequential(
                torch.nn.Linear(34, 8), torch.nn.Tanh(), torch.nn.Linear(8, 8), torch.nn.ReLU(), torch.nn.Linear(8, 4)
            )
        )
