"""Expert datasets in Minari's format, for offline RL and imitation learning.

    import rotorgym.datasets
    ds = rotorgym.datasets.write("rotorgym/track-random-nmpc-v0", expert="nmpc", episodes=200)
    # later, anywhere with minari installed:
    ds = minari.load_dataset("rotorgym/track-random-nmpc-v0")
    env = ds.recover_environment()          # the same rotorgym environment, same keywords

:func:`write` flies an expert (``rotorgym.experts.make(expert, env)``) through the Gymnasium
environment ``rotorgym/Track-v0`` (or ``rotorgym/Hover-v0`` for ``scenario="hover"``) and
writes a `Minari <https://minari.farama.org>`_ 0.5 dataset with
``minari.create_dataset_from_buffers``. Episode ``k`` resets with ``seed + k`` (stored as
the episode's ``seed`` in its Minari metadata), so every episode can be flown again bit for
bit.

What an episode holds (``T`` steps; Minari's layout):

* ``observations`` (T + 1, 34) float32: the environment's observations, the final one
  included;
* ``actions`` (T, 4) float32: the expert's action at each observation (in DAgger mode the
  expert's *label*, not the action that was applied);
* ``rewards`` (T,) float64, ``terminations`` and ``truncations`` (T,) bool;
* ``infos``, one row per observation (row 0 is the reset's info, row k + 1 the info of
  step k):

  ====================  ===========  ===================================================
  key                   shape        content
  ====================  ===========  ===================================================
  ``state``             (T + 1, 12)  float64 ``[x y z phi theta psi u v w p q r]``
  ``t``                 (T + 1,)     simulated time, s
  ``reference``         (T + 1, 3)   reference position, m (NED)
  ``thrust``            (T + 1, 4)   rotor thrusts applied during the step, N (0 at reset)
  ``quaternion``        (T + 1, 4)   attitude body FRD -> world NED, ``[w x y z]``
  ``reward_terms``      (T + 1, 7)   the reward's terms, in the order of the metadata's
                                     ``rotorgym.reward_terms`` (0 at reset)
  ``rotor_speed``       (T + 1, 4)   rad/s, where the airframe's thrust coefficient is known
  ``measurement``       (T + 1, 12)  the noisy state the expert saw, with sensor noise on
  ``plant_vector``      (T + 1, 17)  float32, the episode's plant (order of
                                     ``rotorgym.PLANT_PARAMETERS``), with ``randomize=``
  ``applied_action``    (T + 1, 4)   float32, DAgger mode only: row k + 1 is the action
                                     given to ``env.step`` at step k (before the env's
                                     clipping); row 0 is NaN
  ====================  ===========  ===================================================

Episode metadata (``ds.storage.get_episode_metadata([i])``): ``seed``, ``total_steps``,
``return``, ``termination`` (the cause, or ``None`` when truncated) and
``expert_fallbacks`` (expert solves that fell back to the safe action).

Dataset metadata: the environment spec (string entry point, JSON keywords; also as
``eval_env_spec``), ``algorithm_name`` (e.g. ``"rotorgym nmpc expert (horizon=30)"``),
``requirements`` (``rotorgym==<version>``, which ``recover_environment`` checks), a
description, ``ref_min_score`` (mean return of uniform random actions over
``score_episodes`` episodes on seeds ``seed + k``) and ``ref_max_score`` (the expert's mean
return over the recorded episodes; in DAgger mode over ``score_episodes`` expert episodes on
seeds ``seed + k``), so ``minari.get_normalized_score`` works; and a ``rotorgym`` entry
with the package version, task, scenario, environment keywords, the airframe and action
mode flown (the expert is built for that plant: its lag and delay, its action mode), expert
and its options,
seeds, the DAgger flag and policy name, and the info layout.

Minari is an optional dependency: ``pip install 'rotorgym[datasets]'`` (``minari[arrow]``).
``import rotorgym`` never imports it; this module imports it when a function runs.
"""

from __future__ import annotations

import contextlib
import importlib.metadata
import math
import os
import shutil
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import gymnasium as gym
import numpy as np

from . import _native
from . import experts as _experts
from ._episodes import REWARD_TERMS, Progress, fly_batched_episodes, fly_episode, mean_return
from .envs import QuadrotorEnv

if TYPE_CHECKING:  # pragma: no cover
    import minari

__all__ = ["DATA_FORMATS", "SCENARIOS", "default_dataset_id", "is_dataset_id", "load", "rotorgym_version", "write"]

