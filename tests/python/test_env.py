"""The Gymnasium contract of rotorgym/Track-v0 and rotorgym/Hover-v0."""

import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rotorgym

IDS = [("rotorgym/Track-v0", {"scenario": s}) for s in rotorgym.SCENARIOS] + [("rotorgym/Hover-v0", {})]


@pytest.mark.parametrize("env_id,kwargs", IDS)
def test_check_env_passes_without_warnings(env_id, kwargs):
    # pytest turns every warning into an error (pyproject filterwarnings).
    env = gym.make(env_id, **kwargs)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def _rollout(env, seed, actions):
    obs, info = env.reset(seed=seed)
    out = [obs.copy(), info["state"].copy()]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out += [obs.copy(), np.array([r]), info["state"].copy(), info["thrust"].copy()]
        if term or trunc:
            break
    return out


@pytest.mark.parametrize("env_id,kwargs", [IDS[4], IDS[5], IDS[1]])
def test_same_seed_same_actions_give_identical_floats(env_id, kwargs):
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.2, 0.2, size=(200, 4)).astype(np.float32)
    a = _rollout(gym.make(env_id, **kwargs), 42, actions)
    b = _rollout(gym.make(env_id, **kwargs), 42, actions)
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert np.array_equal(x, y)


@pytest.mark.parametrize("env_id,kwargs", [IDS[4], IDS[5]])
def test_different_seeds_differ(env_id, kwargs):
    env = gym.make(env_id, **kwargs)
    o1, _ = env.reset(seed=1)
    o2, _ = env.reset(seed=2)
    assert not np.array_equal(o1, o2)


def test_unseeded_resets_continue_the_stream():
    env = gym.make("rotorgym/Hover-v0")
    env.reset(seed=7)
    second = env.reset()[1]["state"]
    env.reset(seed=7)
    assert np.array_equal(env.reset()[1]["state"], second)


def test_initial_state_is_honoured_exactly():
    s = np.array([0.3, -0.2, -1.5, 0.1, -0.2, 0.4, 0.2, 0.1, -0.3, 0.5, 0.2, -0.1])
    for env_id, kwargs in IDS:
        env = gym.make(env_id, **kwargs)
        obs, info = env.reset(seed=0, options={"initial_state": s})
        np.testing.assert_allclose(info["state"], s, rtol=0, atol=1e-12)
        assert info["t"] == 0.0


def test_info_holds_the_documented_keys(hover_action):
    env = gym.make("rotorgym/Track-v0", scenario="helix")
    _, info = env.reset(seed=0)
    _, _, _, _, info = env.step(hover_action)
    assert info["state"].dtype == np.float64 and info["state"].shape == (12,)
    assert info["t"] == pytest.approx(0.01)
    assert info["reference"].shape == (3,)
    np.testing.assert_allclose(info["thrust"], 0.482 * 9.81 / 4, rtol=1e-6)
    assert set(info["reward_terms"]) == {"alive", "position", "velocity", "attitude", "rates", "action", "crash"}


@pytest.mark.parametrize(
    "bad",
    [
        np.array([np.nan, 0, 0, 0], np.float32),
        np.array([0, np.inf, 0, 0], np.float32),
        np.array([0, 0, -np.inf, 0]),
        np.zeros(3, np.float32),
        np.zeros(5, np.float32),
        np.zeros((2, 2), np.float32),
        [0.0, 0.0],
    ],
)
def test_bad_actions_raise_value_error_and_leave_the_state_unchanged(bad, hover_action):
    env = gym.make("rotorgym/Track-v0", scenario="smooth")
    ref = gym.make("rotorgym/Track-v0", scenario="smooth")
    env.reset(seed=0)
    ref.reset(seed=0)
    env.step(hover_action)
    ref.step(hover_action)
    with pytest.raises(ValueError):
        env.step(bad)
    a = np.array([0.1, -0.1, 0.05, 0.0], np.float32)
    o1, r1, _, _, i1 = env.step(a)
    o2, r2, _, _, i2 = ref.step(a)
    assert np.array_equal(o1, o2) and r1 == r2 and i1["t"] == i2["t"]


def test_out_of_range_actions_are_clipped():
    env = gym.make("rotorgym/Track-v0")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([5, -5, 1.5, -1.5], np.float32))
    np.testing.assert_allclose(info["thrust"], [2.5, 0.0, 2.5, 0.0])


def test_step_before_reset_raises_a_clear_error():
    env = rotorgym.TrackEnv("smooth")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(4, np.float32))
    wrapped = gym.make("rotorgym/Track-v0")
    with pytest.raises(gym.error.ResetNeeded):
        wrapped.step(np.zeros(4, np.float32))


def test_unknown_scenario_and_bad_parameters_raise_value_error():
    with pytest.raises(ValueError, match="unknown scenario"):
        gym.make("rotorgym/Track-v0", scenario="loop")
    with pytest.raises(ValueError, match="mass"):
        gym.make("rotorgym/Track-v0", mass=-1.0)
    with pytest.raises(ValueError, match="too low to hover"):
        gym.make("rotorgym/Hover-v0", f_max=1.0)
    with pytest.raises(ValueError, match="unknown parameter"):
        gym.make("rotorgym/Hover-v0", mas=0.5)
    with pytest.raises(ValueError, match="3 numbers"):
        gym.make("rotorgym/Hover-v0", inertia=[0.1, 0.1])
    with pytest.raises(ValueError, match="initial_state"):
        gym.make("rotorgym/Hover-v0").reset(options={"initial_state": np.zeros(11)})
    with pytest.raises(ValueError, match="not finite"):
        gym.make("rotorgym/Hover-v0").reset(options={"initial_state": np.full(12, np.nan)})


