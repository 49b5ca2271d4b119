"""rerun logging: files written by rollouts and by render_mode="rerun" pass `rerun rrd verify`
and hold the documented entities, one row per step on both timelines."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path

import gymnasium as gym
import numpy as np
import pyarrow as pa
import pytest

import rotorgym
from rotorgym import _native

# No analytics and no network: the rerun CLI skips analytics when CI is set.
_RERUN_ENV = {**os.environ, "CI": "1", "RERUN_ANALYTICS": "false"}
os.environ.setdefault("RERUN_ANALYTICS", "false")

rr_experimental = pytest.importorskip("rerun.experimental")
pytestmark = pytest.mark.skipif(not _native.RERUN, reason="built without the rerun feature")

STATIC = {"world", "world/reference/path", "world/quad/frame", "world/quad/rotors", "info"}
PER_STEP = [
    "world/quad",
    "world/quad/thrust",
    "world/reference/point",
    *(f"plots/position/{a}" for a in "xyz"),
    *(f"plots/reference/{a}" for a in "xyz"),
    *(f"plots/euler/{a}" for a in ("phi", "theta", "psi")),
    *(f"plots/thrust/f{i}" for i in range(1, 5)),
    "plots/reward",
]


def _rerun_cli() -> list[str]:
    exe = Path(sys.executable).with_name("rerun")
    if exe.exists():
        return [str(exe)]
    found = shutil.which("rerun")
    return [found] if found else [sys.executable, "-m", "rerun"]


def verify(path: Path) -> None:
    out = subprocess.run(
        [*_rerun_cli(), "rrd", "verify", str(path)],
        env=_RERUN_ENV,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stdout + out.stderr


def read(path: Path) -> list[dict]:
    """Per recording: temporal row counts per entity, static entities, timelines seen and
    the recording's `step` values on `world/quad`."""
    reader = rr_experimental.RrdReader(path)
    result = []
    for entry in reader.recordings():
        rows: Counter[str] = Counter()
        static: set[str] = set()
        timelines: dict[str, set[str]] = {}
        steps: list[int] = []
        for chunk in reader.stream(store=entry):
            entity = chunk.entity_path.lstrip("/")
            if chunk.is_static:
                static.add(entity)
                continue
            rows[entity] += chunk.num_rows
            timelines.setdefault(entity, set()).update(chunk.timeline_names)
            if entity == "world/quad":
                steps.extend(chunk.to_record_batch().column("step").to_pylist())
        result.append({"rows": rows, "static": static, "timelines": timelines, "steps": sorted(steps)})
    return result


def check_episode(rec: dict, n_steps: int, solve_time: bool) -> None:
    assert STATIC <= rec["static"], STATIC - rec["static"]
    for entity in PER_STEP:
        assert rec["rows"][entity] == n_steps, (entity, rec["rows"][entity], n_steps)
        assert {"step", "sim_time"} <= rec["timelines"][entity], (entity, rec["timelines"][entity])
    assert rec["steps"] == list(range(n_steps))
    assert rec["rows"]["plots/solve_time_ms"] == (n_steps if solve_time else 0)
    # The trail: every 10th step and the last one.
    assert rec["rows"]["world/trail"] == len(range(0, n_steps, 10)) + ((n_steps - 1) % 10 != 0)


def test_rollout_writes_a_valid_recording(tmp_path):
    path = tmp_path / "run.rrd"
    ro = rotorgym.rollout("smooth", "mpc", seed=3, rrd=path)
    n = len(ro.t)
    assert n == 1000 and not ro.terminated
    verify(path)
    (rec,) = read(path)
    check_episode(rec, n, solve_time=True)


def test_recording_does_not_change_the_rollout(tmp_path):
    a = rotorgym.rollout("helix", "sdre", seed=1, rrd=tmp_path / "a.rrd")
    b = rotorgym.rollout("helix", "sdre", seed=1)
    np.testing.assert_array_equal(a.state, b.state)
    np.testing.assert_array_equal(a.thrust, b.thrust)


def test_bad_rrd_path_raises_oserror(tmp_path):
    with pytest.raises(OSError, match="cannot write"):
        rotorgym.rollout("smooth", "mpc", rrd=tmp_path / "missing" / "dir" / "run.rrd")


