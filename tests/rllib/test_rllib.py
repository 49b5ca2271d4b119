"""RLlib (new API stack) on the native vector env, in the trainers' venv (requirements-train.txt; `make train-test`).

Not part of tests/python: RLlib pins gymnasium 1.2.2, the main test venv 1.4.0. Run with
``/var/tmp/rotorgym-train-venv/bin/python -m pytest -q tests/rllib`` after installing the rotorgym
wheel into that venv.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import rotorgym

# Ray and RLlib warn about their own deprecations; pyproject.toml turns warnings into errors.
pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


@pytest.fixture(scope="module")
def example(load_example):
    return load_example("rllib_ppo")


@pytest.fixture(scope="module")
def local_ray(example):
    import ray

    example.init_ray(None, num_cpus=2)
    yield ray
    ray.shutdown()


def test_gymnasium_is_rllibs():
    assert gym.__version__ == "1.2.2"


@pytest.mark.parametrize("env_id", ["rotorgym/Hover-v0", "rotorgym/Track-v0"])
def test_check_env_under_gymnasium_122(env_id):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_vector_env_under_gymnasium_122():
    envs = gym.make_vec("rotorgym/Hover-v0", num_envs=8, vectorization_mode="vector_entry_point")
    assert isinstance(envs.unwrapped, rotorgym.QuadrotorVectorEnv)
    assert envs.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    obs, info = envs.reset(seed=3)
    assert obs.shape == (8, envs.single_observation_space.shape[0])
    done = np.zeros(8, bool)
    for _ in range(600):  # longer than an episode (500 steps): every env ends and autoresets
        obs, reward, terminated, truncated, info = envs.step(envs.action_space.sample())
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(reward))
        done |= terminated | truncated
    assert done.all()
    envs.close()


def test_two_runners_sample_native_vector_envs(example, local_ray):
    # 64 steps per env and iteration: random policies crash within ~60 steps, so episodes end.
    config = example.build_config(runners=2, envs=64, train_batch=8192, minibatch=2048, epochs=2)
    algo = config.build_algo()
    try:
        # Every remote runner holds the native vector env of 64 quadrotors, nothing wrapped by RLlib.
        envs = algo.env_runner_group.foreach_env_runner(
            lambda r: (r.worker_index, r.num_envs, type(r.env.unwrapped).__name__), local_env_runner=False
        )
        assert sorted(envs) == [(1, 64, "HoverVectorEnv"), (2, 64, "HoverVectorEnv")]

        results = [algo.train() for _ in range(2)]
    finally:
        algo.stop()

    last = results[-1]
    runners = last["env_runners"]
    by_runner = {int(k): v for k, v in runners[example.BY_RUNNER].items()}
    # Both runners sampled (the per-runner lifetime counters of the on_sample_end callback),
    # and together exactly the env steps RLlib counts.
    assert set(by_runner) == {1, 2}
    assert all(v >= 8192 / 2 for v in by_runner.values())
    assert sum(by_runner.values()) == pytest.approx(last["num_env_steps_sampled_lifetime"])
    assert last["num_env_steps_sampled_lifetime"] >= 2 * 8192
    assert last["training_iteration"] == 2

    learner = last["learners"]["default_policy"]
    for key in ("total_loss", "policy_loss", "vf_loss", "entropy"):
        assert math.isfinite(float(learner[key])), key
    for result in results:
        row = example.summarize(result)
        assert row["env_steps"] > 0 and math.isfinite(row["env_steps_per_s"])
        assert result["env_runners"]["num_episodes"] > 0
        assert math.isfinite(row["episode_return_mean"])
        for key, value in result["env_runners"].items():
            if isinstance(value, (int, float, np.number)):
                assert math.isfinite(float(value)), key
