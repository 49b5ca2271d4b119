"""examples/distill.py: the DAgger dataset holds the expert's labels for the states really
visited, the student's fit and its numpy form, a briefly trained student against a hover
policy, and determinism.

Needs torch (skipped without it). One tiny run (8 envs, 80 steps per round, behaviour
cloning and one DAgger iteration) is shared by the tests; the determinism test flies two
smaller ones of its own.
"""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

import gymnasium as gym  # noqa: E402

import rotorgym  # noqa: E402  (registers the environments)


@pytest.fixture(scope="module")
def ds(load_example):
    return load_example("distill")


def tiny(ds, **overrides):
    kw = dict(num_envs=8, steps=80, dagger_iters=1, bc_updates=200, dagger_updates=60, batch_size=256,
              eval_random=2, eval_random_final=2)
    return ds.Config(**{**kw, **overrides})


@pytest.fixture(scope="module")
def run(ds):
    return ds.train(tiny(ds, seed=3), log=lambda s: None, evaluate_each_round=False)


def test_dagger_labels_are_the_experts_for_the_states_visited(ds, run):
    # Replay the DAgger round's envs one by one in single envs with a single expert,
    # applying the actions the round applied (a mixture of the student's and the
    # expert's): the observations and the labels must be the round's, bit for bit.
    rd = run.rounds[1]
    assert rd.beta == 0.5
    from_student = ~rd.chose_expert
    assert 0.3 < from_student.mean() < 0.7, from_student.mean()
    # The applied actions are the chosen ones plus the action noise, in the box.
    noise = rd.applied[rd.chose_expert] - rd.label[rd.chose_expert]
    assert 0.5 * run.cfg.action_noise < noise.std() < 1.5 * run.cfg.action_noise, noise.std()
    assert np.abs(rd.applied).max() <= 1.0
    perturbed = np.abs(rd.initial_state[:, :2]).sum(axis=1) > 0
    assert perturbed.any() and not perturbed.all()
    for i in (0, rd.obs.shape[1] - 1):  # a perturbed start and one at rest
        env = gym.make(ds.ENV_ID, scenario="random", **rd.env_kwargs[i])
        expert = rotorgym.experts.make("nmpc", env)
        obs, info = env.reset(seed=rd.seed + i, options={"initial_state": rd.initial_state[i]})
        for t in range(rd.obs.shape[0]):
            np.testing.assert_array_equal(obs, rd.obs[t, i])
            np.testing.assert_array_equal(expert(obs, info), rd.label[t, i])
            obs, _, terminated, truncated, info = env.step(rd.applied[t, i])
            if terminated or truncated:
                break
        env.close()
    # The dataset is every valid pair of both rounds.
    assert run.rows[-1]["samples"] == sum(int(r.valid.sum()) for r in run.rounds)


def test_student_fit_reduces_the_error(run):
    bc = run.rows[0]
    # The untrained student's error on the behaviour-cloning data against the fitted one's.
    assert bc["mse_dataset"] < 0.5 * bc["mse_new_before"], bc
    assert bc["loss_last"] < bc["loss_first"], bc


@pytest.mark.parametrize("form", ["numpy_policy", "native_policy"])
def test_policy_forms_equal_the_torch_student(ds, run, form):
    rd = run.rounds[1]
    obs = rd.obs.reshape(-1, ds.OBS_DIM)
    # Some observations beyond the normalizer's clip too.
    obs = np.concatenate([obs, obs[:50] * 40.0]).astype(np.float32)
    with torch.no_grad():
        want = run.student(torch.from_numpy(obs)).clamp(-1.0, 1.0).numpy()
    policy = getattr(ds, form)(run.student)
    got = policy(obs)
    np.testing.assert_allclose(got, want, atol=2e-5)
    np.testing.assert_allclose(policy(obs[7]), want[7], atol=2e-5)
    if form == "native_policy":
        # one observation gives the bits its row of the batch got
        assert policy(obs[7]).tobytes() == got[7].tobytes()


def test_saved_student_loads_equal(ds, run, tmp_path):
    path = tmp_path / "student.pt"
    ds.save_student(run.student, run.cfg, path)
    back = ds.load_student(path)
    for k, v in run.student.state_dict().items():
        assert torch.equal(v, back.state_dict()[k]), k


def test_briefly_trained_student_beats_hover_on_a_random_reference(ds, run):
    cfg = run.cfg
    # A constant hover thrust: the expert's label at rest at the start of an unperturbed env.
    hover = run.rounds[0].label[0, -1].copy()
    hover[:] = hover.mean()
    student = ds.evaluate_random(ds.native_policy(run.student), cfg, 3, max_steps=300)
    still = ds.evaluate_random(lambda o: np.tile(hover, (o.shape[0], 1)), cfg, 3, max_steps=300)
    assert student["crash_rate"] == 0.0
    # Over each episode's rows up to its end or crash (a crash only shortens the hover's).
    hover_rms = float(np.mean(still["rms"]))
    assert hover_rms > 0.05, still
    assert student["rms_mean"] < 0.5 * hover_rms, (student, still)


def test_same_seed_same_weights(ds):
    small = dict(num_envs=4, steps=40, bc_updates=50, dagger_updates=30)
    runs = [ds.train(tiny(ds, seed=s, **small), log=lambda s: None, evaluate_each_round=False) for s in (1, 1, 2)]
    a, b, c = (r.student.state_dict() for r in runs)
    for k in a:
        assert torch.equal(a[k], b[k]), k
    assert any(not torch.equal(a[k], c[k]) for k in a)


def test_rotor_input_records_the_rotor_speeds_on_the_crazyflie(ds):
    # On the lagging Crazyflie the student's inputs are the observation and the rotor
    # speeds (krad/s); replaying env 0 of the DAgger round in a single env gives both.
    cfg = tiny(ds, seed=4, num_envs=4, steps=40, bc_updates=50, dagger_updates=30, rotor_input=True,
               env_kwargs={"airframe": "cf2x", "action_mode": "ctbr"}, expert_options={"qp_solver": "active_set"})
    run = ds.train(cfg, log=lambda s: None, evaluate_each_round=False)
    rd = run.rounds[1]
    assert rd.obs.shape[-1] == ds.OBS_DIM + ds.ROTOR_DIM == run.student.in_dim
    env = gym.make(ds.ENV_ID, scenario="random", airframe="cf2x", action_mode="ctbr", **rd.env_kwargs[0])
    obs, info = env.reset(seed=rd.seed, options={"initial_state": rd.initial_state[0]})
    for t in range(rd.obs.shape[0]):
        np.testing.assert_array_equal(rd.obs[t, 0, : ds.OBS_DIM], obs)
        np.testing.assert_allclose(rd.obs[t, 0, ds.OBS_DIM :], info["rotor_speed"] * ds.ROTOR_SCALE, rtol=1e-6)
        obs, _, terminated, truncated, info = env.step(rd.applied[t, 0])
        if terminated or truncated:
            break
    env.close()
    policy = ds.native_policy(run.student)
    with torch.no_grad():
        want = run.student(torch.from_numpy(rd.obs[5])).clamp(-1.0, 1.0).numpy()
    np.testing.assert_allclose(policy(rd.obs[5]), want, atol=2e-5)