def test_env_render_mode_rerun(tmp_path, hover_action):
    path = tmp_path / "env.rrd"
    env = gym.make("rotorgym/Track-v0", scenario="lines", render_mode="rerun", rrd_path=path)
    counts = []
    for seed in (0, 1):
        env.reset(seed=seed)
        n = 0
        for _ in range(137 + 50 * seed):
            _, _, terminated, truncated, _ = env.step(hover_action)
            n += 1
            if terminated or truncated:
                break
        counts.append(n)
    assert env.render() is None
    env.close()
    verify(path)
    recs = read(path)
    assert len(recs) == 2
    # Recordings come back in any order; match them by length.
    for rec, n in zip(sorted(recs, key=lambda r: r["rows"]["world/quad"]), sorted(counts)):
        check_episode(rec, n, solve_time=False)


def test_env_render_mode_defaults_to_a_file_and_paths_need_the_mode(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    env = gym.make("rotorgym/Hover-v0", render_mode="rerun")
    env.reset(seed=0)
    env.step(np.zeros(4, np.float32))
    env.close()
    verify(tmp_path / "rotorgym.rrd")
    with pytest.raises(ValueError, match="render_mode"):
        gym.make("rotorgym/Hover-v0", rrd_path=tmp_path / "x.rrd")


def test_env_recording_does_not_change_results(tmp_path, hover_action):
    plain = gym.make("rotorgym/Hover-v0")
    logged = gym.make("rotorgym/Hover-v0", render_mode="rerun", rrd_path=tmp_path / "h.rrd")
    o1, _ = plain.reset(seed=5)
    o2, _ = logged.reset(seed=5)
    np.testing.assert_array_equal(o1, o2)
    for _ in range(20):
        r1 = plain.step(hover_action)
        r2 = logged.step(hover_action)
        np.testing.assert_array_equal(r1[0], r2[0])
        assert r1[1] == r2[1]
    logged.close()
    verify(tmp_path / "h.rrd")
    (rec,) = read(tmp_path / "h.rrd")
    check_episode(rec, 20, solve_time=False)


def test_cli_fly_writes_rrd(tmp_path):
    path = tmp_path / "fly.rrd"
    out = subprocess.run(
        [sys.executable, "-m", "rotorgym", "fly", "--controller", "sdre", "--scenario", "smooth", "--rrd", str(path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    verify(path)
    (rec,) = read(path)
    check_episode(rec, 1000, solve_time=True)


def test_vector_env_records_chosen_envs(tmp_path, hover_action):
    path = tmp_path / "vec.rrd"
    envs = gym.make_vec(
        "rotorgym/Hover-v0",
        num_envs=4,
        vectorization_mode="vector_entry_point",
        render_mode="rerun",
        record_envs=[1, 3],
        rrd_path=path,
    )
    envs.reset(seed=7)
    actions = np.tile(hover_action, (4, 1))
    for _ in range(30):
        envs.step(actions)
    envs.close()
    verify(path)
    recs = read(path)
    assert len(recs) == 2
    for rec in recs:
        check_episode(rec, 30, solve_time=False)


@pytest.mark.parametrize("vector", [False, True])
def test_recording_without_the_manifest_holds_the_same_episodes(tmp_path, hover_action, vector):
    sizes = {}
    for manifest in (True, False):
        path = tmp_path / f"m{int(manifest)}.rrd"
        kwargs = dict(render_mode="rerun", rrd_path=path, rrd_manifest=manifest)
        if vector:
            env = gym.make_vec("rotorgym/Hover-v0", num_envs=2, vectorization_mode="vector_entry_point",
                               record_envs=[1], **kwargs)
            actions = np.tile(hover_action, (2, 1))
        else:
            env = gym.make("rotorgym/Hover-v0", **kwargs)
            actions = hover_action
        for seed in (3, 4):
            env.reset(seed=seed)
            for _ in range(25):
                env.step(actions)
        env.close()
        sizes[manifest] = path.stat().st_size
        if not manifest:
            # Without its footer the file is rerun's legacy layout: `rrd verify` refuses it
            # until `rrd optimize` writes the index.
            raw = subprocess.run([*_rerun_cli(), "rrd", "verify", str(path)], env=_RERUN_ENV,
                                 capture_output=True, text=True, timeout=120)
            assert raw.returncode != 0 and "footer" in raw.stderr + raw.stdout
            optimized = tmp_path / "optimized.rrd"
            subprocess.run([*_rerun_cli(), "rrd", "optimize", str(path), "-o", str(optimized)],
                           env=_RERUN_ENV, capture_output=True, timeout=120, check=True)
            path = optimized
        verify(path)
        recs = read(path)
        assert len(recs) == 2
        for rec in recs:
            check_episode(rec, 25, solve_time=False)
    # The manifest (rerun's chunk index, the file's footer) is what the option leaves out.
    assert sizes[False] < 0.8 * sizes[True]


def test_vector_env_recording_checks_indices(tmp_path):
    with pytest.raises(ValueError, match="environment 5"):
        gym.make_vec(
            "rotorgym/Hover-v0",
            num_envs=2,
            vectorization_mode="vector_entry_point",
            render_mode="rerun",
            record_envs=[5],
            rrd_path=tmp_path / "v.rrd",
        )


def test_vector_env_records_autoreset_episodes(tmp_path, hover_action):
    path = tmp_path / "auto.rrd"
    envs = gym.make_vec(
        "rotorgym/Hover-v0",
        num_envs=3,
        vectorization_mode="vector_entry_point",
        render_mode="rerun",
        record_envs=[0, 2],
        rrd_path=path,
    )
    envs.reset(seed=11)
    actions = np.tile(hover_action, (3, 1))
    done = np.zeros(3, dtype=bool)
    steps = {0: 0, 2: 0}
    episodes = {0: 1, 2: 1}
    for _ in range(620):  # past the 500-step truncation
        _, _, terminated, truncated, _ = envs.step(actions)
        for i in steps:
            if done[i]:
                episodes[i] += 1  # this step autoreset it: a new recording, no frame
            else:
                steps[i] += 1
        done = terminated | truncated
    envs.close()
    assert all(n >= 2 for n in episodes.values()), episodes
    verify(path)
    recs = read(path)
    assert len(recs) == sum(episodes.values())
    assert sum(r["rows"]["world/quad"] for r in recs) == sum(steps.values())
    for rec in recs:
        n = rec["rows"]["world/quad"]
        assert rec["steps"] == list(range(n))
        assert rec["rows"]["plots/reward"] == n


def test_pickled_recording_env_does_not_record(tmp_path):
    import pickle

    env = rotorgym.envs.HoverEnv(render_mode="rerun", rrd_path=tmp_path / "p.rrd")
    copy = pickle.loads(pickle.dumps(env))
    assert copy.render_mode is None and not copy._native.recording
    assert env._native.recording
    env.close()
    copy.close()


def _blueprint_strings(path: Path) -> tuple[int, str]:
    """(number of blueprint stores, every value they hold, as one string)."""
    reader = rr_experimental.RrdReader(path)
    blueprints = reader.blueprints()
    text = []
    for entry in blueprints:
        for chunk in reader.stream(store=entry):
            text.append(chunk.entity_path)
            batch = chunk.to_record_batch()
            for field, column in zip(batch.schema, batch.columns):
                if not pa.types.is_temporal(field.type):
                    text.append(str(column.to_pylist()))
    return len(blueprints), "\n".join(text)


def test_recordings_carry_the_default_layout_once_per_file(tmp_path, hover_action):
    path = tmp_path / "layout.rrd"
    envs = gym.make_vec("rotorgym/Hover-v0", num_envs=3, vectorization_mode="vector_entry_point",
                        render_mode="rerun", record_envs=[0, 2], rrd_path=path)
    for seed in (1, 2):
        envs.reset(seed=seed)
        for _ in range(10):
            envs.step(np.tile(hover_action, (3, 1)))
    envs.close()
    verify(path)
    assert len(read(path)) == 4
    count, text = _blueprint_strings(path)
    assert count == 1
    assert "viewport" in text
    # The 3-D view and one plot per axis with flown and reference overlaid, then attitude,
    # thrusts, reward and solve time.
    for name in ["flight (NED, m)", "x (m): flown, reference", "y (m): flown, reference",
                 "z (m, down): flown, reference", "attitude (rad)", "rotor thrust (N)", "reward",
                 "solve time (ms)"]:
        assert name in text, name
    for query in ["/plots/position/x", "/plots/reference/x", "/plots/reference/z", "/plots/euler/**",
                  "/plots/thrust/**", "/plots/solve_time_ms", "/world/**"]:
        assert query in text, query


def test_rollout_recording_carries_the_layout(tmp_path):
    path = tmp_path / "rollout.rrd"
    rotorgym.rollout("lines", "sdre", rrd=path)
    count, text = _blueprint_strings(path)
    assert count == 1 and "flight (NED, m)" in text
