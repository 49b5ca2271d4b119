"""An exported rotorgym policy flown, unchanged, in an independent simulator's Crazyflie
(RotorPy, https://github.com/spencerfolk/rotorpy; version pinned in requirements-sims.txt).

    make sims                                   # the venv, a policy if none, the benchmark
    # or by hand, from the repository root:
    PYTHONPATH=python /var/tmp/rotorgym-train-venv/bin/python \\
        benchmarks/transfer_sim.py --make-policy /var/tmp/rotorgym-sims-policy
    .venv/bin/python benchmarks/transfer_sim.py --policy /var/tmp/rotorgym-sims-policy \\
        --sims-python /var/tmp/rotorgym-sims-venv/bin/python --json docs/transfer_sim.json

The policy is a directory: ``policy.onnx`` (``rotorgym.export.onnx``), ``observation.py``
(``rotorgym.export.observation_module``) and ``recipe.json``, at least
``{"env_kwargs": {...}, "action": {"mode": "ctbr", "f_max": N, "rate_limits": [p, q, r]},
"dt": s}`` (other keys are kept and ignored). ``--make-policy DIR`` writes one with
``examples/train_transfer.py``'s ``--recipe`` (default ``plant``: Hover-v0, cf2x, ctbr,
mass, inertia and f_max randomized by ±20 %; it needs torch, so run it with the trainers'
venv).

The starts are Hover-v0's: ``reset(seed=k)`` for seeds 0..19 of
``gymnasium.make("rotorgym/Hover-v0", airframe="cf2x", action_mode="ctbr")``, the start
state and set point taken from ``info`` and handed to RotorPy, so both simulators fly the
same 20 starts. The rows:

* rotorgym: the recipe's env keywords without ``randomize`` (the nominal plant), flown by
  the same ONNX model on the env's own observation (the exported observation module is
  checked against it at every step); and, for each rate gain, rotorgym with its rate loop
  set up as RotorPy's (that gain on every axis, no damping term, RotorPy's motor time
  constant; ``--no-matched`` leaves these out); and rotorgym under the Crazyflie firmware's
  controller (``inner_loop="crazyflie"``) with RotorPy's motor time constant. No gust row:
  rotorgym's ``turbulence`` acts through its drag terms, which the cf2x preset leaves off,
  so it would fly the same numbers;
* RotorPy (``benchmarks/_rotorpy_fly.py``, in RotorPy's venv, by subprocess): its
  Crazyflie with its rate-loop P gain ``k_w`` at each ``--rate-gains`` value (30 /s, as soft
  as rotorgym's cf2x rate loop; 200 /s, a flight controller's and RotorPy's own default),
  without and with its Dryden gusts (σ = ``--gust-sigma`` on each axis, see
  ``_rotorpy_fly.py`` for the calibration ``--raw-gusts`` turns off), integrated at
  ``--physics-hz`` with the command held over each control period; and, with
  ``--extra-tau-m S``, the same without gusts with RotorPy's motor time constant replaced
  by S (a sensitivity row, not RotorPy's Crazyflie).

Figures per row: crashes out of 20 (rotorgym's termination, ``src/env/termination.rs``:
ground contact, the flight volume, 5 m from the set point, a non-finite state; and a tilt
past 90°, for both simulators), the final position error ‖p − p_ref‖ after the episode's
last step (Hover-v0 lasts 5 s) and its RMS over the second half, over the episodes that did
not crash. A JSON file (``--json``) keeps every episode, the versions, RotorPy's
parameters and the machine; a markdown table is printed.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import subprocess
import sys
import time
import types
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from _transfer_metrics import episode_figures, reference_position, setpoint

import rotorgym

ROOT = Path(__file__).resolve().parents[1]
FLYER = Path(__file__).resolve().with_name("_rotorpy_fly.py")
DEFAULT_SIMS_PYTHON = "/var/tmp/rotorgym-sims-venv/bin/python"
#: The start distribution: Hover-v0 on the Crazyflie in ctbr mode.
START_KWARGS: dict[str, Any] = {"airframe": "cf2x", "action_mode": "ctbr"}
#: rotorgym's flight volume (``FlightVolume::default`` in src/env/termination.rs), m.
FLIGHT_VOLUME = {"half_width": 8.0, "ceiling": 10.0, "max_tracking_error": 5.0}


# ----------------------------------------------------------------------------- the policy


def read_recipe(policy_dir: Path) -> dict[str, Any]:
    """``recipe.json`` with the keys this benchmark needs checked; extra keys are kept."""
    recipe = json.loads((policy_dir / "recipe.json").read_text())
    for key in ("env_kwargs", "action", "dt"):
        if key not in recipe:
            raise ValueError(f"{policy_dir / 'recipe.json'} has no {key!r}")
    action = recipe["action"]
    if action.get("mode") != "ctbr":
        raise ValueError(f"only ctbr policies fly in RotorPy's ctbr loop, not mode {action.get('mode')!r}")
    if len(action.get("rate_limits", ())) != 3 or not float(action.get("f_max", 0.0)) > 0.0:
        raise ValueError(f"recipe action needs f_max > 0 and three rate_limits, got {action}")
    for name in ("policy.onnx", "observation.py"):
        if not (policy_dir / name).is_file():
            raise FileNotFoundError(policy_dir / name)
    return dict(recipe)


def _train_transfer() -> types.ModuleType:
    """examples/train_transfer.py as a module (the recipes and the policy-directory writer)."""
    name = "train_transfer"
    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / f"{name}.py")
    if spec is None or spec.loader is None:
        raise FileNotFoundError(ROOT / "examples" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def make_policy(out: Path, seed: int, budget_seconds: float, recipe: str) -> dict[str, Any]:
    """Trains a Crazyflie hover policy with examples/train_transfer.py's ``recipe`` and
    writes it as a policy directory."""
    result: dict[str, Any] = _train_transfer().train("hover", recipe, out, seed, budget_seconds)
    return result


# ----------------------------------------------------------------------------- starts


def _rotation(q: npt.ArrayLike) -> npt.NDArray[np.float64]:
    w, x, y, z = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def estimate_of(info: Mapping[str, Any]) -> dict[str, npt.NDArray[np.float64]]:
    """The observation module's estimate (NED/FRD) of rotorgym's true state in ``info``."""
    s = np.asarray(info["state"], dtype=np.float64)
    q = np.asarray(info["quaternion"], dtype=np.float64)
    return {"position": s[0:3], "velocity": _rotation(q) @ s[6:9], "quaternion": q, "rates": s[9:12]}


def _start(info: Mapping[str, Any], seed: int, steps: int) -> dict[str, Any]:
    est = estimate_of(info)
    return {
        "seed": int(seed),
        "steps": int(steps),
        "state": np.asarray(info["state"]).tolist(),
        "setpoint_ned": np.asarray(info["reference"]).tolist(),
        "position_ned": est["position"].tolist(),
        "velocity_ned": est["velocity"].tolist(),
        "quaternion_ned_frd": est["quaternion"].tolist(),
        "rates_frd": est["rates"].tolist(),
    }


def draw_starts(seeds: Sequence[int], steps: int) -> list[dict[str, Any]]:
    """Hover-v0's start and set point for each seed (NED/FRD; the velocity in the world),
    each flown for ``steps`` control steps."""
    env = gym.make("rotorgym/Hover-v0", **START_KWARGS)
    starts = [_start(env.reset(seed=seed)[1], seed, steps) for seed in seeds]
    env.close()
    return starts


def draw_track_starts(scenarios: Sequence[str], dt: float) -> list[dict[str, Any]]:
    """Track-v0's start (``reset(seed=0)``) of each thesis scenario, flown for the
    scenario's length, with its reference at the start of every control step k = 0..N
    (``rotorgym.scenario_reference`` at k dt, and at k dt plus the observation's preview
    times for the preview points)."""
    preview_times = np.asarray(rotorgym._native.OBS_PREVIEW_TIMES)
    starts = []
    for scenario in scenarios:
        env = gym.make("rotorgym/Track-v0", scenario=scenario, **START_KWARGS)
        _, info = env.reset(seed=0)
        env.close()
        duration = rotorgym.scenario_reference(scenario, [0.0])["duration"]
        steps = round(duration / dt)
        t = np.arange(steps + 1) * dt
        now = rotorgym.scenario_reference(scenario, t)
        ahead = rotorgym.scenario_reference(scenario, (t[:, None] + preview_times[None, :]).reshape(-1))
        start = _start(info, 0, steps)
        start["scenario"] = scenario
        start["reference"] = {
            "position": now["position"].tolist(),
            "velocity": now["velocity"].tolist(),
            "preview": ahead["position"].reshape(steps + 1, -1).tolist(),
        }
        starts.append(start)
    return starts


# ----------------------------------------------------------------------------- rotorgym


def _tilt_deg(q: npt.ArrayLike) -> float:
    return float(np.degrees(np.arccos(np.clip(_rotation(q)[2, 2], -1.0, 1.0))))


def _load_policy(policy_dir: Path) -> tuple[Any, types.ModuleType]:
    """The ONNX session (one thread) and the observation module of ``policy_dir``."""
    import onnxruntime as ort

    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    session = ort.InferenceSession(str(policy_dir / "policy.onnx"), options, providers=["CPUExecutionProvider"])
    spec = importlib.util.spec_from_file_location("rotorgym_policy_observation", policy_dir / "observation.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return session, module


def _start_env(start: Mapping[str, Any], kwargs: Mapping[str, Any]) -> gym.Env:
    if "scenario" in start:
        return gym.make("rotorgym/Track-v0", scenario=start["scenario"], **kwargs)
    return gym.make("rotorgym/Hover-v0", **kwargs)


def fly_rotorgym(
    policy_dir: Path,
    recipe: Mapping[str, Any],
    starts: Sequence[Mapping[str, Any]],
    overrides: Mapping[str, Any] | None = None,
    rate_loop: str = "rotorgym cf2x",
) -> dict[str, Any]:
    """The policy in rotorgym, nominal plant (the recipe's keywords without ``randomize``,
    then ``overrides``), from each start (``options={"initial_state"}``; Hover-v0's set point
    drawn from the same seed, or the start's Track-v0 scenario), on the env's own
    observation; the exported observation module, given the start's set points, is checked
    against it at every step."""
    session, module = _load_policy(policy_dir)
    kwargs = {k: v for k, v in recipe["env_kwargs"].items() if k != "randomize"}
    kwargs.update(overrides or {})
    tick = time.perf_counter()
    episodes = []
    module_error = 0.0
    for start in starts:
        env = _start_env(start, kwargs)
        obs, info = env.reset(seed=start["seed"], options={"initial_state": np.asarray(start["state"])})
        if not np.array_equal(info["reference"], reference_position(start, 0)):
            raise RuntimeError(f"start {start['seed']}: the env's reference is not the start's")
        last_action = np.zeros(4, np.float32)
        memory = None
        errors = [np.asarray(info["state"][:3]) - info["reference"]]
        max_tilt, saturated, k = 0.0, 0, 0
        cause: str | None = None
        while True:
            built, memory = module.build(estimate_of(info), setpoint(start, k), last_action, memory)
            module_error = max(module_error, float(np.max(np.abs(built - obs))))
            action = session.run(["action"], {"obs": obs.reshape(1, -1).astype(np.float32)})[0][0]
            saturated += int(np.any(np.abs(action) >= 1.0))
            obs, _, terminated, truncated, info = env.step(action)
            last_action, k = action, k + 1
            errors.append(np.asarray(info["state"][:3]) - info["reference"])
            max_tilt = max(max_tilt, _tilt_deg(info["quaternion"]))
            if terminated:
                cause = str(info.get("termination", "terminated"))
            elif _rotation(info["quaternion"])[2, 2] < 0.0:
                cause = "tilt_over_90"
            if cause is not None or truncated:
                break
        env.close()
        episodes.append(
            {
                "seed": start["seed"],
                **({"scenario": start["scenario"]} if "scenario" in start else {}),
                **episode_figures(errors, int(start["steps"]), cause),
                "t_end": float(info["t"]),
                "max_tilt_deg": max_tilt,
                "saturated_steps": saturated,
            }
        )
    airframe = rotorgym.AIRFRAMES[kwargs.get("airframe", "cf2x")]["parameters"]
    return {
        "simulator": "rotorgym",
        "rate_loop": rate_loop,
        "tau_m": float(kwargs.get("motor_time_constant", airframe["motor_time_constant"])),
        "gust_sigma": 0.0,
        "env_kwargs": kwargs,
        "episodes": episodes,
        "observation_module_max_abs_error": module_error,
        "wall_s": time.perf_counter() - tick,
    }


# ----------------------------------------------------------------------------- RotorPy


def fly_rotorpy(sims_python: str, job: Mapping[str, Any]) -> dict[str, Any]:
    """Runs ``_rotorpy_fly.py`` on ``job`` in RotorPy's venv."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env.update(OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    proc = subprocess.run(
        [sims_python, str(FLYER)], input=json.dumps(job), capture_output=True, text=True, env=env, check=False
    )
    if proc.returncode != 0:
        raise RuntimeError(f"{FLYER.name} failed ({proc.returncode}):\n{proc.stderr[-4000:]}")
    result: dict[str, Any] = json.loads(proc.stdout.strip().splitlines()[-1])
    return result


