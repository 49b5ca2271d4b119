"""Distil the NMPC teacher into a small MLP: behaviour cloning, then DAgger, on random references.

    pip install -e '.[examples]' torch        # matplotlib draws the plot
    python examples/distill.py --seed 0 --out distill_student.pt \
        --json docs/distill_metrics.json --csv docs/distill_rounds.csv --plot docs/distill_paths.png
    python examples/distill.py --quick        # a small smoke run (about a minute)
    python examples/distill.py --airframe cf2x --action-mode ctbr --json docs/distill_metrics_cf2x_ctbr.json

On the Crazyflie (``--airframe cf2x``: motor lag on, as shipped) the script applies
``CF2X_RECIPE`` unless flags say otherwise: the four rotor speeds (``info["rotor_speed"]``)
as further student inputs (``--rotor-input``: on lagging motors they are states of the
plant the teacher plans from, and the observation does not hold them), a 256 x 256
student, 7 DAgger iterations and the teacher's active-set QP (docs/distill-crazyflie.md).

The student is an MLP (34 -> 64 -> 64 -> 4, tanh; inputs normalized by the mean and std of
the aggregated dataset, clipped to 10 std; output clipped to the action box) that regresses
the teacher's action with MSE (Adam, written out as in examples/train_fast.py). Training uses ``rotorgym/Track-v0`` with
``scenario="random"`` only, in the native vector env; the labels come from the batched
expert (``rotorgym.experts.make("nmpc", venv)``, computed in Rust on every core), asked
once per step for every env's current state.

Rounds (each round resets all ``num_envs`` envs on fresh seeds and flies ``steps`` steps,
the random episode's length, 1000 steps; crashes autoreset within the round):

- round 0, behaviour cloning: the teacher flies (beta = 1);
- rounds 1..K, DAgger: each env and step applies the teacher's action with probability
  ``beta_i = beta0 ** i`` and the student's otherwise; the teacher labels every visited
  state. The expert takes the really applied thrust (``info["thrust"]``) as its previous
  input, so its labels are what it would do from the state the student put it in.

After each round the student is trained further (warm start) on the whole aggregated
dataset. The recorded pairs are every (observation, label) of the round except the final
observation of a crashed episode (a state on the ground).

Training references: half the envs of each round fly the default ``random`` references,
the other half wider ones (``WIDE_REFERENCE``: up to 3.5 m/s and 6 m/s² per horizontal axis,
sinusoids up to 3 rad/s), because the thesis scenarios go beyond the default envelope
(2.4 m/s, 4.5 m/s² and 2.1 rad/s against at most 1.5 m/s, 3 m/s² and 1.6 rad/s); a student
trained on the default envelope alone crashed on smooth, helix and spiral.

Start states: a fraction ``perturbed_fraction`` of the envs of each group starts off the
reference's start (the start at rest at (0, 0, -1) moved by up to 0.1 m, 0.1 rad, 1.5 m/s
body velocity and 0.5 rad/s, each scaled by a per-env U(0, 1); see ``START_BOUND``), the
others at rest on it. The perturbed starts stand in for the thesis scenarios' harder starts
(``lines`` asks for 0.8 m/s at t = 0), which no random reference flown from rest shows.

Action noise: every applied action (the teacher's or the student's) gets Gaussian noise of
std ``action_noise`` (0.1 in normalized thrust), so the teacher also labels the states just
off the flown paths (as in DART). Without it, a student that had only seen smooth flight let
a small pitch-rate oscillation grow into a crash on some held-out references.

Evaluation (the student as ``rotorgym.policies.MlpPolicy``, deterministic): the four thesis scenarios
(``smooth``, ``helix``, ``lines``, ``spiral``, seed 0) flown to their end, scored by the
average position RMS of the rows ``rotorgym.rollout`` records (state and reference at the
start of every step), beside the teacher flown by ``rotorgym.rollout(scenario, "nmpc", 0)``
in the same run; and held-out random references (seeds 10000 + k, never trained on; the
training seeds start at 1,000,000), student and teacher on the same seeds.

Timing: the student's inference is a ``rotorgym.policies.MlpPolicy`` call (the MLP in
Rust, the input normalization folded into the first layer) for one observation, timed per
call, beside the same forward in numpy; the teacher's is the solve
time per step ``rotorgym.rollout`` measures inside Rust, and, like for like with the
student's Python call, the wall time of one ``rotorgym.experts.make("nmpc", env)`` call per
step from Python. A batched torch forward over many envs gives a per-env figure too.

One torch thread (``torch.set_num_threads(1)``): the env and the expert run on every core in
Rust. The run is a pure function of ``--seed`` (env seeds, a numpy Generator for the
mixture and the starts, a torch Generator for the minibatches, fixed numbers of gradient
steps), so the same seed gives the same weights, bit for bit.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from torch import nn

import rotorgym

# The written-out Adam of examples/train_fast.py (a torch optimizer would import
# torch._dynamo, seconds of a short run).
sys.path.insert(0, str(Path(__file__).resolve().parent))
from train_fast import Adam  # noqa: E402

SCENARIOS = ("smooth", "helix", "lines", "spiral")
ENV_ID = "rotorgym/Track-v0"
#: Held-out random references are seeded from here (never used in training).
EVAL_SEED = 10_000
#: Training envs of round r of run seed s are seeded TRAIN_SEED + (1000 s + r) num_envs + i.
TRAIN_SEED = 1_000_000
OBS_DIM = 34
#: Extra student inputs with ``Config.rotor_input``: the four rotor speeds, ``info["rotor_speed"]``.
ROTOR_DIM = 4
#: Rotor speeds enter the student in krad/s (its input normalizer rescales them anyway).
ROTOR_SCALE = 1e-3
ACT_DIM = 4
#: The wide envelope of half the training references (see ``Config.train_references``).
WIDE_REFERENCE = {"random_max_speed": 3.5, "random_max_accel": 6.0, "random_max_frequency": 3.0}


@dataclass
class Config:
    seed: int = 0
    expert: str = "nmpc"
    #: Keywords of the teacher (``rotorgym.experts.make``, and ``controller_options`` of the
    #: teacher's rollouts in the evaluation), e.g. ``{"qp_solver": "active_set"}``.
    expert_options: dict = field(default_factory=dict)
    num_envs: int = 64
    #: Steps per round (1000: one random episode).
    steps: int = 1000
    #: DAgger iterations after the behaviour-cloning round.
    dagger_iters: int = 4
    #: Probability of applying the teacher's action in DAgger iteration i: beta0 ** i.
    beta0: float = 0.5
    perturbed_fraction: float = 0.5
    start_perturbation: float = 1.0
    #: Standard deviation of the Gaussian noise added to every applied action (normalized
    #: thrust, clipped to the box), in every round: the teacher then labels states a little
    #: off its own and the student's paths (DART), where a student that only saw smooth
    #: flight let a small rate oscillation grow.
    action_noise: float = 0.1
    hidden: tuple[int, ...] = (64, 64)
    #: Give the student the present rotor speeds (``info["rotor_speed"]``, four more inputs)
    #: beside the observation. On lagging motors the rotor speeds are part of the plant's
    #: state and the teacher plans from them; the observation does not hold them.
    rotor_input: bool = False
    obs_clip: float = 10.0
    lr: float = 1e-3
    #: Within each round the learning rate falls linearly to lr * lr_end.
    lr_end: float = 0.1
    batch_size: int = 1024
    #: Gradient steps after the behaviour-cloning round, and after each DAgger iteration.
    bc_updates: int = 2000
    dagger_updates: int = 1500
    #: Held-out random references evaluated after every round (and at the end).
    eval_random: int = 20
    eval_random_final: int = 50
    threads: int = 1
    #: Keywords of every env (training and evaluation).
    env_kwargs: dict = field(default_factory=dict)
    #: The envelopes of the training references (Track ``random`` keywords), the envs split
    #: evenly between them: the default ``random`` and a wide one, faster and harder, up to
    #: the thesis scenarios' 2.4 m/s, 4.5 m/s² and 2.1 rad/s per horizontal axis and
    #: beyond. Evaluation flies the default ``random``.
    train_references: tuple = field(default_factory=lambda: ({}, dict(WIDE_REFERENCE)))


#: The Crazyflie recipe (``--airframe cf2x``, motor lag on as shipped; docs/distill-crazyflie.md):
#: the rotor speeds as student inputs (the lagging rotors are states the teacher plans from),
#: a wider student for the teacher's near bang-bang labels in transients, more DAgger
#: iterations, and the active-set QP (the same tracking, about 5x the label rate). Flags
#: given on the command line win; ``--quick`` keeps its small run.
CF2X_RECIPE = dict(rotor_input=True, hidden=(256, 256), dagger_iters=7, expert_options={"qp_solver": "active_set"})

QUICK = dict(num_envs=32, steps=300, dagger_iters=2, bc_updates=400, dagger_updates=300, eval_random=8, eval_random_final=8)


# ----------------------------------------------------------------------------- student


class Student(nn.Module):
    """Normalizer (buffers: mean, std) and an MLP with tanh hidden layers."""

    def __init__(self, hidden: tuple[int, ...] = (64, 64), obs_clip: float = 10.0, in_dim: int = OBS_DIM) -> None:
        super().__init__()
        self.obs_clip = obs_clip
        self.in_dim = in_dim
        self.register_buffer("mean", torch.zeros(in_dim))
        self.register_buffer("std", torch.ones(in_dim))
        sizes = [in_dim, *hidden, ACT_DIM]
        layers: list[nn.Module] = []
        for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
            lin = nn.Linear(a, b)
            last = i == len(sizes) - 2
            nn.init.orthogonal_(lin.weight, 0.1 if last else math.sqrt(2.0) / 2)
            nn.init.zeros_(lin.bias)
            layers.append(lin)
            if not last:
                layers.append(nn.Tanh())
        self.net = nn.Sequential(*layers)

    def set_normalizer(self, obs: np.ndarray) -> None:
        x = torch.from_numpy(obs).double()
        self.mean.copy_(x.mean(0).float())
        # Entries constant in the data (e.g. the rotation matrix's fixed ones early on) keep
        # a floor, so that unseen values are not blown up.
        self.std.copy_(x.std(0).clamp_min(1e-3).float())

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        z = ((obs - self.mean) / self.std).clamp(-self.obs_clip, self.obs_clip)
        return self.net(z)


def folded_layers(student: Student) -> tuple[list[tuple[np.ndarray, np.ndarray]], np.ndarray, np.ndarray]:
    """The student's layers as float32 (inputs, outputs) weights and biases, with the input
    normalization folded into the first layer (its clip becomes a clip of the raw
    observation to mean +- clip std, returned as the box (lo, hi))."""
    with torch.no_grad():
        mean = student.mean.double().numpy()
        std = student.std.double().numpy()
        lins = [m for m in student.net if isinstance(m, nn.Linear)]
        w0 = lins[0].weight.double().numpy().T  # (inputs, h)
        b0 = lins[0].bias.double().numpy()
        w0f = (w0 / std[:, None]).astype(np.float32)
        b0f = (b0 - (mean / std) @ w0).astype(np.float32)
        layers = [(w0f, b0f)] + [(m.weight.numpy().T.copy(), m.bias.numpy().copy()) for m in lins[1:]]
    lo = (mean - student.obs_clip * std).astype(np.float32)
    hi = (mean + student.obs_clip * std).astype(np.float32)
    return layers, lo, hi


def numpy_policy(student: Student):
    """The student as a numpy function of one observation (34,) or a batch (n, 34), output
    clipped to the action box."""
    layers, lo, hi = folded_layers(student)
    last = len(layers) - 1

    def act(obs: np.ndarray) -> np.ndarray:
        z = np.clip(np.asarray(obs, np.float32), lo, hi)
        for k, (w, b) in enumerate(layers):
            z = z @ w
            z += b
            if k < last:
                np.tanh(z, out=z)
        return np.clip(z, -1.0, 1.0, out=z)

    return act


def native_policy(student: Student) -> rotorgym.policies.MlpPolicy:
    """The student as :class:`rotorgym.policies.MlpPolicy`: the same folded layers evaluated
    in Rust (one observation or a batch, rows in parallel)."""
    layers, lo, hi = folded_layers(student)
    return rotorgym.policies.MlpPolicy(layers, "tanh", obs_low=lo, obs_high=hi, action_low=-1.0, action_high=1.0)


def input_dim(cfg: Config) -> int:
    return OBS_DIM + (ROTOR_DIM if cfg.rotor_input else 0)


def student_input(obs: np.ndarray, info: dict, cfg: Config) -> np.ndarray:
    """The student's input: the observation (34,) or (n, 34), with ``cfg.rotor_input`` followed
    by the rotor speeds of ``info`` in krad/s."""
    if not cfg.rotor_input:
        return obs
    if "rotor_speed" not in info:
        raise ValueError("rotor_input needs info['rotor_speed'] (an airframe with a known thrust coefficient)")
    w = (np.asarray(info["rotor_speed"]) * ROTOR_SCALE).astype(np.float32)
    return np.concatenate([obs, w], axis=-1)


# ----------------------------------------------------------------------------- data


#: Half-widths of the start perturbation: position (m), Euler angles (rad), body velocity
#: (m/s), body rates (rad/s). Position offsets are what the NMPC pays for most (0.5 m made
#: its first 50 steps ten times slower, and the teacher crashed from some of them); a
#: velocity error of up to 1.5 m/s covers the thesis's harder starts (``lines``: 0.8 m/s).
START_BOUND = np.array([0.1] * 3 + [0.1] * 3 + [1.5] * 3 + [0.5] * 3)


def perturbed_starts(rng: np.random.Generator, n: int, scale: float) -> np.ndarray:
    """Start states [x y z phi theta psi u v w p q r]: the start at rest at (0, 0, -1)
    moved by ``scale`` x a per-env U(0, 1) x a uniform draw within ``START_BOUND``."""
    frac = rng.uniform(0.0, 1.0, (n, 1))
    s = scale * frac * rng.uniform(-1.0, 1.0, (n, 12)) * START_BOUND
    s[:, 2] -= 1.0
    return s


@dataclass
class Round:
    """One round of data, laid out (steps, envs, ...). ``valid[t, i]``: the pair
    (obs[t, i], label[t, i]) is recorded. ``applied[t, i]`` is the action stepped."""

    obs: np.ndarray
    label: np.ndarray
    applied: np.ndarray
    valid: np.ndarray
    seed: int
    initial_state: np.ndarray
    beta: float
    crashes: int
    expert_fraction: float
    seconds: float
    #: Wall time inside the batched expert's calls.
    expert_s: float
    #: The reference keywords of each env (its training envelope).
    env_kwargs: list = field(default_factory=list)
    #: ``chose_expert[t, i]``: the teacher's label was chosen (before the action noise).
    chose_expert: np.ndarray | None = None


def collect(venv, expert, policy, beta: float, steps: int, seed: int, initial_state: np.ndarray,
            rng: np.random.Generator, action_noise: float = 0.0, cfg: Config | None = None) -> Round:
    """Reset all envs (env i seeded ``seed + i``, starting from ``initial_state[i]``) and fly
    ``steps`` steps, applying per env and step the teacher's label with probability ``beta``
    and ``policy(obs)`` otherwise, plus Gaussian noise of std ``action_noise`` (clipped to
    the action box); the teacher labels every step's state. The recorded inputs are the
    student's (:func:`student_input`)."""
    cfg = cfg or Config()
    tick = time.perf_counter()
    n = venv.num_envs
    obs_buf = np.zeros((steps, n, input_dim(cfg)), np.float32)
    lab_buf = np.zeros((steps, n, ACT_DIM), np.float32)
    app_buf = np.zeros((steps, n, ACT_DIM), np.float32)
    valid = np.ones((steps, n), bool)
    chose = np.zeros((steps, n), bool)
    obs, info = venv.reset(seed=seed, options={"initial_state": initial_state})
    crashed_prev = np.zeros(n, bool)
    crashes = 0
    expert_s = 0.0
    for t in range(steps):
        t0 = time.perf_counter()
        label = expert(obs, info)
        expert_s += time.perf_counter() - t0
        x = student_input(obs, info, cfg)
        use_expert = rng.random(n) < beta if 0.0 < beta < 1.0 else np.full(n, beta >= 1.0)
        if use_expert.all():
            action = label
        else:
            action = np.where(use_expert[:, None], label, policy(x)).astype(np.float32)
        if action_noise > 0.0:
            noise = rng.standard_normal((n, ACT_DIM)) * action_noise
            action = np.clip(action + noise, -1.0, 1.0).astype(np.float32)
        chose[t] = use_expert
        obs_buf[t], lab_buf[t], app_buf[t] = x, label, action
        # The final observation of a crashed episode is a state on the ground: not recorded.
        valid[t] = ~crashed_prev
        obs, _, terminated, _, info = venv.step(action)
        crashes += int(terminated.sum())
        crashed_prev = terminated.copy()
    return Round(obs_buf, lab_buf, app_buf, valid, seed, initial_state, beta, crashes,
                 float(chose.mean()), time.perf_counter() - tick, expert_s, chose_expert=chose)


