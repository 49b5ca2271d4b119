"""What :func:`rotorgym.datasets.write` accepts: its arguments gathered and checked before
anything flies or touches the disk, the keyword dicts turned into the JSON data a dataset
records, and Minari's own parsing of a dataset id.

Private to :mod:`rotorgym.datasets`, which re-exports ``SCENARIOS``, ``DATA_FORMATS``,
:func:`is_dataset_id` and :func:`default_dataset_id`."""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from . import _native
from . import experts as _experts

__all__: list[str] = []

#: Scenarios :func:`write` accepts: the Track scenarios and ``"hover"`` (``rotorgym/Hover-v0``).
SCENARIOS: tuple[str, ...] = tuple(_native.TASKS)
#: Minari storage formats :func:`write` accepts (both need ``pyarrow``, ``minari[arrow]``).
DATA_FORMATS: tuple[str, ...] = ("arrow", "parquet")
#: Keywords that only concern rendering; a dataset's environment never records.
_RENDER_KEYS = frozenset({"render_mode", "rrd_path", "rerun_address", "rrd_manifest"})


def require_minari() -> Any:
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
    require_minari()
    from minari.dataset.minari_dataset import parse_dataset_id

    if not isinstance(text, str):
        return False
    try:
        _, _, version = parse_dataset_id(text)
    except (ValueError, TypeError):  # malformed, or no version (int(None))
        return False
    return version is not None


def jsonable(value: Any, where: str) -> Any:
    """``value`` as plain JSON data (numpy arrays and scalars, tuples converted); raises
    ``TypeError`` naming ``where`` for anything else."""
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise TypeError(f"{where}: keys must be strings, got {k!r}")
            out[k] = jsonable(v, f"{where}[{k!r}]")
        return out
    if isinstance(value, (list, tuple)):
        return [jsonable(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist(), where)
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{where}: {value} is not a finite number")
        return value
    raise TypeError(f"{where}: {type(value).__name__} is not JSON-serializable")


def check_integer(name: str, value: object, least: int) -> None:
    """Refuses (``ValueError``) a ``value`` that is not an integer (``bool`` is not one) of at
    least ``least``, 1 (positive) or 0 (non-negative)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
        kind = "positive" if least == 1 else "non-negative"
        raise ValueError(f"{name} must be a {kind} integer, got {value!r}")


@dataclass(frozen=True)
class Request:
    """The arguments of :func:`write`; :func:`checked` validates them and turns the counts into
    ``int`` and the keyword dicts into JSON data, which the properties read."""

    dataset_id: str
    expert: str
    scenario: str
    episodes: int
    seed: int
    env_kwargs: dict[str, Any] | None
    expert_options: dict[str, Any] | None
    dagger_policy: Callable[[np.ndarray], Any] | None
    progress: bool
    data_path: str | os.PathLike[str] | None
    num_envs: int
    score_episodes: int
    data_format: str
    author: str | None
    author_email: str | None
    code_permalink: str | None
    description: str | None

    @property
    def env_id(self) -> str:
        """The environment flown: ``rotorgym/Hover-v0`` for the hover scenario, else ``rotorgym/Track-v0``."""
        return "rotorgym/Hover-v0" if self.scenario == "hover" else "rotorgym/Track-v0"

    @property
    def kwargs(self) -> dict[str, Any]:
        """The environment's keywords: ``env_kwargs``, after the scenario on Track-v0."""
        user = dict(self.env_kwargs or {})
        return user if self.scenario == "hover" else {"scenario": self.scenario, **user}

    @property
    def options(self) -> dict[str, Any]:
        """The expert's keywords, ``expert_options``."""
        return dict(self.expert_options or {})


def checked(r: Request) -> Request:
    """``r`` validated before anything flies or touches the disk (``ValueError``, ``TypeError``),
    with its counts as ``int`` and its keywords as JSON data."""
    if not is_dataset_id(r.dataset_id):
        raise ValueError(
            f"dataset id {r.dataset_id!r} is not a Minari id: use (namespace/)name-vN, "
            f"e.g. {default_dataset_id(r.scenario, r.expert)!r}"
        )
    if r.expert not in _experts.NAMES:
        raise ValueError(f"unknown expert {r.expert!r}; choose one of {list(_experts.NAMES)}")
    if r.scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {r.scenario!r}; choose one of {list(SCENARIOS)}")
    check_integer("episodes", r.episodes, 1)
    check_integer("seed", r.seed, 0)
    check_integer("score_episodes", r.score_episodes, 1)
    if r.data_format not in DATA_FORMATS:
        raise ValueError(f"data_format must be one of {list(DATA_FORMATS)}, got {r.data_format!r}")
    check_integer("num_envs", r.num_envs, 1)
    if r.dagger_policy is not None and not callable(r.dagger_policy):
        raise TypeError("dagger_policy must be a callable obs -> action")
    r = replace(
        r, episodes=int(r.episodes), seed=int(r.seed), score_episodes=int(r.score_episodes), num_envs=int(r.num_envs)
    )
    return checked_keywords(r)


def checked_keywords(r: Request) -> Request:
    """``r`` with its environment and expert keywords as JSON data; refuses rendering keywords,
    and the ``scenario`` and ``task`` that the scenario argument sets."""
    kwargs = jsonable(dict(r.env_kwargs or {}), "env_kwargs")
    options = jsonable(dict(r.expert_options or {}), "expert_options")
    bad = sorted(_RENDER_KEYS & set(kwargs))
    if bad:
        raise ValueError(f"env_kwargs {bad}: a dataset's environment does not render or record")
    if "scenario" in kwargs:
        raise ValueError("give the scenario as scenario=, not in env_kwargs")
    if "task" in kwargs:
        raise ValueError("env_kwargs cannot set task; use scenario= ('hover' for Hover-v0)")
    return replace(r, env_kwargs=kwargs, expert_options=options)


def default_dataset_id(scenario: str = "random", expert: str = "nmpc", dagger: bool = False) -> str:
    """The id the command line uses when none is given: ``rotorgym/track-<scenario>-<expert>-v0``
    (``rotorgym/hover-<expert>-v0``; ``-dagger`` before the version in DAgger mode)."""
    task = "hover" if scenario == "hover" else f"track-{scenario}"
    return f"rotorgym/{task}-{expert}{'-dagger' if dagger else ''}-v0"
