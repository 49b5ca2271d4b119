"""Train a Crazyflie policy with the transfer recipe and write what a drone needs (DESIGN §9).

    PYTHONPATH=python /var/tmp/rotorgym-train-venv/bin/python examples/train_transfer.py \\
        --task hover --out runs/hover          # or --task track; --recipe none|plant|transfer

Trains with ``examples/train_fast.py``'s PPO on ``airframe="cf2x"``, ``action_mode="ctbr"``
and writes ``DIR/policy.onnx`` (``rotorgym.export.onnx``), ``DIR/observation.py`` (the
numpy-only observation builder), ``DIR/policy.c`` / ``policy.h`` and the observation builder
in C (``rotorgym.export.c``), and ``DIR/recipe.json``: the env keywords trained with, the
action mapping (collective as a fraction of the thrust bound, body rates in rad/s = action ×
``rate_limits``, FRD), the control period and the Crazyflie firmware set point each action
maps to.

The recipes (``--recipe``), the ablation of ``docs/transfer.md``:

* ``none``: the cf2x preset as shipped, nothing randomized;
* ``plant``: mass, inertia and f_max each within ±20 % (``train_fast.py --randomize``);
* ``transfer`` (the default): the plant as above, flown through the Crazyflie firmware's
  controller (``inner_loop="crazyflie"``), with its rate and attitude gains each within
  ±30 %, the yaw-rate command held as a yaw set point (the firmware) or tracked as a rate
  (a rate loop, as other flight controllers do) with equal chance, its loop rate in
  [250, 500] Hz, the motor time constant in [0.04, 0.15] s (the published identifications of the Crazyflie's motors, docs/airframes.md), an action delay
  of 0 or 1 step, and the BMI088 gyro and a motion-capture estimate in the observation;
  trained with the action-change penalty's weight raised from the env's 0.05 to 3
  (``reward_action``, training only: the evaluation and ``recipe.json``'s ``env_kwargs``
  fly the task's own reward). Without it the policy learns to hold its collective in the
  firmware's thrust cap and to modulate its thrust through chattering rate commands, which
  a rate loop other than the firmware's does not reproduce (docs/transfer.md).

``recipe.json`` records the training-only reward weights under ``training_reward``.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import types
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import rotorgym

ROOT = Path(__file__).resolve().parents[1]

PLANT = {"mass": 0.2, "inertia": 0.2, "f_max": 0.2}
RECIPES: dict[str, dict[str, Any]] = {
    "none": {},
    "plant": {"randomize": PLANT},
    "transfer": {
        "inner_loop": "crazyflie",
        "imu": "bmi088",
        "estimator": "mocap",
        "randomize": {
            **PLANT,
            "motor_time_constant": [0.04, 0.15],
            "rate_gain_scale": 0.3,
            "yaw_rate_loop": [0, 1],
            "attitude_gain_scale": 0.3,
            "loop_rate": [250.0, 500.0],
            "action_delay": [0, 1],
        },
        "reward_action": 3.0,
    },
}


def train_fast() -> types.ModuleType:
    """examples/train_fast.py as a module (its trainer, evaluation and configs)."""
    name = "train_fast"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up by name
    spec.loader.exec_module(module)
    return module


def folded_policy(agent: Any) -> rotorgym.policies.MlpPolicy:
    """train_fast's deterministic actor as an MlpPolicy: its running normalization
    clip((x − mean)/std, −c, c) is a clip of x to [mean − c std, mean + c std] (the
    policy's observation box) followed by an affine map folded into the first layer."""
    import torch

    with torch.no_grad():
        mean = agent.norm.mean.double().numpy()
        std = agent.norm.std().double().numpy()
        layers = [
            (m.weight.double().numpy().T.copy(), m.bias.double().numpy().copy())
            for m in agent.actor
            if isinstance(m, torch.nn.Linear)
        ]
    clip = float(agent.norm.clip)
    w0, b0 = layers[0]
    layers[0] = (w0 / std[:, None], b0 - (mean / std) @ w0)
    return rotorgym.policies.MlpPolicy(layers, "tanh", obs_low=mean - clip * std, obs_high=mean + clip * std)


def write_policy_dir(
    out: Path, policy: rotorgym.policies.MlpPolicy, env_kwargs: dict[str, Any], task: str, meta: dict[str, Any]
) -> dict[str, Any]:
    """Writes ``policy`` for the env of ``env_kwargs`` as a policy directory (DESIGN §9)."""
    env = gym.make("rotorgym/Hover-v0", **env_kwargs)
    # The control period and the nominal thrust bound (the one the action maps with).
    dt, f_max = float(getattr(env.unwrapped, "dt")), float(getattr(env.unwrapped, "f_max"))  # noqa: B009
    env.close()
    parameters = rotorgym.AIRFRAMES[env_kwargs["airframe"]]["parameters"]
    rate_limits = [float(r) for r in env_kwargs.get("rate_limits", parameters["rate_limits"])]
    out.mkdir(parents=True, exist_ok=True)
    rotorgym.export.onnx(policy, out / "policy.onnx")
    rotorgym.export.c(policy, out)
    rotorgym.export.observation_module(env_kwargs, out / "observation.py")
    recipe = {
        "env_kwargs": env_kwargs,
        "task": task,
        "dt": dt,
        "action": {
            "mode": "ctbr",
            "f_max": f_max,
            "rate_limits": rate_limits,
            "collective_N": "(a[0] + 1) / 2 * 4 * f_max",
            "body_rates_rad_s_frd": "a[1:4] * rate_limits",
            "crazyflie_setpoint": {
                "flightmode.stabModeRoll": 0,
                "flightmode.stabModePitch": 0,
                "roll_pitch_yaw_rate_deg_s": "degrees(a[1:4] * rate_limits) (FRD; the legacy yaw rate is FRD)",
                "thrust": "round(65535 * collective_N / (4 * 0.12)), held within [1000, 60000]",
            },
        },
        **meta,
        "rotorgym_version": rotorgym.__version__,
    }
    (out / "recipe.json").write_text(json.dumps(recipe, indent=2) + "\n")
    return recipe


def train(
    task: str, recipe: str, out: Path, seed: int, budget_seconds: float | None, max_steps: int | None = None
) -> dict[str, Any]:
    """Trains ``task`` with ``recipe`` (until train_fast's criterion, ``budget_seconds`` of
    wall time or ``max_steps`` env steps) and writes the policy directory ``out``."""
    tf = train_fast()
    kwargs = {**tf.TASKS[task].get("env_kwargs", {}), "airframe": "cf2x", "action_mode": "ctbr", **RECIPES[recipe]}
    limits = {} if max_steps is None else {"max_steps": max_steps}
    cfg = tf.make_config(task, seed=seed, env_kwargs=kwargs, **limits)
    res = tf.train(cfg, budget_seconds=budget_seconds, log=lambda s: print(s, flush=True))
    policy = folded_policy(res.agent)
    reference = tf.deterministic_policy(res.agent)
    obs = np.random.default_rng(seed).normal(0.0, 1.0, (4096, policy.obs_dim)).astype(np.float32)
    fold_error = float(np.max(np.abs(policy(obs) - reference(obs))))
    if fold_error > 1e-4:
        raise RuntimeError(f"the folded policy differs from train_fast's by {fold_error:.3g}")
    meta = {
        "recipe": recipe,
        "trained_by": f"examples/train_transfer.py --task {task} --recipe {recipe} --seed {seed}",
        "stop_reason": res.stop_reason,
        "env_steps": res.env_steps,
        "wall_s": res.wall_s,
        "final_eval": res.final_eval,
        "fold_max_abs_error": fold_error,
        "training_reward": {k: v for k, v in cfg.env_kwargs.items() if k.startswith("reward_")},
    }
    return write_policy_dir(out, policy, tf.eval_kwargs(cfg), task, meta)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", choices=("hover", "track"), default="hover")
    parser.add_argument("--recipe", choices=sorted(RECIPES), default="transfer")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--budget-seconds", type=float, default=None, help="default: train_fast's (60 s hover)")
    parser.add_argument("--max-steps", type=int, default=None, help="stop after this many env steps")
    args = parser.parse_args()
    recipe = train(args.task, args.recipe, args.out, args.seed, args.budget_seconds, args.max_steps)
    print(f"wrote {args.out}: {recipe['stop_reason']} after {recipe['env_steps']} steps, {recipe['wall_s']:.1f} s")


if __name__ == "__main__":
    main()