def collect_groups(groups: list, policy, beta: float, steps: int, seed: int, cfg: Config,
                   rng: np.random.Generator) -> Round:
    """:func:`collect` on each group ``(venv, expert, reference keywords)`` in turn (its
    envs numbered on from the previous group's, each group with its own perturbed starts),
    merged into one round laid out (steps, all envs, ...)."""
    parts, kwargs = [], []
    offset = 0
    for venv, expert, reference in groups:
        n = venv.num_envs
        parts.append(collect(venv, expert, policy, beta, steps, seed + offset, round_starts(n, cfg, rng), rng,
                             cfg.action_noise, cfg))
        kwargs += [dict(reference)] * n
        offset += n
    cat = lambda name: np.concatenate([getattr(p, name) for p in parts], axis=1)  # noqa: E731
    chose = cat("chose_expert")
    return Round(cat("obs"), cat("label"), cat("applied"), cat("valid"), seed,
                 np.concatenate([p.initial_state for p in parts]), beta, sum(p.crashes for p in parts),
                 float(chose.mean()), sum(p.seconds for p in parts), sum(p.expert_s for p in parts), kwargs, chose)


def round_starts(n: int, cfg: Config, rng: np.random.Generator) -> np.ndarray:
    starts = np.zeros((n, 12))
    starts[:, 2] = -1.0
    k = int(round(cfg.perturbed_fraction * n))
    if k and cfg.start_perturbation > 0.0:
        starts[:k] = perturbed_starts(rng, k, cfg.start_perturbation)
    return starts


