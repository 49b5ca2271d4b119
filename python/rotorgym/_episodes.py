"""Flying a dataset's episodes: one env at a time, or the native vector env with a batched
expert, and the per-step lists they fill turned into Minari's episode-buffer fields.

Private to :mod:`rotorgym.datasets`, which writes what these functions collect."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterable, Iterator
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt

from . import _native

__all__: list[str] = []

REWARD_TERMS = tuple(_native.REWARD_TERMS)
# One episode's per-step lists while it is flown: observations, labels, rewards,
# terminations, truncations, info rows, applied actions.
OpenEpisode = tuple[
    list[npt.NDArray[np.float32]],
    list[npt.NDArray[np.float32]],
    list[float],
    list[bool],
    list[bool],
    list[dict[str, Any]],
    list[npt.NDArray[np.float32]],
]


class Progress:
    """A tqdm bar when tqdm is installed, else a counter on stderr; silent when disabled."""

    def __init__(self, total: int, desc: str, enabled: bool) -> None:
        self.total, self.desc, self.n = total, desc, 0
        self._bar = None
        self._enabled = enabled
        self._last = 0.0
        if enabled:
            try:
                from tqdm import tqdm
            except ImportError:
                tqdm = None
            if tqdm is not None:
                self._bar = tqdm(total=total, desc=desc, unit="episode", file=sys.stderr)

    def update(self, mean_return: float) -> None:
        self.n += 1
        if not self._enabled:
            return
        if self._bar is not None:
            self._bar.set_postfix(mean_return=f"{mean_return:.1f}", refresh=False)
            self._bar.update(1)
            return
        now = time.monotonic()
        if self.n == self.total or now - self._last >= 0.5:
            self._last = now
            end = "\n" if self.n == self.total else ""
            print(
                f"\r{self.desc}: {self.n}/{self.total} episodes, mean return {mean_return:.1f}",
                end=end,
                file=sys.stderr,
                flush=True,
            )

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
        elif self._enabled and 0 < self.n < self.total:
            print(file=sys.stderr, flush=True)


def episode_fields(
    observations: list[npt.NDArray[np.float32]],
    actions: list[npt.NDArray[np.float32]],
    rewards: list[float],
    terminations: list[bool],
    truncations: list[bool],
    rows: list[dict[str, Any]],
    applied: list[npt.NDArray[np.float32]],
    plant: npt.NDArray[np.float32],
    record_plant: bool,
    dagger: bool,
) -> dict[str, Any]:
    """An episode's Minari buffer fields from its per-step lists (``rows`` are the infos)."""
    infos: dict[str, Any] = {
        "state": np.stack([r["state"] for r in rows]),
        # Scalars go in as lists: Minari 0.5.3's arrow storage cannot read back 1-D arrays.
        "t": [float(r["t"]) for r in rows],
        "reference": np.stack([r["reference"] for r in rows]),
        "thrust": np.stack([r["thrust"] for r in rows]),
        "quaternion": np.stack([r["quaternion"] for r in rows]),
        "reward_terms": np.array([[r["reward_terms"][k] for k in REWARD_TERMS] for r in rows], dtype=np.float64),
    }
    for key in ("rotor_speed", "measurement"):
        if key in rows[0]:
            infos[key] = np.stack([r[key] for r in rows])
    if record_plant:
        infos["plant_vector"] = np.tile(plant, (len(rows), 1))
    if dagger:
        infos["applied_action"] = np.stack(applied)
    return {
        "observations": np.stack(observations),
        "actions": np.stack(actions),
        "rewards": rewards,
        "terminations": terminations,
        "truncations": truncations,
        "infos": infos,
    }


def fly_episode(
    env: gym.Env,
    expert: Any,
    seed: int,
    dagger_policy: Callable[[np.ndarray], Any] | None,
    record_plant: bool,
) -> tuple[dict[str, Any], float, str | None, int]:
    """One episode: (EpisodeBuffer fields, return, termination cause, fallbacks)."""
    obs, info = env.reset(seed=seed)
    expert.reset()
    observe = getattr(expert, "observe", None) if dagger_policy is not None else None
    observations: list[npt.NDArray[np.float32]] = [obs]
    actions: list[npt.NDArray[np.float32]] = []
    rewards: list[float] = []
    terminations: list[bool] = []
    truncations: list[bool] = []
    rows: list[dict[str, Any]] = [info]
    applied: list[np.ndarray] = [np.full(4, np.nan, dtype=np.float32)]
    plant = info["plant_vector"]
    cause = None
    while True:
        label = np.array(expert(obs, info), dtype=np.float32)
        if dagger_policy is None:
            act = label
        else:
            act = np.array(dagger_policy(obs), dtype=np.float32)
            applied.append(act)
        obs, reward, terminated, truncated, info = env.step(act)
        if observe is not None:
            observe(info["thrust"])
        observations.append(obs)
        actions.append(label)
        rewards.append(float(reward))
        terminations.append(bool(terminated))
        truncations.append(bool(truncated))
        rows.append(info)
        if terminated or truncated:
            cause = info.get("termination")
            break
    fields = episode_fields(
        observations,
        actions,
        rewards,
        terminations,
        truncations,
        rows,
        applied,
        plant,
        record_plant,
        dagger_policy is not None,
    )
    fallbacks = int(getattr(expert, "diagnostics", {}).get("fallback_count", 0))
    return fields, float(np.sum(rewards)), cause, fallbacks


