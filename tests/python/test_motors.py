"""motor_fall_time_constant=, motor_noise= and battery= through the Gymnasium API: the
keywords and plant-vector names, info["battery_voltage"], defaults bit for bit, the native
vector env against single envs, and refused inputs."""

import gymnasium as gym
import numpy as np
import pytest

import rotorgym

MOTORS = {
    "airframe": "cf2x",
    "motor_fall_time_constant": 0.1,
    "motor_noise": 0.03,
    "battery": "cf2x",
}


def test_keywords_and_plant_vector_names():
    names = dict(rotorgym.PARAMETERS)
    for key in ("motor_fall_time_constant", "motor_noise", "motor_noise_time", "battery"):
        assert key in names, key
    names = rotorgym.PLANT_PARAMETERS
    assert names[names.index("motor_fall_time_constant") + 1] == "motor_noise"
    _, info = gym.make("rotorgym/Hover-v0", **MOTORS).reset(seed=0)
    assert info["plant"]["motor_fall_time_constant"] == 0.1
    assert info["plant"]["motor_noise"] == pytest.approx(0.03)
    assert len(info["plant_vector"]) == len(rotorgym.PLANT_PARAMETERS)
    cf2x = rotorgym.BATTERIES["cf2x"]
    assert cf2x["parameters"]["capacity_mAh"] == 250.0 and len(cf2x["parameters"]["thrust_curve"]) == 4
    assert "pm_stm32f4.c" in cf2x["sources"] and "platform_defaults_cf2.h" in cf2x["sources"]


def _rollout(env, seed, steps=60):
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [(obs, info["thrust"], info.get("battery_voltage"))]
    for _ in range(steps):
        obs, _, te, tr, info = env.step(rng.uniform(-0.1, 0.1, 4).astype(np.float32))
        out.append((obs, info["thrust"], info.get("battery_voltage")))
        if te or tr:
            break
    return out


def test_defaults_are_bit_for_bit_and_the_battery_voltage_is_in_info():
    plain = _rollout(gym.make("rotorgym/Hover-v0", airframe="cf2x"), 3)
    off = _rollout(
        gym.make("rotorgym/Hover-v0", airframe="cf2x", motor_fall_time_constant=0.0, motor_noise=0.0, battery=None),
        3,
    )
    for (o0, t0, b0), (o1, t1, b1) in zip(plain, off, strict=True):
        assert np.array_equal(o0, o1) and np.array_equal(t0, t1) and b0 is None and b1 is None
    a = _rollout(gym.make("rotorgym/Hover-v0", **MOTORS), 3)
    b = _rollout(gym.make("rotorgym/Hover-v0", **MOTORS), 3)
    for (o0, t0, v0), (o1, t1, v1) in zip(a, b, strict=True):
        assert np.array_equal(o0, o1) and np.array_equal(t0, t1) and v0 == v1
    volts = [v for _, _, v in a]
    assert all(isinstance(v, float) and 3.0 < v < 4.2 for v in volts)
    assert volts[-1] < volts[1]


def test_vector_env_equals_single_envs_with_motor_effects():
    n = 3
    venv = gym.make_vec(
        "rotorgym/Hover-v0", num_envs=n, vectorization_mode="vector_entry_point", num_chunks=2, **MOTORS
    )
    singles = [gym.make("rotorgym/Hover-v0", **MOTORS) for _ in range(n)]
    obs, info = venv.reset(seed=7)
    assert info["battery_voltage"].shape == (n,)
    for i, env in enumerate(singles):
        o, inf = env.reset(seed=7 + i)
        assert np.array_equal(obs[i], o) and info["battery_voltage"][i] == inf["battery_voltage"]
    rng = np.random.default_rng(0)
    for _ in range(40):
        a = rng.uniform(-0.1, 0.1, (n, 4)).astype(np.float32)
        obs, _, term, trunc, info = venv.step(a)
        assert not (term | trunc).any()
        for i, env in enumerate(singles):
            o, _, _, _, inf = env.step(a[i])
            assert np.array_equal(obs[i], o), i
            assert np.array_equal(info["thrust"][i], inf["thrust"]), i
            assert info["battery_voltage"][i] == inf["battery_voltage"], i
    plain = gym.make_vec("rotorgym/Hover-v0", num_envs=2, vectorization_mode="vector_entry_point")
    assert "battery_voltage" not in plain.reset(seed=0)[1]


@pytest.mark.parametrize(
    "kwargs,needle",
    [
        ({"motor_fall_time_constant": -0.01}, "motor_fall_time_constant"),
        ({"motor_noise": -0.1}, "motor_noise"),
        ({"motor_noise": 0.1, "motor_noise_time": 0.0}, "motor_noise_time"),
        ({"randomize": {"motor_noise": [-0.1, 0.1]}}, "motor_noise"),
        ({"airframe": "cf2x", "battery": "lipo"}, '"lipo"'),
        ({"airframe": "cf2x", "battery": {"volts": 4.0}}, '"volts"'),
        ({"airframe": "cf2x", "battery": {"capacity_mAh": 0.0}}, "capacity_mAh"),
        ({"airframe": "cf2x", "battery": {"thrust_curve": [1.0, 2.0]}}, "thrust_curve"),
        ({"battery": "cf2x"}, "hover"),
    ],
)
def test_bad_inputs_are_refused_naming_the_key(kwargs, needle):
    with pytest.raises(ValueError) as err:
        gym.make("rotorgym/Hover-v0", **kwargs)
    assert needle in str(err.value), str(err.value)