# ----------------------------------------------------------------------------- training


def fit(student: Student, opt: Adam, obs: torch.Tensor, label: torch.Tensor, updates: int,
        cfg: Config, gen: torch.Generator) -> list[float]:
    """``updates`` Adam steps on minibatches drawn (with a torch Generator) from the dataset;
    returns the MSE of each block of 100 steps (the first block's first step included)."""
    losses, block = [], []
    n = obs.shape[0]
    for k in range(updates):
        opt.lr = cfg.lr * (1.0 - (1.0 - cfg.lr_end) * k / max(updates - 1, 1))
        idx = torch.randint(n, (min(cfg.batch_size, n),), generator=gen)
        loss = ((student(obs[idx]) - label[idx]) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        block.append(loss.item())
        if len(block) == 100 or k == updates - 1:
            losses.append(float(np.mean(block)))
            block = []
    return losses


@torch.no_grad()
def dataset_mse(student: Student, obs: torch.Tensor, label: torch.Tensor) -> float:
    out = torch.cat([student(obs[k : k + 65536]) for k in range(0, obs.shape[0], 65536)])
    return float(((out - label) ** 2).mean())


@dataclass
class Result:
    cfg: Config
    student: Student
    rounds: list[Round]
    rows: list[dict]
    wall_s: float
    collect_s: float
    fit_s: float
    eval_s: float


def train(cfg: Config, log=print, evaluate_each_round: bool = True, keep_rounds: bool = True) -> Result:
    """Behaviour cloning then ``cfg.dagger_iters`` DAgger iterations; see the module doc."""
    start = time.perf_counter()
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    gen = torch.Generator().manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    n = cfg.num_envs
    groups = []
    for g, reference in enumerate(cfg.train_references):
        size = n // len(cfg.train_references) + (g < n % len(cfg.train_references))
        venv = gym.make_vec(ENV_ID, size, vectorization_mode="vector_entry_point", scenario="random",
                            **cfg.env_kwargs, **reference)
        groups.append((venv, rotorgym.experts.make(cfg.expert, venv, **cfg.expert_options), reference))
    student = Student(cfg.hidden, cfg.obs_clip, input_dim(cfg))
    opt = Adam(student.parameters(), lr=cfg.lr, eps=1e-8)
    obs_parts: list[np.ndarray] = []
    lab_parts: list[np.ndarray] = []
    rounds: list[Round] = []
    rows: list[dict] = []
    collect_s = fit_s = eval_s = 0.0
    for r in range(cfg.dagger_iters + 1):
        beta = 1.0 if r == 0 else cfg.beta0**r
        policy = native_policy(student)
        seed = TRAIN_SEED + (1000 * cfg.seed + r) * n
        rd = collect_groups(groups, policy, beta, cfg.steps, seed, cfg, rng)
        collect_s += rd.seconds
        obs_parts.append(rd.obs[rd.valid])
        lab_parts.append(rd.label[rd.valid])
        rounds.append(rd if keep_rounds else None)
        tick = time.perf_counter()
        all_obs = np.concatenate(obs_parts)
        all_lab = np.concatenate(lab_parts)
        if r == 0:
            student.set_normalizer(all_obs)
        obs_t, lab_t = torch.from_numpy(all_obs), torch.from_numpy(all_lab)
        new_obs, new_lab = torch.from_numpy(obs_parts[-1]), torch.from_numpy(lab_parts[-1])
        # The student's error on the states it (or the mixture) just visited, before it
        # trains on them: DAgger's measure of covariate shift.
        # (In round 0: the untrained student's.)
        mse_new_before = dataset_mse(student, new_obs, new_lab)
        losses = fit(student, opt, obs_t, lab_t, cfg.bc_updates if r == 0 else cfg.dagger_updates, cfg, gen)
        mse_all = dataset_mse(student, obs_t, lab_t)
        fit_s += time.perf_counter() - tick
        row = {
            "round": r,
            "kind": "bc" if r == 0 else "dagger",
            "beta": beta,
            "expert_fraction": rd.expert_fraction,
            "samples": int(all_obs.shape[0]),
            "new_samples": int(obs_parts[-1].shape[0]),
            "train_crashes": rd.crashes,
            "mse_new_before": mse_new_before,
            "loss_first": losses[0],
            "loss_last": losses[-1],
            "mse_dataset": mse_all,
            "collect_s": rd.seconds,
            "expert_s": rd.expert_s,
            "fit_s": time.perf_counter() - tick,
        }
        if evaluate_each_round:
            tick = time.perf_counter()
            ev = evaluate_scenarios(native_policy(student), cfg)
            rnd = evaluate_random(native_policy(student), cfg, cfg.eval_random)
            eval_s += time.perf_counter() - tick
            row.update({f"rms_{s}_m": ev[s]["rms"] for s in SCENARIOS})
            row["scenario_crashes"] = sum(ev[s]["crashed"] for s in SCENARIOS)
            row["random_rms_mean_m"] = rnd["rms_mean"]
            row["random_crash_rate"] = rnd["crash_rate"]
        row["wall_s"] = time.perf_counter() - start
        # The machine's 1-minute load average at the round's end (the timings depend on it).
        row["load_average"] = os.getloadavg()[0]
        rows.append(row)
        log(describe_row(row))
    for venv, _, _ in groups:
        venv.close()
    wall = time.perf_counter() - start
    return Result(cfg, student, rounds, rows, wall, collect_s, fit_s, eval_s)


def describe_row(row: dict) -> str:
    s = (f"[{row['wall_s']:6.1f} s] round {row['round']} ({row['kind']}, beta {row['beta']:.3g}): "
         f"{row['samples']:,} samples, {row['train_crashes']} training crashes, "
         f"mse on new states before fit {row['mse_new_before']:.2e}, loss {row['loss_first']:.2e} -> {row['loss_last']:.2e}")
    if "rms_smooth_m" in row:
        per = ", ".join(f"{sc} {row[f'rms_{sc}_m'] * 100:.2f}" for sc in SCENARIOS)
        s += (f"\n           thesis RMS (cm) {per}; crashes {row['scenario_crashes']}; "
              f"random: RMS {row['random_rms_mean_m'] * 100:.2f} cm, crash rate {row['random_crash_rate']:.2f}")
    return s


# ----------------------------------------------------------------------------- evaluation


def fly(policy, scenario: str, seed: int = 0, max_steps: int | None = None, env_kwargs: dict | None = None,
        cfg: Config | None = None) -> dict:
    """One episode of ``scenario`` flown by ``policy`` (numpy, one observation); the rows
    are those ``rotorgym.rollout`` records: the state and reference at the start of every
    step."""
    env = gym.make(ENV_ID, scenario=scenario, **(env_kwargs or {}))
    obs, info = env.reset(seed=seed)
    states, refs = [], []
    terminated = truncated = False
    k = 0
    while not (terminated or truncated):
        states.append(info["state"])
        refs.append(info["reference"])
        obs, _, terminated, truncated, info = env.step(policy(student_input(obs, info, cfg or Config())))
        k += 1
        if max_steps is not None and k >= max_steps:
            break
    env.close()
    state, ref = np.array(states), np.array(refs)
    rms = float(np.sqrt(np.mean((state[:, :3] - ref) ** 2, axis=0)).mean())
    return {"state": state, "reference": ref, "rms": rms, "crashed": bool(terminated), "steps": k}


def evaluate_scenarios(policy, cfg: Config) -> dict:
    return {s: fly(policy, s, 0, env_kwargs=cfg.env_kwargs, cfg=cfg) for s in SCENARIOS}


def evaluate_random(policy, cfg: Config, episodes: int, seed: int = EVAL_SEED, max_steps: int | None = None) -> dict:
    """``episodes`` random references (env k seeded ``seed + k``) in one vector env, flown
    to their end (or ``max_steps``); average RMS per episode over its rows."""
    envs = gym.make_vec(ENV_ID, episodes, vectorization_mode="vector_entry_point", scenario="random", **cfg.env_kwargs)
    obs, info = envs.reset(seed=seed)
    err2 = np.zeros((episodes, 3))
    length = np.zeros(episodes, int)
    alive = np.ones(episodes, bool)
    crashed = np.zeros(episodes, bool)
    k = 0
    while alive.any():
        err2[alive] += (info["state"][alive, :3] - info["reference"][alive]) ** 2
        length += alive
        obs, _, terminated, truncated, info = envs.step(policy(student_input(obs, info, cfg)))
        crashed |= alive & terminated
        alive &= ~(terminated | truncated)
        k += 1
        if max_steps is not None and k >= max_steps:
            break
    envs.close()
    rms = np.sqrt(err2 / length[:, None]).mean(axis=1)
    ok = ~crashed
    return {
        "rms": rms,
        "crashed": crashed,
        "crash_rate": float(crashed.mean()),
        "rms_mean": float(rms[ok].mean()) if ok.any() else float("nan"),
        "rms_median": float(np.median(rms[ok])) if ok.any() else float("nan"),
    }


def time_one_obs(policy, obs: np.ndarray, calls: int = 20000) -> dict:
    """Per-call wall time of ``policy(obs)`` for one observation (s)."""
    for _ in range(1000):
        policy(obs)
    ts = np.empty(calls)
    clock = time.perf_counter_ns
    for k in range(calls):
        t0 = clock()
        policy(obs)
        ts[k] = clock() - t0
    ts *= 1e-9
    return {"mean_s": float(ts.mean()), "median_s": float(np.median(ts))}


def time_native_batch(policy: rotorgym.policies.MlpPolicy, obs: np.ndarray, batch: int = 1024, calls: int = 200) -> dict:
    """Wall time of one native forward over ``batch`` observations (rows on every core), per observation."""
    x = np.repeat(obs[None], batch, 0)
    for _ in range(10):
        policy(x)
    t0 = time.perf_counter()
    for _ in range(calls):
        policy(x)
    per_call = (time.perf_counter() - t0) / calls
    return {"batch": batch, "per_call_s": per_call, "per_obs_s": per_call / batch}


@torch.no_grad()
def time_torch_batch(student: Student, obs: np.ndarray, batch: int = 1024, calls: int = 200) -> dict:
    """Wall time of one batched torch forward over ``batch`` observations, per observation."""
    x = torch.from_numpy(np.repeat(obs[None], batch, 0))
    for _ in range(10):
        student(x)
    t0 = time.perf_counter()
    for _ in range(calls):
        student(x).clamp(-1.0, 1.0).numpy()
    per_call = (time.perf_counter() - t0) / calls
    return {"batch": batch, "per_call_s": per_call, "per_obs_s": per_call / batch}


def time_expert_call(scenario: str = "smooth", steps: int = 1000, cfg: Config | None = None) -> dict:
    """Wall time of one single-env ``rotorgym.experts.make(cfg.expert, env)`` call per step
    from Python (the teacher's like-for-like figure with the student's numpy call), on the
    run's plant and with the run's expert options."""
    cfg = cfg or Config()
    env = gym.make(ENV_ID, scenario=scenario, **cfg.env_kwargs)
    expert = rotorgym.experts.make(cfg.expert, env, **cfg.expert_options)
    obs, info = env.reset(seed=0)
    ts = []
    for _ in range(steps):
        t0 = time.perf_counter_ns()
        a = expert(obs, info)
        ts.append(time.perf_counter_ns() - t0)
        obs, _, te, tr, info = env.step(a)
        if te or tr:
            break
    env.close()
    ts = np.array(ts) * 1e-9
    return {"mean_s": float(ts.mean()), "median_s": float(np.median(ts))}


# ----------------------------------------------------------------------------- output


def save_student(student: Student, cfg: Config, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"state_dict": student.state_dict(), "hidden": list(cfg.hidden), "obs_clip": cfg.obs_clip,
                "in_dim": student.in_dim, "config": asdict(cfg)}, path)