#: Scenarios :func:`write` accepts: the Track scenarios and ``"hover"`` (``rotorgym/Hover-v0``).
SCENARIOS: tuple[str, ...] = tuple(_native.TASKS)
#: Minari storage formats :func:`write` accepts (both need ``pyarrow``, ``minari[arrow]``).
DATA_FORMATS: tuple[str, ...] = ("arrow", "parquet")
#: Keywords that only concern rendering; a dataset's environment never records.
_RENDER_KEYS = frozenset({"render_mode", "rrd_path", "rerun_address", "rrd_manifest"})
_INFO_DOC = {
    "state": "float64 [x y z phi theta psi u v w p q r] "
    "(world NED position, ZYX Euler angles, body velocity and rates)",
    "t": "simulated time, s",
    "reference": "reference position now, m (NED)",
    "thrust": "rotor thrusts applied during the step that led to this row, N (0 at reset)",
    "quaternion": "attitude body FRD -> world NED, [w x y z]",
    "reward_terms": "reward terms of the step, in the order of rotorgym.reward_terms (0 at reset)",
    "rotor_speed": "rotor speeds, rad/s (airframes with a known thrust coefficient)",
    "measurement": "noisy state seen by the expert (sensor noise on)",
    "plant_vector": "float32 episode plant, in the order of rotorgym.plant_parameters (randomize= on)",
    "applied_action": "DAgger: row k+1 is the action given to env.step at step k (before clipping); row 0 is NaN",
}


def _require_minari() -> Any:
    try:
        import minari
    except ImportError as e:  # pragma: no cover - exercised only without minari
        raise ImportError(
            "rotorgym.datasets needs Minari with its arrow extra: pip install 'rotorgym[datasets]' "
            "(or pip install 'minari[arrow]==0.5.3')"
        ) from e
    return minari


def is_dataset_id(text: object) -> bool:
    """Whether ``text`` is a Minari dataset id, ``(namespace/)name-vN`` with its version (which
    loading needs), as Minari's own parser reads it; needs Minari (``ImportError`` without)."""
    _require_minari()
    from minari.dataset.minari_dataset import parse_dataset_id

    if not isinstance(text, str):
        return False
    try:
        _, _, version = parse_dataset_id(text)
    except (ValueError, TypeError):  # malformed, or no version (int(None))
        return False
    return version is not None


def rotorgym_version() -> str | None:
    """The installed rotorgym distribution's version, or ``None`` when running from a source tree."""
    try:
        return importlib.metadata.version("rotorgym")
    except importlib.metadata.PackageNotFoundError:
        return None


def default_dataset_id(scenario: str = "random", expert: str = "nmpc", dagger: bool = False) -> str:
    """The id the command line uses when none is given: ``rotorgym/track-<scenario>-<expert>-v0``
    (``rotorgym/hover-<expert>-v0``; ``-dagger`` before the version in DAgger mode)."""
    task = "hover" if scenario == "hover" else f"track-{scenario}"
    return f"rotorgym/{task}-{expert}{'-dagger' if dagger else ''}-v0"


