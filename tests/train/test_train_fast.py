"""examples/train_fast.py: the PPO pieces, determinism, and Hover-v0 and Track-v0 learned
within a fixed number of env steps.

Needs torch (skipped without it); runs under gymnasium 1.2.2 and 1.4.0. Nothing here is
timed: each learning test gives its seeded run a budget of env steps, 1.25 times what the
run was measured to need (the figures of docs/results-learning.md; one torch thread, as train_fast sets).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

torch = pytest.importorskip("torch")

import rotorgym  # noqa: E402,F401  (registers the environments)


#: Env steps the seed-0 runs were measured to need to meet their criteria, and the budgets
#: the tests give them.
HOVER_MEASURED_STEPS = 557_056
HOVER_STEP_BUDGET = int(1.25 * HOVER_MEASURED_STEPS)
TRACK_MEASURED_STEPS = 1_310_720
TRACK_STEP_BUDGET = int(1.25 * TRACK_MEASURED_STEPS)


@pytest.fixture(scope="module")
def tf(load_example):
    return load_example("train_fast")


def small(tf, task="hover", **overrides):
    # Track: all envs restart from perturbed starts every 10 steps, twice in the run.
    extra = {"sync_reset_every": 10} if task == "track" else {}
    return tf.make_config(task, **{"num_envs": 64, "rollout_steps": 8, "max_steps": 64 * 8 * 3, **extra, **overrides})


def test_gae_bootstraps_truncation_but_not_termination(tf):
    # Two envs, three steps, gamma 0.5, lambda 1. Both episodes end at step 1: env 0
    # truncated, env 1 terminated. next_val[1] is then V(final observation) = 4.
    rew = torch.tensor([[1.0, 1.0], [1.0, 1.0], [0.0, 0.0]])
    val = torch.tensor([[0.0, 0.0], [0.0, 0.0], [4.0, 4.0]])
    next_val = torch.tensor([[0.0, 0.0], [4.0, 4.0], [8.0, 8.0]])
    term = torch.tensor([[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    done = torch.tensor([[0.0, 0.0], [1.0, 1.0], [0.0, 0.0]])
    adv = tf.gae(rew, val, next_val, term, done, gamma=0.5, lam=1.0)
    # Truncated: step 1 bootstraps from V = 4; terminated: it does not.
    assert adv[1].tolist() == [1.0 + 0.5 * 4.0, 1.0]
    assert adv[0].tolist() == [1.0 + 0.5 * 3.0, 1.0 + 0.5 * 1.0]
    # Step 2 (the autoreset step) does not leak into step 1 across the episode boundary.
    assert adv[2].tolist() == [0.0 + 0.5 * 8.0 - 4.0] * 2
    # With lambda < 1 the advantage still stops at the boundary.
    adv = tf.gae(rew, val, next_val, term, done, gamma=0.5, lam=0.5)
    assert adv[1].tolist() == [3.0, 1.0]
    assert adv[0].tolist() == [1.0 + 0.25 * 3.0, 1.0 + 0.25 * 1.0]


def test_perturbed_starts_stay_within_their_bounds(tf):
    rng = np.random.default_rng(0)
    s = tf.perturbed_starts(rng, 4096, 1.0)
    assert s.shape == (4096, 12)
    d = s - np.array([0.0, 0.0, -1.0] + [0.0] * 9)
    bound = np.array([0.5] * 3 + [0.3] * 3 + [1.0] * 6)
    assert (np.abs(d) <= bound).all()
    assert (np.abs(d).max(axis=0) > 0.9 * bound).all()
    assert not tf.perturbed_starts(np.random.default_rng(0), 8, 0.0)[:, [0, 1, 3, 4, 5, 6]].any()


@pytest.mark.parametrize("task", ["hover", "track"])
def test_loss_pieces_are_finite(tf, task):
    res = tf.train(small(tf, task, seed=1), evaluate_during=False, log=lambda s: None)
    assert res.env_steps == 64 * 8 * 3
    assert set(res.losses) >= {"policy", "value", "entropy", "approx_kl", "clip_frac", "loss"}
    for name, v in res.losses.items():
        assert math.isfinite(v), (name, v)
    assert 0.0 <= res.losses["clip_frac"] <= 1.0
    for p in res.agent.parameters():
        assert torch.isfinite(p).all()
    assert torch.isfinite(res.agent.norm.mean).all() and (res.agent.norm.var > 0).all()


@pytest.mark.parametrize("task", ["hover", "track"])
def test_same_seed_same_parameters(tf, task):
    runs = [tf.train(small(tf, task, seed=s), evaluate_during=False, log=lambda s: None) for s in (5, 5, 6)]
    a, b, c = (r.agent.state_dict() for r in runs)
    assert a.keys() == b.keys()
    for k in a:
        assert torch.equal(a[k], b[k]), k
    assert any(not torch.equal(a[k], c[k]) for k in a)


def test_hover_evaluation_matches_single_envs(tf):
    # The evaluation's vector env flies the episodes single envs seeded 10000 + k fly.
    import gymnasium as gym

    agent = tf.Agent(34, 4, small(tf))
    ev = tf.evaluate_hover(agent, small(tf), episodes=3)
    policy = tf.deterministic_policy(agent)
    errors, crashes = [], 0
    for k in range(3):
        env = gym.make("rotorgym/Hover-v0")
        obs, info = env.reset(seed=tf.HOVER_EVAL_SEED + k)
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(obs[None])[0])
            done = terminated or truncated
        crashes += int(terminated)
        errors.append(float(np.linalg.norm(info["state"][:3] - info["reference"])))
        env.close()
    assert ev["crash_rate"] == crashes / 3
    # The policy's float32 matmuls round differently for a batch of 3 and of 1.
    assert ev["median_final_error_m"] == pytest.approx(float(np.median(errors)), rel=1e-6)


def test_hover_reaches_the_criterion_within_its_step_budget(tf):
    cfg = tf.make_config("hover", seed=0, max_steps=HOVER_STEP_BUDGET)
    res = tf.train(cfg, budget_seconds=None, log=lambda s: None)
    assert res.stop_reason == "criterion met", (res.stop_reason, res.final_eval)
    assert res.criterion_steps <= HOVER_STEP_BUDGET
    assert res.final_eval["crash_rate"] == 0.0
    assert res.final_eval["median_final_error_m"] <= 0.05
    # Held-out seeds: the stopping evaluation was not a lucky draw.
    confirm = tf.evaluate_hover(res.agent, cfg, 50, seed=tf.HOVER_CONFIRM_SEED)
    assert confirm["crash_rate"] <= 0.02
    assert confirm["median_final_error_m"] <= 0.08


def test_track_reaches_the_criterion_within_its_step_budget(tf):
    # Trained on random references only; judged on the four thesis scenarios.
    cfg = tf.make_config("track", seed=0, max_steps=TRACK_STEP_BUDGET)
    res = tf.train(cfg, budget_seconds=None, log=lambda s: None)
    assert res.stop_reason == "criterion met", (res.stop_reason, res.final_eval)
    assert res.final_eval["crash_rate"] == 0.0
    for s in tf.TRACK_SCENARIOS:
        assert res.final_eval[f"rms_{s}_m"] <= 0.10, (s, res.final_eval)
    confirm = tf.evaluate_track_random(res.agent, cfg, 20)
    assert confirm["crash_rate"] == 0.0
    assert confirm["rms_max_m"] <= 0.05


def test_plant_flags_train_on_the_randomized_crazyflie(tf):
    """--airframe cf2x --action-mode ctbr --randomize: the keywords reach the training and the
    evaluation envs (each episode a new plant), and such a run is a function of its seed."""
    plant = tf.plant_kwargs("cf2x", "ctbr", 0.2)
    assert plant == {"airframe": "cf2x", "action_mode": "ctbr",
                     "randomize": {"mass": 0.2, "inertia": 0.2, "f_max": 0.2}}
    assert tf.plant_kwargs() == {}
    with pytest.raises(ValueError, match="randomize"):
        tf.plant_kwargs(randomize=1.5)
    cfg = small(tf, env_kwargs=plant)
    assert tf.eval_kwargs(cfg) == plant
    runs = [tf.train(small(tf, env_kwargs=plant, seed=s), evaluate_during=False, log=lambda s: None) for s in (2, 2)]
    a, b = (r.agent.state_dict() for r in runs)
    assert all(torch.equal(a[k], b[k]) for k in a)
    ev = tf.evaluate_hover(runs[0].agent, cfg, episodes=2)
    assert math.isfinite(ev["eval_return"])