def load_student(path: Path) -> Student:
    blob = torch.load(path, weights_only=False)
    student = Student(tuple(blob["hidden"]), blob["obs_clip"], blob.get("in_dim", OBS_DIM))
    student.load_state_dict(blob["state_dict"])
    return student


def write_csv(rows: list[dict], path: Path) -> None:
    keys = list(dict.fromkeys(k for r in rows for k in r))
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


def plot_paths(student_runs: dict, teacher_runs: dict, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 4, figsize=(15, 7))
    for j, s in enumerate(SCENARIOS):
        st, te = student_runs[s], teacher_runs[s]
        for i, (a, b, la, lb) in enumerate(((0, 1, "x (m)", "y (m)"), (0, 2, "x (m)", "altitude -z (m)"))):
            ax = axes[i, j]
            sign = -1.0 if b == 2 else 1.0
            ax.plot(te["reference"][:, a], sign * te["reference"][:, b], "k--", lw=1.0, label="reference")
            ax.plot(te["state"][:, a], sign * te["state"][:, b], "-", color="C0", lw=1.0,
                    label=f"NMPC teacher ({te['rms'] * 100:.2f} cm)")
            ax.plot(st["state"][:, a], sign * st["state"][:, b], "-", color="C3", lw=1.0, alpha=0.8,
                    label=f"student ({st['rms'] * 100:.2f} cm{', crashed' if st['crashed'] else ''})")
            ax.set_xlabel(la)
            ax.set_ylabel(lb)
            ax.grid(alpha=0.3)
            ax.set_aspect("equal", adjustable="datalim")
            if i == 0:
                ax.set_title(s)
                ax.legend(fontsize=7, loc="best")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def final_report(res: Result, out: Path | None) -> tuple[dict, dict, dict]:
    """Everything the README needs, measured now: student and teacher on the thesis
    scenarios and on held-out random references, and the timings."""
    cfg = res.cfg
    policy = native_policy(res.student)
    student_runs = evaluate_scenarios(policy, cfg)
    teacher_runs = {}
    solve = []
    for s in SCENARIOS:
        ro = rotorgym.rollout(s, cfg.expert, 0, controller_options=cfg.expert_options, **cfg.env_kwargs)
        teacher_runs[s] = {"state": ro.state, "reference": ro.reference, "rms": ro.average_rms,
                           "crashed": bool(ro.terminated)}
        solve.append(ro.solve_time)
    solve = np.concatenate(solve)
    rnd = evaluate_random(policy, cfg, cfg.eval_random_final)
    seeds = [EVAL_SEED + k for k in range(cfg.eval_random_final)]
    tb = rotorgym.rollout_batch("random", cfg.expert, seeds, controller_options=cfg.expert_options, **cfg.env_kwargs)
    t_rms, t_crash = tb.average_rms, tb.terminated.astype(bool)
    both = ~rnd["crashed"] & ~t_crash
    obs0 = student_input(*gym.make(ENV_ID, scenario="smooth", **cfg.env_kwargs).reset(seed=0), cfg)
    native_time = time_one_obs(policy, obs0)
    np_time = time_one_obs(numpy_policy(res.student), obs0)
    native_batch = time_native_batch(policy, obs0)
    torch_time = time_torch_batch(res.student, obs0)
    expert_call = time_expert_call(cfg=cfg)
    report = {
        "config": asdict(cfg),
        "scenarios": {
            s: {
                "student_rms_m": student_runs[s]["rms"],
                "teacher_rms_m": teacher_runs[s]["rms"],
                "ratio": student_runs[s]["rms"] / teacher_runs[s]["rms"],
                "student_crashed": student_runs[s]["crashed"],
                "teacher_crashed": teacher_runs[s]["crashed"],
            }
            for s in SCENARIOS
        },
        "scenario_crash_rate": float(np.mean([student_runs[s]["crashed"] for s in SCENARIOS])),
        "random": {
            "episodes": cfg.eval_random_final,
            "seeds": f"{seeds[0]}-{seeds[-1]}",
            "student_crash_rate": rnd["crash_rate"],
            "teacher_crash_rate": float(t_crash.mean()),
            "student_rms_mean_m": rnd["rms_mean"],
            "student_rms_median_m": rnd["rms_median"],
            "teacher_rms_mean_m": float(t_rms[~t_crash].mean()) if (~t_crash).any() else float("nan"),
            "teacher_rms_median_m": float(np.median(t_rms[~t_crash])) if (~t_crash).any() else float("nan"),
            "both_flew": int(both.sum()),
            "student_rms_mean_both_m": float(rnd["rms"][both].mean()) if both.any() else float("nan"),
            "teacher_rms_mean_both_m": float(t_rms[both].mean()) if both.any() else float("nan"),
            "student_crashed_seeds": [seeds[k] for k in np.flatnonzero(rnd["crashed"])],
            "teacher_crashed_seeds": [seeds[k] for k in np.flatnonzero(t_crash)],
        },
        "timing": {
            "student_native_one_obs_mean_s": native_time["mean_s"],
            "student_native_one_obs_median_s": native_time["median_s"],
            "student_numpy_one_obs_mean_s": np_time["mean_s"],
            "student_numpy_one_obs_median_s": np_time["median_s"],
            "student_native_batch": native_batch,
            "student_torch_batch": torch_time,
            "teacher_solve_mean_s": float(solve.mean()),
            "teacher_solve_median_s": float(np.median(solve)),
            "teacher_python_call_mean_s": expert_call["mean_s"],
            "teacher_python_call_median_s": expert_call["median_s"],
            "speedup_mean": float(solve.mean() / native_time["mean_s"]),
            "speedup_median": float(np.median(solve) / native_time["median_s"]),
            "speedup_python_call_median": float(expert_call["median_s"] / native_time["median_s"]),
            "speedup_numpy_median": float(np.median(solve) / np_time["median_s"]),
            "speedup_native_batch_vs_solve_median": float(np.median(solve) / native_batch["per_obs_s"]),
        },
        "training": {
            "wall_s": res.wall_s,
            "collect_s": res.collect_s,
            "fit_s": res.fit_s,
            "expert_s": sum(r["expert_s"] for r in res.rows),
            "eval_during_training_s": res.eval_s,
            "samples": res.rows[-1]["samples"],
            "parameters": sum(p.numel() for p in res.student.parameters()),
        },
        "rounds": res.rows,
        "student_file": str(out) if out else None,
    }
    return report, student_runs, teacher_runs