def _jsonable(value: Any, where: str) -> Any:
    """``value`` as plain JSON data (numpy arrays and scalars, tuples converted); raises
    ``TypeError`` naming ``where`` for anything else."""
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise TypeError(f"{where}: keys must be strings, got {k!r}")
            out[k] = _jsonable(v, f"{where}[{k!r}]")
        return out
    if isinstance(value, (list, tuple)):
        return [_jsonable(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist(), where)
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{where}: {value} is not a finite number")
        return value
    raise TypeError(f"{where}: {type(value).__name__} is not JSON-serializable")


@contextlib.contextmanager
def _datasets_root(data_path: str | os.PathLike[str] | None) -> Iterator[None]:
    """Points Minari's ``MINARI_DATASETS_PATH`` at ``data_path`` for the duration."""
    if data_path is None:
        yield
        return
    old = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = os.path.abspath(os.fspath(data_path))
    try:
        yield
    finally:
        if old is None:
            del os.environ["MINARI_DATASETS_PATH"]
        else:
            os.environ["MINARI_DATASETS_PATH"] = old


def load(dataset_id: str, data_path: str | os.PathLike[str] | None = None) -> minari.MinariDataset:
    """``minari.load_dataset(dataset_id)``, looked up under ``data_path`` (a
    ``MINARI_DATASETS_PATH``-style root) when given."""
    minari = _require_minari()
    with _datasets_root(data_path):
        return minari.load_dataset(dataset_id)


def _algorithm_name(expert_name: str, expert: Any, options: dict[str, Any], dagger: str | None) -> str:
    # The expert's own resolved settings where it exposes them, else the options passed.
    settings = None
    for attr in ("settings", "config", "options"):
        value = getattr(expert, attr, None)
        if isinstance(value, dict):
            settings = value
            break
    if settings is None:
        settings = options
    text = ", ".join(f"{k}={v}" for k, v in settings.items()) if settings else "default settings"
    name = f"rotorgym {expert_name} expert ({text})"
    if dagger is not None:
        name = f"DAgger labels from the {name} on states visited by {dagger}"
    return name


def _policy_name(policy: Callable[..., Any]) -> str:
    name = getattr(policy, "__qualname__", None) or getattr(policy, "__name__", None) or type(policy).__qualname__
    module = getattr(policy, "__module__", None)
    return f"{module}.{name}" if module else str(name)


def _check_integer(name: str, value: object, least: int) -> None:
    """Refuses (``ValueError``) a ``value`` that is not an integer (``bool`` is not one) of at
    least ``least``, 1 (positive) or 0 (non-negative)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
        kind = "positive" if least == 1 else "non-negative"
        raise ValueError(f"{name} must be a {kind} integer, got {value!r}")


def write(
    dataset_id: str,
    expert: str = "nmpc",
    scenario: str = "random",
    episodes: int = 200,
    seed: int = 0,
    env_kwargs: dict[str, Any] | None = None,
    expert_options: dict[str, Any] | None = None,
    dagger_policy: Callable[[np.ndarray], Any] | None = None,
    progress: bool = True,
    data_path: str | os.PathLike[str] | None = None,
    *,
    num_envs: int = 1,
    score_episodes: int = 5,
    data_format: str = "arrow",
    author: str | None = None,
    author_email: str | None = None,
    code_permalink: str | None = None,
    description: str | None = None,
) -> minari.MinariDataset:
    """Fly ``expert`` for ``episodes`` episodes and write them as the Minari dataset ``dataset_id``.

    Args:
        dataset_id: Minari id, ``(namespace/)name-vN`` (e.g. ``"rotorgym/track-random-nmpc-v0"``).
            An existing dataset of that id is refused (``ValueError``), before anything flies.
        expert: one of ``rotorgym.experts.NAMES`` (``mpc``, ``sdre``, ``nmpc``, ``blended``).
        scenario: a Track scenario (``smooth``, ``helix``, ``lines``, ``spiral``, ``random``)
            on ``rotorgym/Track-v0``, or ``"hover"`` for ``rotorgym/Hover-v0``.
        episodes: number of episodes; episode k resets with ``seed + k``.
        seed: first episode's seed (a non-negative integer).
        env_kwargs: environment keywords (``airframe``, ``action_mode``, ``randomize``, ...).
            They must be JSON data (numpy arrays are converted), since they are stored in the
            env spec for ``recover_environment()``; rendering keywords are refused.
        expert_options: keywords of ``rotorgym.experts.make`` (``horizon``, ``q_diag``,
            ``alpha``, ``known_plant``, ...); JSON data too, as they are recorded.
        dagger_policy: DAgger mode. A callable ``obs -> action`` whose action is applied to
            the environment, while the expert, still called at every visited state, gives
            the stored ``actions`` (its labels). The applied actions are in
            ``infos["applied_action"]``; the expert is told the applied thrust through
            ``expert.observe(info["thrust"])`` where it has that method.
        progress: show a progress bar (tqdm if installed, else a counter on stderr).
        num_envs: fly this many episodes at a time in the native vector env with the batched
            expert (labels computed in Rust on every core). Episode k still resets with
            ``seed + k``, so the dataset holds the same floats as with ``num_envs=1``; only the
            episodes' ``termination`` metadata is the plain ``"terminated"`` (the vector env
            does not report the cause). A ``dagger_policy`` then maps the (N, 34)
            observations to (N, 4) actions.
        data_path: write under this directory, as Minari's ``MINARI_DATASETS_PATH`` would
            (the dataset lands in ``data_path/<dataset_id>``; load it with :func:`load` or
            ``MINARI_DATASETS_PATH=data_path``). ``None`` uses Minari's default root.
        score_episodes: episodes of uniform random actions behind ``ref_min_score`` (and, in
            DAgger mode, of the expert behind ``ref_max_score``), on seeds ``seed + k``.
        data_format: Minari storage format, ``"arrow"`` (default) or ``"parquet"``.
        author, author_email, code_permalink, description: Minari metadata; the description
            defaults to one generated from the settings.

    Returns:
        The written ``minari.MinariDataset``. On an error or an interrupt the partial
        dataset is removed.
    """
    minari = _require_minari()
    from minari.data_collector import EpisodeBuffer
    from minari.storage.datasets_root_dir import get_dataset_path

    # -- validate everything before anything flies or touches the disk
    if not is_dataset_id(dataset_id):
        raise ValueError(
            f"dataset id {dataset_id!r} is not a Minari id: use (namespace/)name-vN, "
            f"e.g. {default_dataset_id(scenario, expert)!r}"
        )
    if expert not in _experts.NAMES:
        raise ValueError(f"unknown expert {expert!r}; choose one of {list(_experts.NAMES)}")
    if scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}; choose one of {list(SCENARIOS)}")
    _check_integer("episodes", episodes, 1)
    _check_integer("seed", seed, 0)
    _check_integer("score_episodes", score_episodes, 1)
    if data_format not in DATA_FORMATS:
        raise ValueError(f"data_format must be one of {list(DATA_FORMATS)}, got {data_format!r}")
    _check_integer("num_envs", num_envs, 1)
    if dagger_policy is not None and not callable(dagger_policy):
        raise TypeError("dagger_policy must be a callable obs -> action")
    episodes, seed, score_episodes = int(episodes), int(seed), int(score_episodes)
    kwargs = _jsonable(dict(env_kwargs or {}), "env_kwargs")
    options = _jsonable(dict(expert_options or {}), "expert_options")
    bad = sorted(_RENDER_KEYS & set(kwargs))
    if bad:
        raise ValueError(f"env_kwargs {bad}: a dataset's environment does not render or record")
    if "scenario" in kwargs:
        raise ValueError("give the scenario as scenario=, not in env_kwargs")
    if "task" in kwargs:
        raise ValueError("env_kwargs cannot set task; use scenario= ('hover' for Hover-v0)")
    if scenario == "hover":
        env_id = "rotorgym/Hover-v0"
    else:
        env_id = "rotorgym/Track-v0"
        kwargs = {"scenario": scenario, **kwargs}

    env = gym.make(env_id, **kwargs)
    random_env = gym.make(env_id, **kwargs)
    batch_envs = min(int(num_envs), episodes)
    venv = (
        gym.make_vec(env_id, batch_envs, vectorization_mode="vector_entry_point", **kwargs) if batch_envs > 1 else None
    )
    try:
        expert_obj = _experts.make(expert, env, **options)
        record_plant = bool(kwargs.get("randomize"))
        _, probe = random_env.reset(seed=seed)
        dagger = dagger_policy is not None
        info_keys = ["state", "t", "reference", "thrust", "quaternion", "reward_terms"]
        info_keys += [k for k in ("rotor_speed", "measurement") if k in probe]
        info_keys += ["plant_vector"] * record_plant + ["applied_action"] * dagger
        info_doc = {k: _INFO_DOC[k] for k in info_keys}
        dagger_name = None if dagger_policy is None else _policy_name(dagger_policy)
        algorithm = _algorithm_name(expert, expert_obj, options, dagger_name)
        version = rotorgym_version()
        task = "hover" if scenario == "hover" else f"scenario {scenario!r}"
        user_kwargs = {k: v for k, v in kwargs.items() if k != "scenario"}
        if description is None:
            description = (
                f"rotorgym {version or '(source tree)'}: {episodes} episodes of {env_id} ({task}) flown by the "
                f"{expert} expert (options {options or 'default'}), environment keywords "
                f"{user_kwargs or 'default'}; episode k resets with seed {seed} + k. "
                + (
                    f"DAgger: the states are visited by {dagger_name}, whose actions are in "
                    "infos['applied_action']; the stored actions are the expert's labels. "
                    if dagger
                    else "The stored actions are the expert's, as applied. "
                )
                + "infos: "
                + ", ".join(info_keys)
                + "; the layout is in the metadata's 'rotorgym' entry."
            )

        with _datasets_root(data_path):
            dataset_root = Path(get_dataset_path(dataset_id))
            if dataset_root.exists():
                raise ValueError(
                    f"a Minari dataset {dataset_id!r} already exists at {dataset_root}; "
                    "delete it (minari.delete_dataset) or choose another id or version"
                )
            # ref_min_score / ref_max_score are computed here and set once the episodes are
            # in, so Minari does not fly its own 100 evaluation episodes.
            with warnings.catch_warnings():
                # Advisory notes for metadata the caller chose not to give.
                for field in ("code_permalink", "author", "author_email"):
                    warnings.filterwarnings("ignore", message=rf"`{field}` is set to None", category=UserWarning)
                dataset = minari.create_dataset_from_buffers(
                    dataset_id,
                    [],
                    env=env,
                    eval_env=env.spec,
                    algorithm_name=algorithm,
                    author=author,
                    author_email=author_email,
                    code_permalink=code_permalink,
                    description=description,
                    data_format=data_format,
                    requirements=None if version is None else [f"rotorgym=={version}"],
                )
        storage = dataset.storage
        try:
            bar = Progress(episodes, f"{dataset_id}", progress)
            returns: list[float] = []
            total_steps = 0
            if venv is not None:
                batch_expert = _experts.make(expert, venv, **options)
                source = fly_batched_episodes(venv, batch_expert, seed, episodes, dagger_policy, record_plant)
            else:
                source = (
                    (k, *fly_episode(env, expert_obj, seed + k, dagger_policy, record_plant)) for k in range(episodes)
                )
            try:
                for k, fields, ret, cause, fallbacks in source:
                    buffer = EpisodeBuffer(id=k, seed=seed + k, **fields)
                    storage.update_episodes([buffer])
                    storage.update_episode_metadata(
                        [{"return": ret, "termination": cause, "expert_fallbacks": fallbacks}], [k]
                    )
                    returns.append(ret)
                    total_steps += len(fields["rewards"])
                    bar.update(float(np.mean(returns)))
            finally:
                bar.close()

            rng = np.random.default_rng(seed)
            ref_min = mean_return(
                random_env,
                score_episodes,
                seed,
                lambda obs, info: rng.uniform(-1.0, 1.0, 4).astype(np.float32),
            )
            if dagger_policy is None:
                ref_max = float(np.mean(returns))
                ref_max_episodes = episodes
            else:
                # The expert reads its reference from the env it was made for: a second one.
                scorer = _experts.make(expert, random_env, **options)
                ref_max = mean_return(random_env, score_episodes, seed, scorer, reset=scorer.reset)
                ref_max_episodes = score_episodes
            if not ref_max > ref_min:
                warnings.warn(
                    f"{dataset_id}: the expert's mean return {ref_max:.1f} does not exceed that of random "
                    f"actions {ref_min:.1f}, so normalized scores (minari.get_normalized_score) are not meaningful",
                    UserWarning,
                    stacklevel=2,
                )
            storage.update_metadata(
                {
                    "ref_min_score": ref_min,
                    "ref_max_score": ref_max,
                    "num_episodes_average_score": ref_max_episodes,
                    "rotorgym": {
                        "version": version,
                        "env_id": env_id,
                        "task": "hover" if scenario == "hover" else "track",
                        "scenario": scenario,
                        "env_kwargs": user_kwargs,
                        "airframe": str(kwargs.get("airframe", "thesis")),
                        "action_mode": cast(QuadrotorEnv, env.unwrapped).action_mode,
                        "expert": expert,
                        "expert_options": options,
                        "seed": seed,
                        "episode_seeds": f"episode k resets with seed {seed} + k",
                        "episodes": episodes,
                        "total_steps": total_steps,
                        "mean_return": float(np.mean(returns)),
                        "dagger": dagger,
                        "dagger_policy": dagger_name,
                        "actions": "expert labels (the applied actions are infos['applied_action'])"
                        if dagger
                        else "expert actions, as applied",
                        "ref_min_score": f"mean return of uniform random actions over {score_episodes} "
                        f"episodes (seeds {seed} + k, actions from numpy default_rng({seed}))",
                        "ref_max_score": f"mean return of the expert over {ref_max_episodes} episodes "
                        f"(seeds {seed} + k)" + ("" if dagger else ", the recorded ones"),
                        "infos": info_doc,
                        "reward_terms": list(REWARD_TERMS),
                        "plant_parameters": list(_native.PLANT_PARAMETERS),
                    },
                }
            )
        except BaseException:
            shutil.rmtree(storage.data_path.parent, ignore_errors=True)
            raise
        return minari.MinariDataset(storage.data_path)
    finally:
        env.close()
        random_env.close()
        if venv is not None:
            venv.close()
