"""Peer quadrotor environments, timed the same way as benchmarks/throughput.py times
rotorgym. Run by throughput.py in a subprocess (so peers can live in their own virtual
environment); prints one JSON line {peer: {figure: steps_per_second}} last. Peers that are
not installed are skipped.

crazyflow (JAX, https://github.com/utiasDSL/crazyflow), version 0.4.0 from PyPI, CPU jax::

    python3 -m venv /var/tmp/crazyflow-venv
    export PIP_CACHE_DIR=/var/tmp/rotorgym-pip-cache
    /var/tmp/crazyflow-venv/bin/pip install -U pip
    /var/tmp/crazyflow-venv/bin/pip install crazyflow==0.4.0
    python benchmarks/throughput.py --peer-python /var/tmp/crazyflow-venv/bin/python

(Python 3.11; that resolved to jax/jaxlib 0.10.1, mujoco 4.0.1, mujoco-mjx 3.17.0,
gymnasium 1.4.0, numpy 2.4.6. crazyflow prints "Failed to import warp" on import; the
optional mujoco_warp backend is not used.)

crazyflow figures:

* ``vector_{n}``: ``gymnasium.make_vec("DroneReachPos-v0", num_envs=n, device="cpu")``,
  crazyflow's own ``VectorEnv`` (its defaults: 500 Hz env step, one 500 Hz sim substep,
  ``so_rpy`` fitted dynamics, ``cf2x_L250`` drone, attitude control, 10 s episodes).
* ``track_{n}``: ``gymnasium.make_vec("DroneFigureEightTrajectory-v0", num_envs=n,
  device="cpu")``, the only trajectory-tracking env in crazyflow 0.4.0 (same defaults; the
  observation holds the position errors to the next 10 reference points, 0.1 s apart). Its
  reference is one fixed figure eight (x = sin t, z = 1 + sin(2t)/2, 10 s), not a random
  one, so it is only roughly comparable with rotorgym's ``Track-v0`` random scenario.
* ``single`` / ``track_single``: crazyflow 0.4.0 has no single (non-vector) env; its ids are
  registered with a ``vector_entry_point`` only and ``gymnasium.make`` refuses them
  ("registered but entry_point is not specified"). These figures are tried through
  ``gymnasium.make`` and left out when it refuses; the N=1 vector env is reported as
  ``vector_1`` / ``track_1``, never as ``single``.

Actions are not normalized: crazyflow's attitude action is [roll, pitch, yaw (rad),
collective thrust (N)], box [-pi/2, pi/2]^3 x [4 thrust_min, 4 thrust_max] (0.051 to
0.48 N), and out-of-box actions are clipped. Like rotorgym's benchmark (near-hover thrust
with noise), the actions here are near-zero random attitude commands (0.05 rad std) with
the hover thrust m g plus noise (5 % of the thrust range std); literal near-zero actions
would mean minimum thrust and every drone falling.

Autoreset is crazyflow's own: each ``step`` simulates the action for every world, then
resets (with a mask, on every step whatever the mask) the worlds that were done after the
previous step, then returns observations. So the step after a done returns the reset
observation with a reward and done flags computed on the reset state (no zero reward and
no ``final_obs`` info, unlike gymnasium's NEXT_STEP mode).

Timing: JAX dispatches asynchronously, so every measured batch of steps ends with
``jax.block_until_ready`` on the last outputs; JIT compilation and a warm-up are done
before the clock starts, for each env and size.
"""

from __future__ import annotations

import argparse
import json
import time

#: Steps per timed batch (the outputs are synchronized once per batch).
BATCH = 8


def _crazyflow_actions(env, rng, shape: tuple[int, ...], count: int):
    import numpy as np
    from crazyflow.dynamics import load_params

    sim = env.unwrapped.sim
    params = load_params(sim.dynamics, sim.drone)
    hover = float(params["mass"]) * 9.81
    space = env.unwrapped.single_action_space
    thrust_std = 0.05 * float(space.high[3] - space.low[3])
    out = []
    for _ in range(count):
        a = rng.normal(0.0, 0.05, (*shape, 4))
        a[..., 3] = hover + thrust_std * rng.standard_normal(shape)
        out.append(a.astype(np.float32))
    return out


def _warm_up(seconds: float, step) -> None:
    import jax

    out = None
    for _ in range(BATCH):  # compile
        out = step()
    jax.block_until_ready(out)
    start = time.perf_counter()
    while time.perf_counter() - start < min(0.5, seconds / 4):
        for _ in range(BATCH):
            out = step()
        jax.block_until_ready(out)


def _crazyflow_single(env_id: str, seconds: float) -> float | None:
    import gymnasium as gym
    import jax
    import numpy as np

    try:
        env = gym.make(env_id, device="cpu")
    except gym.error.Error:
        return None  # vector_entry_point only (crazyflow 0.4.0)
    rng = np.random.default_rng(0)
    actions = _crazyflow_actions(env, rng, (), 4096)
    env.reset(seed=0)
    k = 0

    def step():
        nonlocal k
        out = env.step(actions[k & 4095])
        k += 1
        if out[2] or out[3]:
            env.reset()
        return out

    _warm_up(seconds, step)
    n = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(1000):
            out = step()
        jax.block_until_ready(out)
        n += 1000
    rate = n / (time.perf_counter() - start)
    env.close()
    return rate


def _crazyflow_vector(env_id: str, num_envs: int, seconds: float) -> float:
    import gymnasium as gym
    import jax
    import numpy as np

    env = gym.make_vec(env_id, num_envs=num_envs, device="cpu")
    rng = np.random.default_rng(0)
    actions = _crazyflow_actions(env, rng, (num_envs,), BATCH)
    env.reset(seed=0)
    k = 0

    def step():
        nonlocal k
        out = env.step(actions[k % BATCH])  # crazyflow autoresets inside step
        k += 1
        return out

    _warm_up(seconds, step)
    steps = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(BATCH):
            out = step()
        jax.block_until_ready(out)
        steps += BATCH
    rate = steps * num_envs / (time.perf_counter() - start)
    env.close()
    return rate


def crazyflow(sizes: list[int], seconds: float) -> dict[str, float]:
    import crazyflow  # noqa: F401  (registers the Drone*-v0 ids)

    out: dict[str, float] = {}
    for prefix, env_id in (("", "DroneReachPos-v0"), ("track_", "DroneFigureEightTrajectory-v0")):
        single = _crazyflow_single(env_id, seconds)
        if single is not None:
            out[f"{prefix}single"] = single
        for n in sizes:
            out[f"{prefix or 'vector_'}{n}"] = _crazyflow_vector(env_id, n, seconds)
    return out


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 64, 1024, 4096])
    parser.add_argument("--seconds", type=float, default=3.0)
    args = parser.parse_args()
    results: dict[str, dict[str, float]] = {}
    try:
        results["crazyflow"] = crazyflow(args.sizes, args.seconds)
    except ImportError:
        pass
    print(json.dumps(results))


if __name__ == "__main__":
    main()