def describe_report(rep: dict) -> str:
    lines = ["scenario  student (cm)  teacher (cm)  ratio  crashed"]
    for s in SCENARIOS:
        d = rep["scenarios"][s]
        lines.append(f"{s:8s}  {d['student_rms_m'] * 100:12.2f}  {d['teacher_rms_m'] * 100:12.2f}  {d['ratio']:5.2f}  "
                     f"{d['student_crashed']}")
    r = rep["random"]
    lines.append(f"held-out random ({r['episodes']} refs, seeds {r['seeds']}): student crash rate {r['student_crash_rate']:.2f} "
                 f"(teacher {r['teacher_crash_rate']:.2f}); RMS mean {r['student_rms_mean_m'] * 100:.2f} cm "
                 f"(teacher {r['teacher_rms_mean_m'] * 100:.2f}), median {r['student_rms_median_m'] * 100:.2f} cm "
                 f"(teacher {r['teacher_rms_median_m'] * 100:.2f}); on the {r['both_flew']} both flew: "
                 f"{r['student_rms_mean_both_m'] * 100:.2f} vs {r['teacher_rms_mean_both_m'] * 100:.2f} cm")
    t = rep["timing"]
    lines.append(f"student native forward (1 obs): mean {t['student_native_one_obs_mean_s'] * 1e6:.1f} us, "
                 f"median {t['student_native_one_obs_median_s'] * 1e6:.1f} us; numpy: median "
                 f"{t['student_numpy_one_obs_median_s'] * 1e6:.1f} us; native batch of "
                 f"{t['student_native_batch']['batch']}: {t['student_native_batch']['per_obs_s'] * 1e6:.2f} us/obs; torch batch: "
                 f"{t['student_torch_batch']['per_obs_s'] * 1e6:.2f} us/obs")
    lines.append(f"teacher NMPC solve per step: mean {t['teacher_solve_mean_s'] * 1e6:.0f} us, median "
                 f"{t['teacher_solve_median_s'] * 1e6:.0f} us; Python call: mean {t['teacher_python_call_mean_s'] * 1e6:.0f} us, "
                 f"median {t['teacher_python_call_median_s'] * 1e6:.0f} us")
    lines.append(f"speed-up: {t['speedup_mean']:.0f}x (means), {t['speedup_median']:.0f}x (medians), "
                 f"{t['speedup_python_call_median']:.0f}x (medians, Python call vs Python call), "
                 f"{t['speedup_native_batch_vs_solve_median']:.0f}x (native batch per obs vs solve median)")
    tr = rep["training"]
    lines.append(f"training wall {tr['wall_s']:.1f} s (collect {tr['collect_s']:.1f} s, fit {tr['fit_s']:.1f} s, "
                 f"evaluation between rounds {tr['eval_during_training_s']:.1f} s), {tr['samples']:,} samples")
    return "\n".join(lines)


