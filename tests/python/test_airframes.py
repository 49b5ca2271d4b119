"""Airframes, rotor layouts, action modes, plant effects and domain randomization through
the Gymnasium API: the checkers, info keys, determinism, vector-env equality and bad input."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rotorgym

MODES = ["motor", "ctbr", "attitude"]
AIRFRAMES = ["thesis", "cf2x", "cf2x_l250", "cf21bl"]
RANDOMIZE = {"mass": 0.2, "inertia": 0.2, "f_max": 0.2, "motor_time_constant": [0.05, 0.2]}


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_check_env_passes_in_every_mode_and_airframe(airframe, mode):
    env = gym.make("rotorgym/Hover-v0", airframe=airframe, action_mode=mode)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.action_space == gym.spaces.Box(-1, 1, (4,), np.float32)


def test_airframes_are_listed_with_their_sources():
    assert set(rotorgym.AIRFRAMES) == {"thesis", "cf2x", "cf2x_l250", "cf21bl"}
    cf = rotorgym.AIRFRAMES["cf2x"]
    p = cf["parameters"]
    assert p["mass"] == 0.027 and p["arm"] == 0.0397 and p["rotor_layout"] == "x"
    assert p["inertia"] == [1.4e-5, 1.4e-5, 2.17e-5]
    assert abs(p["yaw_coeff"] - 7.94e-12 / 3.16e-10) < 1e-12
    assert abs(4 * p["f_max"] / (0.027 * 9.81) - 2.25) < 1e-12
    assert any("Förster" in src for _, src in cf["sources"])
    assert any("motor_time_constant" in field for field, _ in cf["sources"])


def test_info_holds_quaternion_plant_and_rotor_speed():
    env = gym.make("rotorgym/Hover-v0", airframe="cf2x")
    obs, info = env.reset(seed=0)
    assert info["quaternion"].shape == (4,) and abs(np.linalg.norm(info["quaternion"]) - 1) < 1e-12
    assert info["plant"]["mass"] == pytest.approx(0.027)
    assert info["plant_vector"].dtype == np.float32
    assert list(info["plant"]) == list(rotorgym.PLANT_PARAMETERS)
    hover_speed = np.sqrt(0.027 * 9.81 / 4 / rotorgym.AIRFRAMES["cf2x"]["parameters"]["thrust_coefficient"])
    assert np.allclose(info["rotor_speed"], hover_speed)
    _, _, _, _, info = env.step(env.action_space.sample())
    assert "quaternion" in info and "rotor_speed" in info
    # The thesis plant has no known thrust coefficient: no rotor speed.
    _, info = gym.make("rotorgym/Hover-v0").reset(seed=0)
    assert "rotor_speed" not in info and "quaternion" in info


def _plants(env, seeds):
    return np.array([env.reset(seed=s)[1]["plant_vector"] for s in seeds])


def test_randomized_plants_are_within_range_deterministic_and_differ_across_seeds():
    kwargs = {"airframe": "cf2x", "randomize": {**RANDOMIZE, "action_delay": [0, 2], "wind": [-1.0, 1.0]}}
    env = gym.make("rotorgym/Hover-v0", **kwargs)
    names = list(rotorgym.PLANT_PARAMETERS)
    col = {n: names.index(n) for n in names}
    v = _plants(env, range(200))
    m = v[:, col["mass"]]
    assert m.min() >= 0.027 * 0.8 - 1e-7 and m.max() <= 0.027 * 1.2 + 1e-7
    assert m.max() - m.min() > 0.027 * 0.3  # the whole range is visited
    # Inertia is scaled together: the ratios stay those of the preset.
    assert np.allclose(v[:, col["izz"]] / v[:, col["ixx"]], 2.17 / 1.4, rtol=1e-5)
    assert set(np.unique(v[:, col["action_delay"]])) == {0.0, 1.0, 2.0}
    tau = v[:, col["motor_time_constant"]]
    assert tau.min() >= 0.05 - 1e-7 and tau.max() <= 0.2 + 1e-7
    for w in ("wind_north", "wind_east", "wind_down"):
        assert np.abs(v[:, col[w]]).max() <= 1.0 + 1e-6
    again = _plants(gym.make("rotorgym/Hover-v0", **kwargs), range(200))
    assert np.array_equal(v, again)
    assert len({tuple(r) for r in v}) == 200


def test_reset_options_fix_the_plant_for_one_episode():
    env = gym.make("rotorgym/Hover-v0", airframe="cf2x", randomize={"mass": 0.2})
    _, info = env.reset(seed=1, options={"plant": {"mass": 0.03, "motor_time_constant": 0.05}})
    assert info["plant"]["mass"] == pytest.approx(0.03)
    assert info["plant"]["motor_time_constant"] == pytest.approx(0.05)
    _, info = env.reset(seed=1)
    assert info["plant"]["mass"] != pytest.approx(0.03)


def test_bad_plant_options_raise_and_change_nothing():
    env = gym.make("rotorgym/Hover-v0", airframe="cf2x")
    env.reset(seed=3)
    before = env.step(np.zeros(4, np.float32))[4]["state"]
    with pytest.raises(ValueError, match="mass"):
        env.reset(options={"plant": {"mass": -1.0}})
    with pytest.raises(ValueError, match="bogus"):
        env.reset(options={"plant": {"bogus": 1.0}})
    with pytest.raises(ValueError, match="hover"):
        env.reset(options={"plant": {"mass": 1.0}})
    # The running episode is untouched: it still steps from where it was.
    _, _, _, _, info = env.step(np.zeros(4, np.float32))
    assert np.linalg.norm(info["state"][:3] - before[:3]) < 0.1


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"airframe": "phantom"}, "airframe"),
        ({"action_mode": "pwm"}, "action_mode"),
        ({"rotor_layout": "h"}, "rotor_layout"),
        ({"randomize": {"mass": 1.5}}, "mass"),
        ({"randomize": {"mass": [0.5, 0.1]}}, "mass"),
        ({"randomize": {"f_max": [0.05, 0.2]}, "airframe": "cf2x"}, "hover"),
        ({"randomize": {"izz": [1e-5, 1e-4]}, "airframe": "cf2x"}, "inertia|izz"),
        ({"randomize": {"drag": 0.2}}, "drag"),
        ({"randomize": {"warp": 0.1}}, "warp"),
        ({"dt": 1e-9}, "dt"),
        ({"substeps": 10**6}, "substeps"),
        ({"ceiling": 2.0}, "flight volume"),
        ({"turbulence": -1.0}, "turbulence"),
        ({"rate_limits": [1.0, -1.0, 1.0]}, "rate_limits"),
    ],
)
def test_parameters_that_cannot_fly_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("rotorgym/Hover-v0", **kwargs)


def test_num_envs_beyond_the_cap_is_refused():
    with pytest.raises(ValueError, match="num_envs"):
        rotorgym.QuadrotorVectorEnv("hover", num_envs=10**7)


@pytest.mark.parametrize("mode", MODES)
def test_vector_env_equals_single_envs_with_randomization(mode):
    n = 5
    kwargs = {
        "airframe": "cf2x",
        "action_mode": mode,
        "randomize": {**RANDOMIZE, "action_delay": [0, 2]},
        "turbulence": 0.3,
        "rotor_drag": 0.01,
        "ground_effect": True,
    }
    venv = gym.make_vec(
        "rotorgym/Hover-v0", num_envs=n, vectorization_mode="vector_entry_point", num_chunks=2, **kwargs
    )
    singles = [gym.make("rotorgym/Hover-v0", **kwargs) for _ in range(n)]
    obs, info = venv.reset(seed=20)
    for i, env in enumerate(singles):
        o, inf = env.reset(seed=20 + i)
        assert np.array_equal(obs[i], o)
        assert np.array_equal(info["plant_vector"][i], inf["plant_vector"])
    rng = np.random.default_rng(1)
    done = np.zeros(n, bool)
    for _ in range(300):
        a = rng.uniform(-0.3, 0.3, size=(n, 4)).astype(np.float32)
        obs, rew, term, trunc, info = venv.step(a)
        for i, env in enumerate(singles):
            if done[i]:
                o, inf = env.reset()
                r = 0.0
            else:
                o, r, _, _, inf = env.step(a[i])
            assert np.array_equal(obs[i], o), i
            assert rew[i] == r, i
            assert np.array_equal(info["state"][i], inf["state"]), i
            assert np.array_equal(info["quaternion"][i], inf["quaternion"]), i
            assert np.array_equal(info["rotor_speed"][i], inf["rotor_speed"]), i
        done = term | trunc


@pytest.mark.parametrize("mode", ["ctbr", "attitude"])
def test_a_level_hover_command_holds_the_cf2x_in_the_air(mode):
    # The hover action of the mode: collective m g, zero rates (or level attitude).
    env = gym.make("rotorgym/Hover-v0", airframe="cf2x", action_mode=mode)
    f_max = rotorgym.AIRFRAMES["cf2x"]["parameters"]["f_max"]
    a0 = 2 * 0.027 * 9.81 / (4 * f_max) - 1
    state = np.zeros(12)
    state[2] = -1.5
    env.reset(seed=0, options={"initial_state": state})
    for _ in range(300):
        _, _, term, _, info = env.step(np.array([a0, 0, 0, 0], np.float32))
        assert not term
    assert abs(info["state"][2] + 1.5) < 0.05
    assert np.abs(info["state"][9:12]).max() < 1e-3


def _fly(env, expert, seed, steps=400):
    obs, info = env.reset(seed=seed)
    expert.reset()
    errors = []
    for _ in range(steps):
        obs, _, term, trunc, info = env.step(expert(obs, info))
        assert not term
        errors.append(info["state"][:3] - info["reference"])
    return np.sqrt(np.mean(np.square(errors), axis=0))


def test_a_privileged_expert_plans_on_the_episode_plant():
    # 30 % heavier than nominal in every episode. The linear MPC has no integral action: on
    # the nominal model it holds the set point with a steady sag (measured 6.4 mm); planning
    # on the true plant it has none.
    heavy = 0.482 * 1.3
    env = gym.make("rotorgym/Hover-v0", randomize={"mass": [heavy, heavy]})
    sag = {}
    for known in (False, True):
        expert = rotorgym.experts.make("mpc", env, known_plant=known)
        obs, info = env.reset(seed=3)
        assert info["plant"]["mass"] == pytest.approx(heavy)
        for _ in range(500):
            obs, _, term, trunc, info = env.step(expert(obs, info))
            assert not term
        sag[known] = info["state"][2] - info["reference"][2]
    assert sag[False] > 0.004, sag
    assert abs(sag[True]) < 0.1 * sag[False], sag


@pytest.mark.parametrize("mode", ["ctbr", "attitude"])
def test_experts_fly_in_rate_and_attitude_modes(mode):
    # Measured average RMS over the first 3 s of smooth (seed 0), held to 1.25x.
    measured = {
        "ctbr": {"mpc": 0.0333, "sdre": 0.0317, "nmpc": 0.0142, "blended": 0.0144},
        "attitude": {"mpc": 0.0376, "sdre": 0.0325, "nmpc": 0.0176, "blended": 0.0177},
    }[mode]
    env = gym.make("rotorgym/Track-v0", scenario="smooth", action_mode=mode)
    for name in rotorgym.experts.NAMES:
        rms = _fly(env, rotorgym.experts.make(name, env), seed=0, steps=300)
        assert rms.mean() <= 1.25 * measured[name], (name, rms)


def test_rate_damping_without_motor_lag_is_refused():
    with pytest.raises(ValueError, match="rate_damping"):
        gym.make("rotorgym/Hover-v0", airframe="cf2x", action_mode="ctbr", motor_time_constant=0.0)


def test_the_sdre_hovers_the_crazyflie_through_the_firmware_controller():
    """Hover-v0, seeds 0-4, ctbr through inner_loop="crazyflie": measured 0 crashes and a
    worst final error of 0.0141 cm at the firmware loop's default 15 substeps (0.0142 cm at
    its former 5; 0.48 cm before the firmware-aware inverse); held to 1.25x that."""
    worst = 0.0
    for seed in range(5):
        env = gym.make("rotorgym/Hover-v0", airframe="cf2x", action_mode="ctbr", inner_loop="crazyflie")
        expert = rotorgym.experts.make("sdre", env)
        obs, info = env.reset(seed=seed)
        terminated = truncated = False
        while not (terminated or truncated):
            obs, _, terminated, truncated, info = env.step(expert(obs, info))
        assert not terminated, seed
        worst = max(worst, float(np.linalg.norm(np.asarray(info["state"][:3]) - np.asarray(info["reference"]))))
    assert worst < 1.25 * 0.000141, worst
