"""The package reads its names, figures and configuration from the compiled core, once."""

import importlib.metadata
import pickle

import gymnasium as gym
import numpy as np
import pytest

import rotorgym
from rotorgym import _native, cli, datasets, envs, experts

CONFIGURATION = ("dt", "f_max", "max_steps", "action_mode", "has_rotor_speed", "has_measurement")


@pytest.mark.parametrize(
    ("task", "kwargs"),
    [
        ("hover", {}),
        ("helix", {"airframe": "cf2x", "action_mode": "ctbr"}),
        ("random", {"sensor_noise": 0.01, "f_max": 3.0, "thrust_coefficient": 1e-8}),
    ],
)
def test_single_and_batch_envs_expose_the_same_configuration(task, kwargs):
    single = _native.NativeEnv(task, 0, **kwargs)
    batch = _native.NativeBatchEnv(task, 2, 0, **kwargs)
    for name in CONFIGURATION:
        assert getattr(single, name) == getattr(batch, name), name
    venv = rotorgym.QuadrotorVectorEnv(task, 2, **kwargs)
    env = envs.QuadrotorEnv(task, **kwargs)
    for name in ("dt", "f_max", "action_mode"):
        assert getattr(venv, name) == getattr(env, name), name
    assert venv._rotor_speed == env._rotor_speed == single.has_rotor_speed
    # max_steps is the task's, before any reset.
    assert single.max_steps == round(single.max_steps) > 0
    single.reset(0)
    assert single.max_steps == batch.max_steps


def test_names_come_from_the_core():
    assert rotorgym.SCENARIOS == tuple(_native.SCENARIOS) == ("smooth", "helix", "lines", "spiral", "random")
    assert rotorgym.THESIS_SCENARIOS == ("smooth", "helix", "lines", "spiral")
    assert rotorgym.TASKS == (*rotorgym.SCENARIOS, "hover")
    assert rotorgym.CONTROLLERS == experts.NAMES == tuple(_native.CONTROLLERS)
    assert datasets.SCENARIOS == rotorgym.TASKS
    assert cli.SCENARIOS == rotorgym.THESIS_SCENARIOS and cli.TASKS == rotorgym.TASKS
    assert cli.ACTION_MODES == rotorgym.ACTION_MODES == ("motor", "ctbr", "attitude")
    assert cli.THESIS_RMS == rotorgym.THESIS_RMS


def test_thesis_table_is_the_crates_and_has_no_mpc_row():
    table = rotorgym.THESIS_RMS
    assert set(table) == {"sdre", "nmpc", "blended"}
    for rows in table.values():
        assert tuple(rows) == rotorgym.THESIS_SCENARIOS
        for x, y, z, average in rows.values():
            assert abs((x + y + z) / 3 - average) < 1.5e-4
    # Tables 4.2, 5.2 and 6.2: the smooth row of each.
    assert table["sdre"]["smooth"] == (1.8916, 1.8898, 1.4606, 1.7473)
    assert table["nmpc"]["smooth"] == (1.0632, 0.9317, 0.4905, 0.8285)
    assert table["blended"]["smooth"] == (0.8677, 0.7090, 0.4798, 0.6855)


def test_version_is_the_distributions():
    assert rotorgym.__version__ == _native.__version__
    assert rotorgym.__version__ == importlib.metadata.version("rotorgym")


def test_every_module_lists_its_public_names():
    import rotorgym.control
    import rotorgym.policies
    import rotorgym.rollouts
    import rotorgym.vector

    modules = (rotorgym, rotorgym.control, rotorgym.policies, rotorgym.rollouts, rotorgym.vector, cli, datasets, envs,
               experts)
    for module in modules:
        assert all(hasattr(module, name) for name in module.__all__), module.__name__


def test_reset_options_are_read_once_for_every_env():
    parsed = envs.parse_reset_options({"initial_state": np.zeros(12), "plant": {"mass": 1.0}})
    assert parsed.initial_state.dtype == np.float64 and parsed.plant == {"mass": 1.0}
    assert envs.parse_reset_options(None) == (None, None)
    with pytest.raises(ValueError, match="unknown reset options"):
        envs.parse_reset_options({"start": 0})
    with pytest.raises(ValueError, match=r"shape \(3, 12\)"):
        envs.parse_reset_options({"initial_state": np.zeros(12)}, (3, 12))
    venv = rotorgym.QuadrotorVectorEnv("hover", 2)
    with pytest.raises(ValueError, match="unknown reset options"):
        venv.reset(seed=0, options={"start": 0})
    with pytest.raises(ValueError, match="must be a dict"):
        gym.make("rotorgym/Hover-v0").reset(seed=0, options={"plant": 1.0})


def test_envs_pickle_by_their_constructor_arguments():
    env = envs.TrackEnv("lines", f_max=3.0)
    copy = pickle.loads(pickle.dumps(env))
    assert type(copy) is envs.TrackEnv and copy.scenario == "lines" and copy.params == {"f_max": 3.0}
    hover = pickle.loads(pickle.dumps(envs.HoverEnv(airframe="cf2x")))
    assert type(hover) is envs.HoverEnv and hover.task == "hover" and hover.params == {"airframe": "cf2x"}
    plain = pickle.loads(pickle.dumps(envs.QuadrotorEnv("spiral", mass=0.5)))
    assert plain.task == "spiral" and plain.params == {"mass": 0.5}
    a, _ = env.reset(seed=3)
    b, _ = copy.reset(seed=3)
    np.testing.assert_array_equal(a, b)


def test_dataset_ids_are_read_by_minaris_parser():
    assert datasets.is_dataset_id("rotorgym/hover-sdre-v0")
    assert datasets.is_dataset_id("name-v12")
    for text in ("rotorgym/hover-sdre", "./out", "a b-v0", "", 3):
        assert not datasets.is_dataset_id(text), text