def describe_reference(kwargs: dict) -> str:
    """The training envelope's keywords in words."""
    units = {"random_max_speed": "m/s", "random_max_accel": "m/s²", "random_max_frequency": "rad/s"}
    return ", ".join(f"`{k}={v:g}` {units.get(k, '')}".strip() for k, v in kwargs.items()) or "the default"


def describe_plant(env_kwargs: dict, expert_options: dict) -> str:
    """The plant and the teacher's options in words (empty for the thesis plant)."""
    parts = [f"`{k}={v!r}`" for k, v in env_kwargs.items()]
    parts += [f"teacher option `{k}={v!r}`" for k, v in expert_options.items()]
    return ", ".join(parts)


def write_markdown(rep: dict, path: Path, command: str, plot: Path | None, csv_path: Path | None = None) -> None:
    """The README material: the figures of ``rep``, with the command that made them."""
    cfg, tr, t, r = rep["config"], rep["training"], rep["timing"], rep["random"]
    hidden = " -> ".join(str(h) for h in [OBS_DIM + (ROTOR_DIM if cfg.get("rotor_input") else 0), *cfg["hidden"], ACT_DIM])
    plant = describe_plant(cfg["env_kwargs"], cfg["expert_options"])
    rollout_kw = "".join(f", {k}={v!r}" for k, v in cfg["env_kwargs"].items())
    if cfg["expert_options"]:
        rollout_kw += f", controller_options={cfg['expert_options']!r}"
    load = [row["load_average"] for row in rep["rounds"] if "load_average" in row]
    out = [
        "## Distilling the NMPC into an MLP (behaviour cloning + DAgger)" + (f" on {plant}" if plant else ""),
        "",
        f"`examples/distill.py` trains a {hidden} tanh MLP ({tr['parameters']:,} parameters) to imitate the "
        f"`{cfg['expert']}` teacher on `rotorgym/Track-v0` with `scenario=\"random\"` only: one behaviour-cloning "
        f"round (the teacher flies) and {cfg['dagger_iters']} DAgger iterations (each env and step applies the "
        f"teacher's action with probability {cfg['beta0']}^i, the student's otherwise; the batched expert labels "
        f"every visited state), {cfg['num_envs']} envs x {cfg['steps']} steps per round, "
        + ("the student's inputs being the observation and the four rotor speeds (`info[\"rotor_speed\"]`, krad/s), "
           if cfg.get("rotor_input") else "")
        + f"{tr['samples']:,} labelled states in all. Half the envs fly default `random` references and half "
        f"wider ones ({describe_reference(cfg['train_references'][-1])}); in each half, "
        f"{cfg['perturbed_fraction'] * 100:.0f} % start off the reference's start (up to "
        f"{', '.join(f'{v:g}' for v in START_BOUND[::3])} in m, rad, m/s, rad/s), and every applied action "
        f"carries Gaussian noise of std {cfg['action_noise']:g} (in the normalized action). Evaluated on the "
        f"thesis scenarios (seed 0) and on {r['episodes']} held-out random references (seeds {r['seeds']}; "
        f"training seeds start at {TRAIN_SEED:,}); the teacher is flown in the same run "
        f"(`rotorgym.rollout(scenario, \"{cfg['expert']}\", 0{rollout_kw})`, `rotorgym.rollout_batch` for the random ones).",
        "",
        "| scenario | student average RMS (cm) | NMPC teacher (cm) | student / teacher | student crashed |",
        "|---|---:|---:|---:|---|",
    ]
    for s in SCENARIOS:
        d = rep["scenarios"][s]
        out.append(f"| {s} | {d['student_rms_m'] * 100:.2f} | {d['teacher_rms_m'] * 100:.2f} | {d['ratio']:.2f} | "
                   f"{'yes' if d['student_crashed'] else 'no'} |")
    out.append(
        f"| random, held out ({r['episodes']}) | {r['student_rms_mean_m'] * 100:.2f} (median "
        f"{r['student_rms_median_m'] * 100:.2f}) | {r['teacher_rms_mean_m'] * 100:.2f} (median "
        f"{r['teacher_rms_median_m'] * 100:.2f}) | | {r['student_crash_rate'] * 100:.0f} % "
        f"(teacher {r['teacher_crash_rate'] * 100:.0f} %) |"
    )
    out += [
        "",
        f"Crash rate on the thesis scenarios: {rep['scenario_crash_rate'] * 100:.0f} %. Held-out random RMS is the "
        f"mean over the episodes that did not crash; on the {r['both_flew']} references both flew to the end: "
        f"student {r['student_rms_mean_both_m'] * 100:.2f} cm, teacher {r['teacher_rms_mean_both_m'] * 100:.2f} cm. "
        f"Student crashed on seeds {r['student_crashed_seeds'] or 'none'}, teacher on {r['teacher_crashed_seeds'] or 'none'}.",
        "",
        "| per step | mean | median |",
        "|---|---:|---:|",
        f"| student, `rotorgym.policies.MlpPolicy` on one observation (Python call) | "
        f"{t['student_native_one_obs_mean_s'] * 1e6:.1f} us | {t['student_native_one_obs_median_s'] * 1e6:.1f} us |",
        f"| student, numpy forward of one observation (Python call) | {t['student_numpy_one_obs_mean_s'] * 1e6:.1f} us | "
        f"{t['student_numpy_one_obs_median_s'] * 1e6:.1f} us |",
        f"| student, `MlpPolicy` on a batch of {t['student_native_batch']['batch']}, per observation | "
        f"{t['student_native_batch']['per_obs_s'] * 1e6:.2f} us | |",
        f"| student, torch forward of a batch of {t['student_torch_batch']['batch']}, per observation | "
        f"{t['student_torch_batch']['per_obs_s'] * 1e6:.2f} us | |",
        f"| NMPC teacher, solve time inside Rust (`rollout(...).solve_time`, 4 thesis scenarios) | "
        f"{t['teacher_solve_mean_s'] * 1e6:.0f} us | {t['teacher_solve_median_s'] * 1e6:.0f} us |",
        f"| NMPC teacher, one single-env expert call from Python (smooth) | {t['teacher_python_call_mean_s'] * 1e6:.0f} us | "
        f"{t['teacher_python_call_median_s'] * 1e6:.0f} us |",
        "",
        f"Speed-up of the student's `MlpPolicy` call over the NMPC solve: {t['speedup_mean']:.0f}x on the means, "
        f"{t['speedup_median']:.0f}x on the medians ({t['speedup_python_call_median']:.0f}x against the teacher's own "
        f"Python call; the numpy forward: {t['speedup_numpy_median']:.0f}x on the medians); batched, "
        f"{t['speedup_native_batch_vs_solve_median']:.0f}x against the solve median.",
        "",
        f"Training wall time: {tr['wall_s']:.0f} s ({tr['collect_s']:.0f} s flying and labelling, of which "
        f"{tr.get('expert_s', float('nan')):.0f} s inside the batched expert; {tr['fit_s']:.0f} s fitting; "
        f"{tr['eval_during_training_s']:.0f} s evaluating between rounds), one torch thread, on a "
        f"{os.cpu_count()}-core machine shared with other work"
        + (f", 1-minute load average {min(load):.1f}-{max(load):.1f} at the rounds' ends" if load else "")
        + " (timings are from that machine and vary with its load).",
        "",
        f"Per round (`{csv_path or 'docs/distill_rounds.csv'}`):",
        "",
        "| round | beta | samples | teacher-labelled MSE on the new states before fitting | thesis RMS smooth / helix / lines / spiral (cm) | held-out random RMS (cm) |",
        "|---|---:|---:|---:|---|---:|",
    ]
    for row in rep["rounds"]:
        per = " / ".join(f"{row[f'rms_{s}_m'] * 100:.2f}" for s in SCENARIOS) if "rms_smooth_m" in row else ""
        if row.get("scenario_crashes"):
            per += f" ({row['scenario_crashes']} crashed)"
        rr = ""
        if "random_rms_mean_m" in row:
            rate = row.get("random_crash_rate", 0.0)
            rr = ("all crashed" if rate >= 1.0 else f"{row['random_rms_mean_m'] * 100:.2f}"
                  + (f" ({rate * 100:.0f} % crashed)" if rate > 0.0 else ""))
        out.append(f"| {row['round']} ({row['kind']}) | {row['beta']:.3g} | {row['samples']:,} | {row['mse_new_before']:.2e} | {per} | {rr} |")
    out += ["", f"Command (`{rep['wall_command_s']:.0f} s` wall for the whole command, evaluation and plot included):", "",
            "```", command, "```", ""]
    if plot is not None:
        out += [f"![student against teacher paths]({plot.name})", ""]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(out))