def info_rows(info: dict[str, Any], envs: Iterable[int]) -> dict[int, dict[str, Any]]:
    """Env i's row of a vector env's info (or of a native reset's rows), laid out as a
    single env's info."""
    rows = {}
    terms = info.get("reward_terms")
    for k, i in enumerate(envs):
        row = {key: info[key][k] for key in ("state", "t", "reference", "thrust", "quaternion", "plant_vector")}
        row["reward_terms"] = (
            dict.fromkeys(REWARD_TERMS, 0.0) if terms is None else {n: float(terms[n][k]) for n in REWARD_TERMS}
        )
        for key in ("rotor_speed", "measurement"):
            if key in info:
                row[key] = info[key][k]
        rows[i] = row
    return rows


def _record_step(
    open_: dict[int, OpenEpisode],
    obs: Any,
    labels: Any,
    acts: Any,
    reward: Any,
    terminated: Any,
    truncated: Any,
    rows: dict[int, dict[str, Any]],
) -> list[int]:
    """Appends a vector step's row of every env to that env's open episode; returns the envs
    whose episode ended with the step, in the order of ``open_``."""
    ended = []
    for i, buf in open_.items():
        o, a, r, te, tr, rw, ap = buf
        o.append(obs[i])
        a.append(np.array(labels[i], dtype=np.float32))
        r.append(float(reward[i]))
        te.append(bool(terminated[i]))
        tr.append(bool(truncated[i]))
        rw.append(rows[i])
        ap.append(np.array(acts[i], dtype=np.float32))
        if terminated[i] or truncated[i]:
            ended.append(i)
    return ended


def _restart_envs(
    native: Any,
    restart: list[int],
    seeds: list[int],
    obs: Any,
    info: dict[str, Any],
    nan_action: npt.NDArray[np.float32],
) -> dict[int, OpenEpisode]:
    """Resets the native vector env's envs ``restart`` with ``seeds``, writes their fresh rows into
    ``obs`` and ``info``, and returns their new open episodes, in the order of ``restart``."""
    reset = native.reset_envs(restart, seeds)
    fields_of_reset = {
        "obs": reset.observation,
        "state": reset.state,
        "t": reset.t,
        "reference": reset.reference,
        "thrust": reset.thrust,
        "quaternion": reset.quaternion,
        "rotor_speed": reset.rotor_speed,
        "plant_vector": reset.plant,
        "measurement": reset.measurement,
    }
    fresh = {k: v for k, v in fields_of_reset.items() if v is not None}
    # The vector env's arrays get the restarted envs' rows, as its autoreset would.
    for key, value in fresh.items():
        target = obs if key == "obs" else info.get(key)
        if target is not None:
            target[restart] = value
    new_rows = info_rows({k: v for k, v in fresh.items() if k in info}, restart)
    return {i: ([fresh["obs"][k]], [], [], [], [], [new_rows[i]], [nan_action]) for k, i in enumerate(restart)}


def fly_batched_episodes(
    venv: Any,
    expert: Any,
    seed: int,
    episodes: int,
    dagger_policy: Callable[[np.ndarray], Any] | None,
    record_plant: bool,
) -> Iterator[tuple[int, dict[str, Any], float, str | None, int]]:
    """Episodes ``0 .. episodes - 1`` flown ``venv.num_envs`` at a time in the native vector
    env with the batched ``expert``; episode k resets with ``seed + k`` whichever env flies
    it, so each equals the single env's episode of that seed. Yields (k, fields, return,
    termination cause, fallbacks) in episode order."""
    n = venv.num_envs
    native = venv._native
    obs, info = venv.reset(seed=[seed + i for i in range(n)])
    episode_of = list(range(n))
    next_episode = n
    nan_action = np.full(4, np.nan, dtype=np.float32)
    rows = info_rows(info, range(n))
    open_: dict[int, OpenEpisode] = {i: ([obs[i]], [], [], [], [], [rows[i]], [nan_action]) for i in range(n)}
    finished: dict[int, tuple[dict[str, Any], float, str | None, int]] = {}
    next_out = 0
    while open_:
        labels = expert(obs, info)
        acts = labels if dagger_policy is None else np.asarray(dagger_policy(obs), dtype=np.float32).reshape(n, 4)
        obs, reward, terminated, truncated, info = venv.step(acts)
        rows = info_rows(info, range(n))
        ended = _record_step(open_, obs, labels, acts, reward, terminated, truncated, rows)
        fallback_counts = expert.diagnostics["fallback_count"]
        for i in ended:
            o, a, r, te, tr, rw, ap = open_.pop(i)
            fields = episode_fields(
                o, a, r, te, tr, rw, ap, rw[0]["plant_vector"], record_plant, dagger_policy is not None
            )
            cause = "terminated" if te[-1] else None
            finished[episode_of[i]] = (fields, float(np.sum(r)), cause, int(fallback_counts[i]))
        restart = ended[: max(0, episodes - next_episode)]
        if restart:
            seeds = [seed + next_episode + k for k in range(len(restart))]
            restarted = _restart_envs(native, restart, seeds, obs, info, nan_action)
            for k, i in enumerate(restart):
                episode_of[i] = next_episode + k
                open_[i] = restarted[i]
            next_episode += len(restart)
        while next_out in finished:
            fields, ret, cause, fallbacks = finished.pop(next_out)
            yield next_out, fields, ret, cause, fallbacks
            next_out += 1


def mean_return(
    env: gym.Env[Any, Any],
    episodes: int,
    seed: int,
    act: Callable[[np.ndarray, dict[str, Any]], Any],
    reset: Callable[[], Any] | None = None,
) -> float:
    total = 0.0
    for k in range(episodes):
        obs, info = env.reset(seed=seed + k)
        if reset is not None:
            reset()
        while True:
            obs, reward, terminated, truncated, info = env.step(act(obs, info))
            total += float(reward)
            if terminated or truncated:
                break
    return total / episodes
