"""Minari datasets of expert episodes (rotorgym.datasets, ``python -m rotorgym dataset``).

Every dataset is read back through Minari's own loader and compared, bit for bit, with the
same expert flown directly here on the same seeds.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import rotorgym

minari = pytest.importorskip("minari")

from rotorgym import datasets  # noqa: E402

# A plant off the defaults in every way the environment spec has to carry: X layout, rate
# commands, sensor noise (the expert filters info["measurement"]) and a randomized mass.
ENV_KWARGS = {"rotor_layout": "x", "action_mode": "ctbr", "sensor_noise": 1.0, "randomize": {"mass": 0.1}}
SEED = 3
EPISODES = 2
INFO_KEYS = {"state", "t", "reference", "thrust", "quaternion", "reward_terms", "measurement", "plant_vector"}


def wobble(obs: np.ndarray) -> np.ndarray:
    """A policy that is not the expert: near-hover thrust nudged by the position error."""
    hover = 2.0 * 0.482 * 9.81 / 4.0 / 2.5 - 1.0
    return np.clip(hover + 0.05 * np.tanh(obs[[0, 1, 2, 3]]), -1.0, 1.0).astype(np.float32)


def fly(env_id, env_kwargs, expert, seed, episodes, dagger=None):
    """The expert flown directly: per episode, observations, actions, rewards, flags, infos."""
    env = gym.make(env_id, **env_kwargs)
    pilot = rotorgym.experts.make(expert, env)
    out = []
    for k in range(episodes):
        obs, info = env.reset(seed=seed + k)
        pilot.reset()
        plant = info["plant_vector"]
        ep = {"observations": [obs], "actions": [], "rewards": [], "terminations": [], "truncations": [],
              "infos": [info], "applied": [np.full(4, np.nan, np.float32)]}
        done = False
        while not done:
            label = pilot(obs, info)
            applied = label if dagger is None else dagger(obs)
            obs, reward, terminated, truncated, info = env.step(applied)
            if dagger is not None and hasattr(pilot, "observe"):
                pilot.observe(info["thrust"])
            ep["observations"].append(obs)
            ep["actions"].append(label)
            ep["applied"].append(applied)
            ep["rewards"].append(reward)
            ep["terminations"].append(terminated)
            ep["truncations"].append(truncated)
            ep["infos"].append(info)
            done = terminated or truncated
        rows = ep.pop("infos")
        infos = {key: np.array([r[key] for r in rows]) for key in ("state", "t", "reference", "thrust", "quaternion")}
        for key in ("measurement", "rotor_speed"):
            if key in rows[0]:
                infos[key] = np.array([r[key] for r in rows])
        infos["reward_terms"] = np.array([[r["reward_terms"][n] for n in rotorgym._native.REWARD_TERMS] for r in rows])
        infos["plant_vector"] = np.tile(plant, (len(rows), 1))
        if dagger is not None:
            infos["applied_action"] = np.array(ep["applied"])
        ep.pop("applied")
        out.append({**{k: np.array(v) for k, v in ep.items()}, "infos": infos})
    env.close()
    return out


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    return tmp_path_factory.mktemp("minari")


@pytest.fixture(scope="module")
def written(root):
    ds = datasets.write("rotorgym/track-random-sdre-v0", expert="sdre", scenario="random", episodes=EPISODES,
                        seed=SEED, env_kwargs=ENV_KWARGS, progress=False, data_path=root)
    return ds


@pytest.fixture(scope="module")
def loaded(root, written):
    # Through Minari's own loader, as the offline-RL libraries read it.
    old = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(root)
    try:
        yield minari.load_dataset("rotorgym/track-random-sdre-v0")
    finally:
        if old is None:
            del os.environ["MINARI_DATASETS_PATH"]
        else:
            os.environ["MINARI_DATASETS_PATH"] = old


def assert_episodes_equal(ds, direct, info_keys):
    assert ds.total_episodes == len(direct)
    assert ds.total_steps == sum(len(ep["rewards"]) for ep in direct)
    for stored, ref in zip(ds.iterate_episodes(), direct):
        for key in ("observations", "actions", "rewards", "terminations", "truncations"):
            got = getattr(stored, key)
            assert got.dtype == ref[key].dtype, key
            np.testing.assert_array_equal(got, ref[key], err_msg=key, strict=True)
        assert set(stored.infos) == info_keys
        for key in info_keys:
            np.testing.assert_array_equal(stored.infos[key], ref["infos"][key], err_msg=key, strict=True)


def test_episodes_equal_a_direct_rollout_bit_for_bit(loaded):
    direct = fly("rotorgym/Track-v0", {"scenario": "random", **ENV_KWARGS}, "sdre", SEED, EPISODES)
    assert_episodes_equal(loaded, direct, INFO_KEYS)
    assert all(ep["truncations"][-1] for ep in direct)  # the expert flies every episode to its end
    meta = list(loaded.storage.get_episode_metadata(range(EPISODES)))
    assert [m["seed"] for m in meta] == [SEED + k for k in range(EPISODES)]
    assert [m["total_steps"] for m in meta] == [len(ep["rewards"]) for ep in direct]
    assert [m["return"] for m in meta] == [float(np.sum(ep["rewards"])) for ep in direct]
    assert [m["termination"] for m in meta] == [None] * EPISODES
    # the randomized plant differs between episodes and is constant within one
    pv = [ep.infos["plant_vector"] for ep in loaded]
    assert pv[0].dtype == np.float32 and not np.array_equal(pv[0][0], pv[1][0])
    assert np.all(pv[0] == pv[0][0])


def test_metadata(loaded, written):
    meta = loaded.storage.metadata
    assert meta["algorithm_name"] == "rotorgym sdre expert (default settings)"
    assert meta["requirements"] == [f"rotorgym=={datasets.rotorgym_version()}"]
    lo, hi = meta["ref_min_score"], meta["ref_max_score"]
    assert np.isfinite(lo) and np.isfinite(hi) and hi > lo
    returns = [float(np.sum(ep.rewards)) for ep in loaded]
    assert hi == pytest.approx(np.mean(returns), rel=1e-12)
    assert minari.get_normalized_score(loaded, np.array([hi]))[0] == pytest.approx(1.0)
    spec = loaded.spec.env_spec
    assert isinstance(spec.entry_point, str) and spec.entry_point == "rotorgym.envs:TrackEnv"
    assert spec.kwargs == {"scenario": "random", **ENV_KWARGS}
    json.dumps(spec.kwargs)
    info = meta["rotorgym"]
    assert info["expert"] == "sdre" and info["scenario"] == "random" and info["seed"] == SEED
    assert info["env_kwargs"] == ENV_KWARGS and info["dagger"] is False
    assert set(info["infos"]) == INFO_KEYS
    assert info["reward_terms"] == list(rotorgym._native.REWARD_TERMS)
    assert info["plant_parameters"] == list(rotorgym.PLANT_PARAMETERS)
    assert loaded.spec.dataset_id == written.spec.dataset_id


def test_recover_environment_rebuilds_the_same_env(loaded):
    recovered = loaded.recover_environment()
    original = gym.make("rotorgym/Track-v0", scenario="random", **ENV_KWARGS)
    assert recovered.unwrapped.params == original.unwrapped.params
    assert recovered.unwrapped.action_mode == "ctbr" and recovered.unwrapped.scenario == "random"
    for seed in (SEED, SEED + 1):
        a, ia = recovered.reset(seed=seed)
        b, ib = original.reset(seed=seed)
        np.testing.assert_array_equal(a, b, strict=True)
        np.testing.assert_array_equal(ia["plant_vector"], ib["plant_vector"], strict=True)
        # and the first stored observation is that reset's
        np.testing.assert_array_equal(loaded[seed - SEED].observations[0], a, strict=True)
    for _ in range(20):
        sa = recovered.step(np.full(4, 0.1, np.float32))
        sb = original.step(np.full(4, 0.1, np.float32))
        np.testing.assert_array_equal(sa[0], sb[0], strict=True)
        assert sa[1] == sb[1]
    recovered.close()
    original.close()


def test_dagger_stores_expert_labels_and_applies_the_policy(root, capsys):
    ds = datasets.write("rotorgym/dagger-v0", expert="sdre", scenario="random", episodes=1, seed=5,
                        dagger_policy=wobble, progress=True, data_path=root)
    assert "1/1" in capsys.readouterr().err  # the progress counter (or tqdm's bar)
    direct = fly("rotorgym/Track-v0", {"scenario": "random"}, "sdre", 5, 1, dagger=wobble)
    keys = {"state", "t", "reference", "thrust", "quaternion", "reward_terms", "applied_action"}
    assert_episodes_equal(ds, direct, keys)
    ep = ds[0]
    applied = ep.infos["applied_action"]
    assert np.all(np.isnan(applied[0]))
    expected = np.array([wobble(o) for o in ep.observations[:-1]])
    np.testing.assert_array_equal(applied[1:], expected, strict=True)
    assert not np.allclose(applied[1:], ep.actions)
    meta = ds.storage.metadata
    assert meta["algorithm_name"].startswith("DAgger labels from the rotorgym sdre expert")
    assert meta["rotorgym"]["dagger"] is True and meta["rotorgym"]["dagger_policy"].endswith("wobble")
    assert meta["num_episodes_average_score"] == 5  # the expert's own episodes behind ref_max_score
    assert meta["ref_max_score"] > meta["ref_min_score"]


def test_refuses_bad_arguments_before_writing(root, written):
    with pytest.raises(ValueError, match="not a Minari id"):
        datasets.write("no-version", expert="sdre", episodes=1, progress=False, data_path=root)
    with pytest.raises(ValueError, match="already exists"):
        datasets.write("rotorgym/track-random-sdre-v0", expert="sdre", episodes=1, progress=False, data_path=root)
    with pytest.raises(ValueError, match="render"):
        datasets.write("rotorgym/x-v0", expert="sdre", episodes=1, env_kwargs={"render_mode": "rgb_array"},
                       progress=False, data_path=root)
    with pytest.raises(TypeError, match="env_kwargs"):
        datasets.write("rotorgym/x-v0", expert="sdre", episodes=1, env_kwargs={"wind": object()},
                       progress=False, data_path=root)
    with pytest.raises(ValueError, match="unknown expert"):
        datasets.write("rotorgym/x-v0", expert="pid", episodes=1, progress=False, data_path=root)
    assert not (root / "rotorgym" / "x-v0").exists() and not (root / "no-version").exists()


def test_import_does_not_import_minari():
    code = "import sys, rotorgym; rotorgym.datasets.write; assert 'minari' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_cli_writes_a_loadable_dataset(tmp_path):
    env = {**os.environ, "MINARI_DATASETS_PATH": str(tmp_path / "default-root")}
    kwargs = {"airframe": "cf2x", "action_mode": "attitude"}
    # --out a directory: written under it
    run = subprocess.run(
        [sys.executable, "-m", "rotorgym", "dataset", "--expert", "sdre", "--scenario", "hover", "--episodes", "2",
         "--seed", "7", "--out", str(tmp_path / "out"), "--env", "airframe=cf2x", "--env", "action_mode=attitude",
         "--format", "parquet",
         "--num-envs", "2", "--no-progress"],
        capture_output=True, text=True, env=env, check=True,
    )
    lines = run.stdout.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rotorgym/hover-sdre-v0: 2 episodes")
    assert str(tmp_path / "out" / "rotorgym" / "hover-sdre-v0") in lines[0]
    ds = datasets.load("rotorgym/hover-sdre-v0", data_path=tmp_path / "out")
    assert ds.storage.metadata["data_format"] == "parquet"
    assert [m["seed"] for m in ds.storage.get_episode_metadata([0, 1])] == [7, 8]
    keys = {"state", "t", "reference", "thrust", "quaternion", "reward_terms", "rotor_speed"}
    assert_episodes_equal(ds, fly("rotorgym/Hover-v0", kwargs, "sdre", 7, 2), keys)
    recovered = ds.recover_environment()
    assert recovered.spec.entry_point == "rotorgym.envs:HoverEnv"
    assert recovered.unwrapped.params == kwargs and recovered.unwrapped.action_mode == "attitude"
    np.testing.assert_array_equal(recovered.reset(seed=7)[0], ds[0].observations[0], strict=True)
    recovered.close()
    # --out a dataset id: written in Minari's default root
    run = subprocess.run(
        [sys.executable, "-m", "rotorgym", "dataset", "--expert", "sdre", "--scenario", "lines", "--episodes", "1",
         "--out", "rotorgym/lines-v1", "--no-progress"],
        capture_output=True, text=True, env=env, check=True,
    )
    assert "rotorgym/lines-v1: 1 episodes, 2000 steps" in run.stdout
    assert (tmp_path / "default-root" / "rotorgym" / "lines-v1" / "data" / "metadata.json").is_file()
    # errors are reported on stderr with exit status 2
    run = subprocess.run([sys.executable, "-m", "rotorgym", "dataset", "--out", "rotorgym/lines-v1", "--episodes", "1"],
                         capture_output=True, text=True, env=env)
    assert run.returncode == 2 and "already exists" in run.stderr


def wobble_batch(obs: np.ndarray) -> np.ndarray:
    """:func:`wobble` for the (N, 34) observations of a vector env."""
    return np.stack([wobble(o) for o in obs])


def test_batched_writing_equals_single_env_writing(root):
    """Five episodes flown three at a time by the batched expert (so two envs restart on
    seeds 3 + 3 and 3 + 4 mid-run) hold the floats of the episodes flown one by one."""
    ds = datasets.write("rotorgym/batched-v0", expert="sdre", scenario="random", episodes=5, seed=SEED,
                        env_kwargs=ENV_KWARGS, progress=False, data_path=root, num_envs=3)
    direct = fly("rotorgym/Track-v0", {"scenario": "random", **ENV_KWARGS}, "sdre", SEED, 5)
    assert_episodes_equal(ds, direct, INFO_KEYS)
    seeds = [m["seed"] for m in ds.storage.get_episode_metadata(range(5))]
    assert seeds == [SEED + k for k in range(5)]


def test_batched_dagger_labels_the_states_the_policy_visits(root):
    ds = datasets.write("rotorgym/batched-dagger-v0", expert="sdre", scenario="random", episodes=3, seed=5,
                        dagger_policy=wobble_batch, progress=False, data_path=root, num_envs=2)
    direct = fly("rotorgym/Track-v0", {"scenario": "random"}, "sdre", 5, 3, dagger=wobble)
    keys = {"state", "t", "reference", "thrust", "quaternion", "reward_terms", "applied_action"}
    assert_episodes_equal(ds, direct, keys)
    with pytest.raises(ValueError, match="num_envs"):
        datasets.write("rotorgym/never-v0", expert="sdre", episodes=1, progress=False, data_path=root, num_envs=0)


def test_cli_airframe_and_action_mode_build_the_expert_for_that_plant(tmp_path):
    """``--airframe cf2x --action-mode ctbr``: the dataset records them (environment spec and
    the 'rotorgym' metadata) and holds the lag-modelling NMPC's episodes on that plant, as
    the expert flown directly there gives them."""
    kwargs = {"airframe": "cf2x", "action_mode": "ctbr"}
    subprocess.run(
        [sys.executable, "-m", "rotorgym", "dataset", "--expert", "nmpc", "--scenario", "hover", "--episodes", "1",
         "--seed", "5", "--out", str(tmp_path), "--airframe", "cf2x", "--action-mode", "ctbr",
         "--env", "sensor_noise=0.0", "--no-progress"],
        capture_output=True, text=True, check=True,
    )
    ds = datasets.load("rotorgym/hover-nmpc-v0", data_path=tmp_path)
    meta = ds.storage.metadata["rotorgym"]
    assert meta["airframe"] == "cf2x" and meta["action_mode"] == "ctbr"
    assert meta["env_kwargs"] == {**kwargs, "sensor_noise": 0.0}
    assert ds.recover_environment().unwrapped.action_mode == "ctbr"
    keys = {"state", "t", "reference", "thrust", "quaternion", "reward_terms", "rotor_speed"}
    direct = fly("rotorgym/Hover-v0", kwargs, "nmpc", 5, 1)
    assert_episodes_equal(ds, direct, keys)
    # The default plant is recorded too.
    ds = datasets.write("rotorgym/defaults-v0", expert="sdre", scenario="hover", episodes=1, progress=False,
                        data_path=tmp_path, score_episodes=1)
    assert (ds.storage.metadata["rotorgym"]["airframe"], ds.storage.metadata["rotorgym"]["action_mode"]) == (
        "thesis", "motor")
    # One keyword given two values is refused.
    run = subprocess.run(
        [sys.executable, "-m", "rotorgym", "dataset", "--episodes", "1", "--out", str(tmp_path / "x"),
         "--airframe", "cf2x", "--env-kwargs", '{"airframe": "thesis"}'],
        capture_output=True, text=True,
    )
    assert run.returncode == 2 and "airframe is 'thesis' by --env-kwargs and 'cf2x' by --airframe" in run.stderr
    assert "--env-kwargs is deprecated" in run.stderr
    run = subprocess.run(
        [sys.executable, "-m", "rotorgym", "dataset", "--episodes", "1", "--out", str(tmp_path / "x"),
         "--env", "airframe=cf2x", "--env", "airframe=thesis"],
        capture_output=True, text=True,
    )
    assert run.returncode == 2 and "airframe is 'cf2x' by --env and 'thesis' by --env" in run.stderr