def config_from_args(args: argparse.Namespace) -> Config:
    overrides = dict(QUICK) if args.quick else {}
    if args.airframe == "cf2x" and not args.quick:
        overrides.update(CF2X_RECIPE)
    for name in ("num_envs", "dagger_iters", "steps", "bc_updates", "dagger_updates", "perturbed_fraction", "beta0"):
        v = getattr(args, name)
        if v is not None:
            overrides[name] = v
    if args.hidden is not None:
        overrides["hidden"] = tuple(args.hidden)
    plant = {k: v for k, v in (("airframe", args.airframe), ("action_mode", args.action_mode)) if v is not None}
    if plant:
        overrides["env_kwargs"] = plant
    if args.qp_solver is not None:
        overrides["expert_options"] = {"qp_solver": args.qp_solver}
    if args.rotor_input is not None:
        overrides["rotor_input"] = args.rotor_input
    return Config(seed=args.seed, **overrides)


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="a small configuration for a smoke test")
    parser.add_argument("--num-envs", type=int, default=None)
    parser.add_argument("--dagger-iters", type=int, default=None)
    parser.add_argument("--steps", type=int, default=None, help="steps per round")
    parser.add_argument("--bc-updates", type=int, default=None)
    parser.add_argument("--dagger-updates", type=int, default=None)
    parser.add_argument("--hidden", type=int, nargs="+", default=None)
    parser.add_argument("--perturbed-fraction", type=float, default=None)
    parser.add_argument("--beta0", type=float, default=None)
    parser.add_argument("--out", type=Path, default=Path("distill_student.pt"))
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--csv", type=Path, default=None)
    parser.add_argument("--plot", type=Path, default=None)
    parser.add_argument("--md", type=Path, default=None, help="README material (markdown)")
    parser.add_argument("--airframe", default=None, help="airframe preset of every env (thesis, the default, or cf2x)")
    parser.add_argument("--action-mode", choices=("motor", "ctbr", "attitude"), default=None,
                        help="action mode of every env (default motor); the teacher acts in it")
    parser.add_argument("--rotor-input", action=argparse.BooleanOptionalAction, default=None,
                        help="give the student the rotor speeds (info['rotor_speed']) beside the observation "
                             "(default: on with --airframe cf2x, see CF2X_RECIPE)")
    parser.add_argument("--qp-solver", choices=("clarabel", "active_set"), default=None,
                        help="the teacher's QP solver (expert option qp_solver) for its labels and its "
                             "evaluation rollouts (default: the expert's, clarabel; active_set with --airframe cf2x)")
    return parser


