"""Stable-Baselines3 ``VecEnv`` over rotorgym's native batch.

``rotorgym.sb3.VecEnv("rotorgym/Hover-v0", num_envs=8, seed=0, **env_kwargs)`` is a
:class:`stable_baselines3.common.vec_env.VecEnv` that steps the quadrotors in Rust, to use
in place of ``make_vec_env("rotorgym/Hover-v0", n_envs=8)``::

    from stable_baselines3 import PPO
    from rotorgym.sb3 import VecEnv

    env = VecEnv("rotorgym/Hover-v0", num_envs=8, seed=0)
    PPO("MlpPolicy", env).learn(100_000)

It follows SB3's contract, not Gymnasium's:

* ``reset()`` returns the observations only; it takes the seeds set by ``seed()`` (env i gets
  ``seed + i``, as :func:`~stable_baselines3.common.env_util.make_vec_env` does; the
  constructor's ``seed=`` calls ``seed()`` the way ``make_vec_env`` does, so ``seed=None``
  draws a random one) and the options set by ``set_options()``, then clears both.
* **Immediate autoreset**: when env i ends (terminated or truncated), the step returns its
  *reset* observation in ``obs[i]``, ``done[i] = True``, and ``infos[i]`` holds the ended
  episode's last observation in ``"terminal_observation"`` and
  ``"TimeLimit.truncated" = truncated and not terminated`` (set on every info, as
  ``DummyVecEnv`` does). ``reset_infos[i]`` is the info of that reset.
* ``infos`` is a list of per-env dicts: ``state``, ``reference``, ``thrust``,
  ``quaternion`` (and ``rotor_speed`` where the airframe knows its thrust coefficient) are
  views into the batch's arrays (rows, no copies), ``t`` is a float and ``reward_terms`` a
  dict of floats; reset infos also hold ``plant_vector``.
* Rewards are float32, as ``DummyVecEnv`` stores them.

Same seeds and actions give the same observations, rewards, dones and infos as
``DummyVecEnv(make_vec_env(env_id, n_envs, seed=seed, env_kwargs=env_kwargs))``.

**Autoreset translation.** The native batch autoresets in Gymnasium's next-step mode: an
ended env waits for the next step, which ignores its action and returns its reset
observation. That cannot be turned into SB3's immediate mode with the batch alone: the
reset observation only exists after another batch step, and that step would move every
other env with an action nobody chose; resetting the batch resets every env's episode
(time, step count, plant, random streams). So ``VecEnv`` needs a per-env reset,
``native.reset_envs(indices)``, called right after a step for the envs that ended (their
reset continues their random streams, as an autoreset does), so the envs keep stepping
together in the Rust batch.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv as _SB3VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvObs, VecEnvStepReturn

from . import _native
from .envs import _TERMS, parse_reset_options
from .vector import QuadrotorVectorEnv

__all__ = ["VecEnv"]

# make_vec keywords that are not environment parameters.
_NOT_PARAMS = frozenset(
    {
        "num_envs",
        "vectorization_mode",
        "vector_kwargs",
        "wrappers",
        "num_chunks",
        "render_mode",
        "record_envs",
        "rrd_path",
        "rerun_address",
        "max_episode_steps",
        "scenario",
    }
)
# Attributes get_attr reads from the native batch's configuration (shared by every env).
_CONFIGURED = ("dt", "f_max", "max_steps", "action_mode", "has_rotor_speed")


class VecEnv(_SB3VecEnv):
    """SB3 ``VecEnv`` of ``num_envs`` rotorgym environments ``env_id`` (see the module docs).

    ``env_kwargs`` are the environment's keyword arguments (``scenario=``, ``airframe=``,
    ``randomize=``, ...); ``num_chunks`` is the batch's number of rapier worlds (0: one per
    core). ``seed`` is passed to :meth:`seed` as ``make_vec_env`` does.
    """

    def __init__(
        self,
        env_id: str = "rotorgym/Hover-v0",
        num_envs: int = 1,
        *,
        seed: int | None = None,
        num_chunks: int = 0,
        **env_kwargs: Any,
    ) -> None:
        venv = gym.make_vec(
            env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", num_chunks=num_chunks, **env_kwargs
        )
        venv = venv.unwrapped
        if not isinstance(venv, QuadrotorVectorEnv):
            raise ValueError(f"{env_id} is not a rotorgym environment (its vector env is {type(venv).__name__})")
        params = {k: v for k, v in env_kwargs.items() if k not in _NOT_PARAMS}
        self._setup(venv, params)
        self.seed(seed)

    @classmethod
    def from_vector_env(cls, venv: QuadrotorVectorEnv, seed: int | None = None) -> VecEnv:
        """Wraps an existing native vector env (its batch, its seeds so far); the wrapper
        takes over its stepping and closing (do not step ``venv`` itself any more)."""
        venv = venv.unwrapped
        if not isinstance(venv, QuadrotorVectorEnv):
            raise TypeError(f"expected a rotorgym QuadrotorVectorEnv, got {type(venv).__name__}")
        spec = getattr(venv, "spec", None)
        spec_kwargs = spec.kwargs if spec is not None else None
        params = None if spec_kwargs is None else {k: v for k, v in spec_kwargs.items() if k not in _NOT_PARAMS}
        self = cls.__new__(cls)
        self._setup(venv, params)
        self.seed(seed)
        return self

    def _setup(self, venv: QuadrotorVectorEnv, params: dict[str, Any] | None) -> None:
        self._venv = venv
        self._native = venv._native
        self._params = params
        self._task = venv.task
        self._render_mode = venv.render_mode
        self._rotor_speed = self._native.has_rotor_speed
        self._actions: np.ndarray | None = None
        self._closed = False
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)

    # -- reset and step ------------------------------------------------------------------

    def reset(self) -> VecEnvObs:
        seeds = [None if s is None else int(s) for s in self._seeds]
        if any(s is not None and s < 0 for s in seeds):
            raise ValueError(f"seeds must be non-negative integers, got {seeds}")
        initial, plant = self._reset_options_for_native()
        rows = self._native.reset(seeds, initial, plant)
        obs = rows.observation
        for i in range(self.num_envs):
            self.reset_infos[i] = self._reset_info(i, rows)
        self._reset_seeds()
        self._reset_options()
        self._actions = None
        return obs

    def _reset_options_for_native(self) -> tuple[np.ndarray | None, dict[str, Any] | None]:
        """SB3 keeps options per env; the native reset takes initial states for all envs or
        none, and one plant dict for all."""
        parsed = [parse_reset_options(o) for o in self._options]
        starts = [p.initial_state for p in parsed]
        initial = None
        if any(s is not None for s in starts):
            if any(s is None for s in starts):
                raise ValueError("options['initial_state'] must be given for every env or for none")
            initial = np.ascontiguousarray(np.stack([s for s in starts if s is not None]))
        plants = [p.plant for p in parsed]
        if any(p != plants[0] for p in plants):
            raise ValueError("options['plant'] must be the same for every env (the native reset takes one)")
        return initial, plants[0]

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.ascontiguousarray(actions, dtype=np.float32).reshape(self.num_envs, 4)

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        actions, self._actions = self._actions, None
        step = self._native.step(actions)
        obs, state, reference, thrust = step.observation, step.state, step.reference, step.thrust
        quaternion = step.quaternion
        dones = step.terminated | step.truncated
        time_limit = step.truncated & ~step.terminated
        terms_list = step.reward_terms.tolist()
        t_list = step.t.tolist()
        infos: list[dict[str, Any]] = []
        for i in range(self.num_envs):
            info = {
                "state": state[i],
                "t": t_list[i],
                "reference": reference[i],
                "thrust": thrust[i],
                "quaternion": quaternion[i],
                "reward_terms": dict(zip(_TERMS, terms_list[i])),
                "TimeLimit.truncated": bool(time_limit[i]),
            }
            if self._rotor_speed:
                info["rotor_speed"] = step.rotor_speed[i]
            if step.measurement is not None:
                info["measurement"] = step.measurement[i]
            infos.append(info)
        if dones.any():
            ended = np.flatnonzero(dones)
            terminal = obs[ended].copy()
            rows = self._native.reset_envs(ended.tolist())
            obs[ended] = rows.observation
            for k, i in enumerate(ended.tolist()):
                infos[i]["terminal_observation"] = terminal[k]
                self.reset_infos[i] = self._reset_info(k, rows)
        return obs, step.reward.astype(np.float32), dones, infos

    def _reset_info(self, k: int, rows: _native.BatchReset) -> dict[str, Any]:
        info = {
            "state": rows.state[k],
            "t": float(rows.t[k]),
            "reference": rows.reference[k],
            "thrust": rows.thrust[k],
            "quaternion": rows.quaternion[k],
            "reward_terms": dict.fromkeys(_TERMS, 0.0),
            "plant_vector": rows.plant[k],
        }
        if self._rotor_speed:
            info["rotor_speed"] = rows.rotor_speed[k]
        if rows.measurement is not None:
            info["measurement"] = rows.measurement[k]
        return info

    def close(self) -> None:
        """Completes any recording (``OSError`` if it failed); idempotent."""
        if self._closed:
            return
        self._closed = True
        self._venv.close()

    # -- attributes and methods ----------------------------------------------------------

    def _attr(self, name: str) -> Any:
        if name == "render_mode":
            return self._render_mode
        if name in ("task", "scenario"):
            if name == "scenario" and self._task == "hover":
                raise AttributeError("rotorgym/Hover-v0 has no scenario")
            return self._task
        if name == "observation_space":
            return self.observation_space
        if name == "action_space":
            return self.action_space
        if name == "params":
            if self._params is None:
                raise AttributeError("the wrapped vector env's parameters are unknown (it was not made by make_vec)")
            return dict(self._params)
        if name == "num_chunks":
            return self._native.num_chunks
        if name in _CONFIGURED:
            return getattr(self._native, name)
        raise AttributeError(
            f"rotorgym.sb3.VecEnv has no per-env attribute {name!r}; available: render_mode, task, scenario, "
            f"observation_space, action_space, params, num_chunks, {', '.join(_CONFIGURED)}"
        )

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Per-env attributes; every env of the batch shares one configuration, so each
        entry is the same value (``dt``, ``f_max``, ``max_steps``, ``action_mode``, ...)."""
        value = self._attr(attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        raise NotImplementedError(
            f"cannot set {attr_name!r}: the environments' parameters live in the native batch; pass them to "
            "rotorgym.sb3.VecEnv(env_id, num_envs, **env_kwargs) instead"
        )

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        """Only ``get_wrapper_attr(name)`` (= ``get_attr``) and ``render()`` (None): the
        environments are rows of one native batch, not Python objects with methods."""
        if method_name == "get_wrapper_attr":
            return self.get_attr(*method_args, **{"indices": indices, **method_kwargs})
        if method_name == "render":
            return [None for _ in self._get_indices(indices)]
        raise NotImplementedError(
            f"env_method({method_name!r}) is not supported by rotorgym.sb3.VecEnv: its environments are rows of "
            "one native batch; use reset()/step() or get_attr()"
        )

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        """Always False: there are no per-env Gymnasium wrappers (use VecMonitor, not Monitor)."""
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        warnings.warn("rotorgym.sb3.VecEnv has no rgb_array rendering; get_images() returns None per env", stacklevel=2)
        return [None for _ in range(self.num_envs)]

    def render(self, mode: str | None = None) -> np.ndarray | None:
        """None: no image rendering (with ``render_mode="rerun"`` every step is logged as it
        is taken)."""
        if self._render_mode == "rerun" and mode in (None, "rerun"):
            return None
        image: np.ndarray | None = super().render(mode=mode)
        return image
