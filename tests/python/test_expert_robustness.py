"""Experts on bad states, across episodes and under DAgger (a student's action applied).

- Every state gives a finite action in the action space, through the fallback (counted in
  the diagnostics) where the controller cannot act; calling an expert never raises for a
  bad state.
- An expert starts afresh by itself at every new episode: its first action after
  ``env.reset()`` equals a freshly made expert's, bit for bit.
- The input that was really applied (``info["thrust"]`` or ``expert.observe``) is the one
  the expert remembers as its previous input and feeds its observer.
"""

import gymnasium as gym
import numpy as np
import pytest

import rotorgym

NAMES = rotorgym.experts.NAMES
PITCH_GUARD = 1.3  # rad, rotorgym::control::DEFAULT_PITCH_GUARD


def _env(mode="motor", noise=False, scenario="helix"):
    kwargs = {"scenario": scenario, "action_mode": mode}
    if noise:
        kwargs["sensor_noise"] = 1.0
    return gym.make("rotorgym/Track-v0", **kwargs)


def _bad_states():
    """(label, state, outside the controllers' domain)."""
    hover = np.array([0, 0, -1, 0, 0, 0, 0, 0, 0, 0, 0, 0], dtype=np.float64)
    out = []
    for i in range(12):
        for v in (np.nan, np.inf, -np.inf):
            s = hover.copy()
            s[i] = v
            out.append((f"x[{i}]={v}", s, True))
    for th in (PITCH_GUARD, -PITCH_GUARD, np.pi / 2, -np.pi / 2, 2.0, -3.0, np.pi):
        s = hover.copy()
        s[4] = th
        out.append((f"theta={th}", s, True))
    for i, v in ((0, 1e6), (1, -1e12), (2, 1e300), (6, 1e6), (11, -1e6), (3, 1e6), (5, -1e9)):
        s = hover.copy()
        s[i] = v
        out.append((f"x[{i}]={v}", s, False))
    return out


@pytest.mark.parametrize("noise", [False, True])
@pytest.mark.parametrize("mode", ["motor", "ctbr", "attitude"])
@pytest.mark.parametrize("name", NAMES)
def test_every_state_gives_a_finite_action_in_the_action_space(name, mode, noise):
    env = _env(mode, noise)
    expert = rotorgym.experts.make(name, env)
    obs, info = env.reset(seed=0)
    action = expert(obs, info)
    obs, _, _, _, info = env.step(action)
    for label, state, outside in _bad_states():
        bad = dict(info, state=state)
        if noise:
            bad["measurement"] = state
        before = expert.diagnostics["fallback_count"]
        a = expert(obs, bad)  # never raises
        assert a.dtype == np.float32 and a.shape == (4,), label
        assert np.all(np.isfinite(a)) and env.action_space.contains(a), (label, a)
        d = expert.diagnostics
        assert d["fallback_count"] - before in (0, 1), label
        assert d["last_was_fallback"] == (d["fallback_count"] == before + 1), label
        # Behind the observer a finite outlier is filtered; a non-finite one is not.
        if outside and (not noise or not np.all(np.isfinite(state))):
            assert d["last_was_fallback"], label
    # The environment still steps with the last action, and a fresh episode flies.
    env.step(a)
    obs, info = env.reset(seed=1)
    for _ in range(100):
        obs, _, terminated, _, info = env.step(expert(obs, info))
        assert not terminated
    assert expert.diagnostics["fallback_count"] == 0


def test_a_state_of_the_wrong_length_is_refused():
    env = _env()
    expert = rotorgym.experts.make("mpc", env)
    obs, info = env.reset(seed=0)
    with pytest.raises(ValueError, match="12 values"):
        expert(obs, dict(info, state=np.zeros(11)))
    with pytest.raises(ValueError, match="4 rotor thrusts"):
        expert.observe(np.zeros(3))


@pytest.mark.parametrize("noise", [False, True])
@pytest.mark.parametrize("name", NAMES)
def test_the_first_action_of_an_episode_is_a_fresh_experts(name, noise):
    env = _env(noise=noise)
    expert = rotorgym.experts.make(name, env)
    obs, info = env.reset(seed=0)
    for _ in range(80):
        obs, *_, info = env.step(expert(obs, info))
    assert len(expert.solve_times) == 80
    # A new episode: the expert notices the reset by itself.
    obs, info = env.reset(seed=1)
    first = expert(obs, info)
    fresh = rotorgym.experts.make(name, env)
    assert np.array_equal(first, fresh(obs, info))
    assert len(expert.solve_times) == 1
    assert expert.diagnostics == {**fresh.diagnostics, "last_solve_time": expert.last_solve_time}
    # Both fly on identically, step for step.
    for _ in range(30):
        obs, *_, info = env.step(first)
        first = expert(obs, info)
        assert np.array_equal(first, fresh(obs, info))
    # A reset to a chosen state followed by steps the expert did not see (e.g. a warm-up
    # with other actions): the step counter went back, so the expert starts afresh too.
    start = info["state"].copy()
    start[5] = 0.4
    obs, info = env.reset(seed=2, options={"initial_state": start})
    for _ in range(3):
        obs, *_, info = env.step(np.zeros(4, np.float32))
    late = rotorgym.experts.make(name, env)
    assert np.array_equal(expert(obs, info), late(obs, info))


def _without_thrust(info):
    return {k: v for k, v in info.items() if k != "thrust"}


@pytest.mark.parametrize("noise", [False, True])
@pytest.mark.parametrize("name", NAMES)
def test_the_applied_input_is_the_previous_input(name, noise):
    """DAgger: the student's action is applied. The expert that reads the applied thrust
    from info acts like one told it by ``observe`` and unlike one that assumes its own
    action was applied."""
    env = _env(noise=noise)
    reads_info, told, assumes_own = (rotorgym.experts.make(name, env) for _ in range(3))
    obs, info = env.reset(seed=0)
    for _ in range(20):  # a few expert steps first, then the student takes over
        a = reads_info(obs, info)
        assert np.array_equal(a, told(obs, info)) and np.array_equal(a, assumes_own(obs, info))
        obs, *_, info = env.step(a)
    a = reads_info(obs, info)
    told(obs, info)
    assumes_own(obs, info)
    student = np.clip(a + np.array([0.4, -0.4, 0.3, -0.3], np.float32), -1, 1)
    obs, *_, info = env.step(student)
    assert not np.allclose(info["thrust"], (a + 1) / 2 * 2.5)
    next_reads = reads_info(obs, info)
    told.observe(info["thrust"])
    next_told = told(obs, _without_thrust(info))
    next_own = assumes_own(obs, _without_thrust(info))
    assert np.array_equal(next_reads, next_told)
    if name == "sdre" and not noise:
        # The SDRE has no memory of its input (and no observer without noise).
        assert np.array_equal(next_reads, next_own)
    else:
        assert not np.array_equal(next_reads, next_own)