def test_parameters_override_the_plant(hover_action):
    # Doubling the mass makes the nominal hover action sink.
    env = gym.make("rotorgym/Track-v0", mass=0.964)
    env.reset(seed=0)
    for _ in range(50):
        _, _, _, _, info = env.step(hover_action)
    assert info["state"][2] > -1.0 + 0.5 * 0.5 * 9.81 * 0.5**2 * 0.9


@pytest.mark.parametrize("scenario,steps", [("smooth", 1000), ("helix", 1000), ("lines", 2000), ("spiral", 2000)])
def test_truncation_at_the_scenario_end(scenario, steps):
    # Fly the reference open-loop-free: reset each step onto the reference is not possible, so
    # instead widen the tracking limit and hover; the episode must end by truncation exactly.
    env = gym.make("rotorgym/Track-v0", scenario=scenario, max_tracking_error=100.0)
    env.reset(seed=0)
    a = np.full(4, 2.0 * 0.482 * 9.81 / 4 / 2.5 - 1.0, np.float32)
    for k in range(1, steps + 1):
        _, _, term, trunc, info = env.step(a)
        assert not term
        if trunc:
            break
    assert k == steps and trunc
    assert info["t"] == pytest.approx(steps * 0.01)
    with pytest.raises(RuntimeError, match="ended"):
        env.unwrapped.step(a)


def _reference_speeds(seeds, **kwargs):
    """Largest per-axis reference speed (m/s, finite differences at the control rate) over
    the `random` episodes of `seeds`, flown open loop with a wide tracking limit."""
    env = gym.make("rotorgym/Track-v0", scenario="random", max_tracking_error=100.0, ceiling=100.0,
                   half_width=100.0, **kwargs)
    a = np.full(4, 2.0 * 0.482 * 9.81 / 4 / 2.5 - 1.0, np.float32)
    top = np.zeros(3)
    for seed in seeds:
        _, info = env.reset(seed=seed)
        refs = [info["reference"]]
        for _ in range(1000):
            _, _, term, trunc, info = env.step(a)
            refs.append(info["reference"])
            if term or trunc:
                break
        top = np.maximum(top, np.abs(np.diff(np.array(refs), axis=0)).max(axis=0) / 0.01)
    return top


def test_random_reference_limits_widen_the_horizontal_envelope():
    default = _reference_speeds(range(8))
    wide = _reference_speeds(range(8), random_max_speed=3.5, random_max_accel=6.0, random_max_frequency=3.0)
    assert default.max() < 2.0, default
    # Faster horizontally, within the new bound; the vertical axis keeps the default bound.
    assert wide[:2].max() > 1.5 * default[:2].max(), (wide, default)
    assert wide[:2].max() <= 3.5 and wide[2] <= 2.0, wide
    for key, bad in [("random_max_speed", 0.0), ("random_max_accel", float("nan")), ("random_max_frequency", 0.2)]:
        with pytest.raises(ValueError, match=key):
            gym.make("rotorgym/Track-v0", scenario="random", **{key: bad})


def test_hover_truncates_after_five_seconds():
    env = gym.make("rotorgym/Hover-v0")
    env.reset(seed=3, options={"initial_state": np.array([0, 0, -2.0] + [0.0] * 9)})
    a = np.full(4, 2.0 * 0.482 * 9.81 / 4 / 2.5 - 1.0, np.float32)
    n = 0
    while True:
        _, _, term, trunc, _ = env.step(a)
        n += 1
        if term or trunc:
            break
    assert trunc and not term and n == 500


def test_a_crash_terminates_with_a_penalty():
    env = gym.make("rotorgym/Track-v0")
    env.reset(seed=0)
    total = 0.0
    for _ in range(300):
        _, r, term, trunc, info = env.step(np.full(4, -1.0, np.float32))
        total += r
        if term:
            break
    assert term and info["termination"] == "ground_contact"
    assert info["reward_terms"]["crash"] == -50.0
    assert total < 0


def test_readme_example_runs_as_written():
    text = (Path(__file__).parents[2] / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    example = next(b for b in blocks if "gym.make" in b)
    exec(compile(example, "README example", "exec"), {})


def test_rgb_array_frames_show_the_quadrotor_and_follow_it(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # check_env also builds the "rerun" mode, which writes ./rotorgym.rrd
    env = gym.make("rotorgym/Track-v0", scenario="helix", render_mode="rgb_array")
    check_env(env.unwrapped)
    assert (tmp_path / "rotorgym.rrd").exists()
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (360, 480, 3) and first.dtype == np.uint8
    # The front rotor is drawn red; it is in the picture.
    red = np.all(first == [214, 39, 40], axis=-1)
    assert red.sum() > 10
    expert = rotorgym.experts.make("sdre", env)
    obs, info = env.reset(seed=0)
    for _ in range(300):
        obs, *_, info = env.step(expert(obs, info))
    later = env.render()
    moved = np.argwhere(np.all(later == [214, 39, 40], axis=-1)).mean(axis=0)
    assert np.linalg.norm(moved - np.argwhere(red).mean(axis=0)) > 20  # the quad moved on screen


def test_sb3_default_render_mode_is_accepted():
    env = gym.make("rotorgym/Hover-v0", render_mode="rgb_array")
    env.reset(seed=0)
    assert env.render().shape == (360, 480, 3)