# ----------------------------------------------------------------------------- report


def summarize(episodes: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    flown = [e for e in episodes if not e["crashed"]]
    final = np.array([e["final_error_m"] for e in flown]) * 100.0
    rms = np.array([e["rms_last_half_m"] for e in flown]) * 100.0
    average = np.array([e["rms_average_m"] for e in flown]) * 100.0

    def stats(x: npt.NDArray[np.float64]) -> dict[str, float | None]:
        if not len(x):
            return {"median": None, "mean": None, "max": None}
        return {"median": float(np.median(x)), "mean": float(np.mean(x)), "max": float(np.max(x))}

    causes: dict[str, int] = {}
    for e in episodes:
        if e["crashed"]:
            causes[e["cause"]] = causes.get(e["cause"], 0) + 1
    return {
        "episodes": len(episodes),
        "crashes": len(episodes) - len(flown),
        "crash_causes": causes,
        "crashed_seeds": [e["seed"] for e in episodes if e["crashed"]],
        "final_error_cm": stats(final),
        "rms_last_half_cm": stats(rms),
        "rms_average_cm": stats(average),
        "rms_average_cm_by_scenario": {
            e["scenario"]: None if e["crashed"] else 100.0 * e["rms_average_m"] for e in episodes if "scenario" in e
        },
        "max_tilt_deg": float(max(e["max_tilt_deg"] for e in episodes)),
    }


def _cm(x: float | None) -> str:
    return "–" if x is None else f"{x:.1f}"


def _config(r: Mapping[str, Any]) -> str:
    gust = f"{r['gust_sigma']:g} m/s" if r["gust_sigma"] else "off"
    tau = f"{r['tau_m'] * 1000:g} ms" + (" (replaced)" if r.get("tau_m_replaced") else "")
    return f"| {r['simulator']} | {r['rate_loop']} | {tau} | {gust} "


def table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The markdown table: Hover's final and RMS errors, or Track's RMS per scenario."""
    head = "| simulator | rate loop | motor τ_m | gusts σ | crashes "
    scenarios = list(rows[0]["summary"]["rms_average_cm_by_scenario"]) if rows else []
    if scenarios:
        lines = [
            head + "".join(f"| {s}: RMS, axis average (cm) " for s in scenarios) + "| crashed |",
            "|---|---|---:|---:|---:" + "|---:" * len(scenarios) + "|---|",
        ]
        for r in rows:
            s = r["summary"]
            by = s["rms_average_cm_by_scenario"]
            crashed = ", ".join(e["scenario"] for e in r["episodes"] if e["crashed"]) or "–"
            cells = "".join(f"| {_cm(by[k])} " for k in scenarios)
            lines.append(_config(r) + f"| {s['crashes']}/{s['episodes']} " + cells + f"| {crashed} |")
        return "\n".join(lines)
    lines = [
        head + "| final error, median (cm) | final error, worst (cm) | RMS last half, mean (cm) | crashed seeds |",
        "|---|---|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in rows:
        s = r["summary"]
        seeds = ", ".join(str(k) for k in s["crashed_seeds"]) or "–"
        lines.append(
            _config(r) + f"| {s['crashes']}/{s['episodes']} | {_cm(s['final_error_cm']['median'])} "
            f"| {_cm(s['final_error_cm']['max'])} | {_cm(s['rms_last_half_cm']['mean'])} | {seeds} |"
        )
    return "\n".join(lines)


def machine() -> dict[str, Any]:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "system": platform.platform(), "python": platform.python_version()}


def benchmark(args: argparse.Namespace) -> dict[str, Any]:
    policy_dir = args.policy.resolve()
    recipe = read_recipe(policy_dir)
    dt = float(recipe["dt"])
    steps = round(5.0 / dt)  # Hover-v0 lasts 5 s (HoverTask::DURATION)
    if args.task == "track":
        starts = draw_track_starts(rotorgym.THESIS_SCENARIOS, dt)
    else:
        starts = draw_starts(range(args.seed0, args.seed0 + args.episodes), steps)
    parameters = rotorgym.AIRFRAMES["cf2x"]["parameters"]
    job = {
        "policy_dir": str(policy_dir),
        "starts": starts,
        "dt": dt,
        "steps": steps,
        "physics_hz": args.physics_hz,
        "wind_altitude": args.wind_altitude,
        "f_max": float(recipe["action"]["f_max"]),
        "rate_limits": [float(r) for r in recipe["action"]["rate_limits"]],
        "crash_rule": {**FLIGHT_VOLUME, "collider": list(parameters["frame"])},
        "calibrate_gusts": not args.raw_gusts,
    }
    configs: list[dict[str, Any]] = [
        {"rate_gain": g, "tau_m": None, "gust_sigma": s} for g in args.rate_gains for s in (0.0, args.gust_sigma)
    ]
    configs += [{"rate_gain": g, "tau_m": t, "gust_sigma": 0.0} for t in args.extra_tau_m for g in args.rate_gains]
    chunks = [configs[i :: args.jobs] for i in range(min(args.jobs, len(configs)))]
    tick = time.perf_counter()
    with ThreadPoolExecutor(len(chunks)) as pool:
        results = list(pool.map(lambda c: fly_rotorpy(args.sims_python, {**job, "configs": c}), chunks))
    key = ("rate_gain", "tau_m", "gust_sigma")
    by_config = {tuple(r[k] for k in key): r for res in results for r in res["rows"]}
    tau_rotorpy = float(results[0]["crazyflie_params"]["tau_m"])
    rows: list[dict[str, Any]] = [fly_rotorgym(policy_dir, recipe, starts)]
    # rotorgym under the Crazyflie firmware's own controller, with RotorPy's motor lag.
    firmware = {"inner_loop": "crazyflie", "motor_time_constant": tau_rotorpy}
    rows.append(fly_rotorgym(policy_dir, recipe, starts, firmware, "Crazyflie firmware PID (500 Hz)"))
    if not args.no_matched:
        # rotorgym's own rate loop set up as RotorPy's: one P gain on every axis, no
        # damping term, RotorPy's motor time constant (the rest of the plant rotorgym's).
        for g in args.rate_gains:
            matched = {
                "inner_loop": "rotorgym",
                "rate_gain": [g] * 3,
                "rate_damping": [0.0] * 3,
                "motor_time_constant": tau_rotorpy,
            }
            rows.append(fly_rotorgym(policy_dir, recipe, starts, matched, f"as RotorPy's: P {g:g} /s, no damping"))
    for row in rows:
        row["summary"] = summarize(row["episodes"])
        # The episode length the RotorPy side flies is Hover-v0's own.
        for e, start in zip(row["episodes"], starts):
            assert e["crashed"] or abs(e["t_end"] - start["steps"] * dt) < 1e-9, row["rate_loop"]
    for c in configs:
        r = by_config[tuple(c[k] for k in key)]
        rows.append(
            {
                **r,
                "simulator": f"RotorPy {results[0]['rotorpy_version']}",
                "rate_loop": f"P, k_w = {c['rate_gain']:g} /s",
                "tau_m": tau_rotorpy if c["tau_m"] is None else c["tau_m"],
                "tau_m_replaced": c["tau_m"] is not None,
                "summary": summarize(r["episodes"]),
            }
        )
    info = {k: v for k, v in results[0].items() if k != "rows"}
    parameters_rg = rotorgym.AIRFRAMES["cf2x"]["parameters"]
    return {
        "benchmark": "benchmarks/transfer_sim.py",
        "machine": machine(),
        "wall_s": time.perf_counter() - tick,
        "rotorgym_version": rotorgym.__version__,
        "policy": {"dir": str(policy_dir), "recipe": recipe},
        "rotorpy": info,
        "rotorgym_cf2x": {k: parameters_rg[k] for k in parameters_rg},
        "settings": {
            "task": args.task,
            "episodes": len(starts),
            "seeds": [s["seed"] for s in starts],
            "start_env": {"id": "rotorgym/Track-v0" if args.task == "track" else "rotorgym/Hover-v0", **START_KWARGS},
            "dt_s": dt,
            "steps": steps,
            "physics_hz": args.physics_hz,
            "rate_gains": args.rate_gains,
            "gust_sigma_m_s": args.gust_sigma,
            "wind_altitude_m": args.wind_altitude,
            "gusts_calibrated": not args.raw_gusts,
            "extra_tau_m_s": args.extra_tau_m,
            "crash_rule": job["crash_rule"],
        },
        # A Track start's per-step reference is rotorgym.scenario_reference's, which
        # rebuilds it; it is not repeated in the record.
        "starts": [{k: v for k, v in start.items() if k != "reference"} for start in starts],
        "rows": rows,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policy", type=Path, help="policy directory (policy.onnx, observation.py, recipe.json)")
    parser.add_argument("--make-policy", type=Path, metavar="DIR", help="train one with train_fast.py into DIR")
    parser.add_argument("--train-seed", type=int, default=0, help="--make-policy: train_fast's seed")
    parser.add_argument("--budget-seconds", type=float, default=60.0, help="--make-policy: wall-time budget")
    parser.add_argument("--recipe", default="plant", help="--make-policy: examples/train_transfer.py's recipe")
    parser.add_argument("--sims-python", default=DEFAULT_SIMS_PYTHON, help="Python of RotorPy's venv")
    parser.add_argument("--rate-gains", type=float, nargs="+", default=[30.0, 200.0], help="RotorPy k_w values, 1/s")
    parser.add_argument("--gust-sigma", type=float, default=0.3, help="Dryden gust intensity, m/s per axis")
    parser.add_argument("--wind-altitude", type=float, default=2.0, help="Dryden length-scale altitude, m")
    parser.add_argument("--raw-gusts", action="store_true", help="give RotorPy's Dryden sig_wind = σ, uncalibrated")
    parser.add_argument(
        "--extra-tau-m",
        type=float,
        nargs="*",
        default=[],
        metavar="S",
        help="also fly RotorPy (no gusts) with its motor time constant replaced by S seconds",
    )
    parser.add_argument(
        "--no-matched",
        action="store_true",
        help="leave out the rotorgym rows whose rate loop and motors are set up as RotorPy's",
    )
    parser.add_argument("--physics-hz", type=float, default=500.0, help="RotorPy integration rate")
    parser.add_argument(
        "--task",
        choices=("hover", "track"),
        default="hover",
        help="hover: Hover-v0's random starts; track: the four thesis scenarios of Track-v0",
    )
    parser.add_argument("--episodes", type=int, default=20, help="hover: the number of starts")
    parser.add_argument("--seed0", type=int, default=0, help="first Hover-v0 seed")
    parser.add_argument("--jobs", type=int, default=1, help="RotorPy processes in parallel")
    parser.add_argument("--json", type=Path, default=None, help="write every figure here")
    args = parser.parse_args()
    if args.make_policy is not None:
        recipe = make_policy(args.make_policy, args.train_seed, args.budget_seconds, args.recipe)
        print(f"wrote {args.make_policy}: {recipe['stop_reason']}, final evaluation {recipe['final_eval']}")
        if args.policy is None:
            return
    if args.policy is None:
        parser.error("--policy DIR is needed (or --make-policy DIR)")
    result = benchmark(args)
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=1) + "\n")
    print(table(result["rows"]))
    print(f"\n{result['wall_s']:.0f} s on {result['machine']['cpu']} ({result['machine']['cores']} cores)")


if __name__ == "__main__":
    main()