def main() -> None:
    args = make_parser().parse_args()
    command_start = time.perf_counter()
    cfg = config_from_args(args)
    print(f"{ENV_ID} scenario=random {cfg.env_kwargs or ''}, teacher {cfg.expert} {cfg.expert_options or ''}: {cfg.num_envs} envs x {cfg.steps} steps per round, "
          f"BC + {cfg.dagger_iters} DAgger iterations (beta0 {cfg.beta0}), MLP {cfg.hidden}{' + rotor-speed inputs' if cfg.rotor_input else ''}, "
          f"{cfg.threads} torch thread(s); seed {cfg.seed}", flush=True)
    load_before = os.getloadavg()
    res = train(cfg, log=lambda s: print(s, flush=True))
    load_after_training = os.getloadavg()
    save_student(res.student, cfg, args.out)
    print(f"trained in {res.wall_s:.1f} s; student saved to {args.out}", flush=True)
    rep, student_runs, teacher_runs = final_report(res, args.out)
    print(describe_report(rep))
    rep["wall_command_s"] = time.perf_counter() - command_start
    rep["machine"] = {"cpu_count": os.cpu_count(), "load_average_1_5_15_before": list(load_before),
                      "load_average_1_5_15_after_training": list(load_after_training),
                      "load_average_1_5_15_at_end": list(os.getloadavg())}
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(rep, indent=2, default=float) + "\n")
    if args.csv:
        write_csv(res.rows, args.csv)
    if args.plot:
        plant = " ".join(f"{k}={v}" for k, v in {**cfg.env_kwargs, **cfg.expert_options}.items())
        title = (f"examples/distill.py{' ' + plant if plant else ''}: NMPC teacher vs MLP student {cfg.hidden} (BC + {cfg.dagger_iters} DAgger "
                 f"iterations on random references, {rep['training']['samples']:,} samples, seed {cfg.seed}); "
                 f"reference dashed")
        plot_paths(student_runs, teacher_runs, args.plot, title)
    if args.md:
        import shlex
        import sys

        command = "python " + " ".join(shlex.quote(a) for a in sys.argv)
        write_markdown(rep, args.md, command, args.plot, args.csv)


if __name__ == "__main__":
    main()
