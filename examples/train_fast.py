"""PPO in plain PyTorch on rotorgym's native vector env: Hover-v0 in seconds, Track-v0 in a minute.

    pip install -e '.[examples]' torch        # matplotlib draws the plot
    python examples/train_fast.py --task hover --seed 0 \
        --csv docs/train_fast_hover.csv --plot docs/train_fast_hover.png
    python examples/train_fast.py --task track --seed 0 --no-stop --max-steps 12000000 \
        --csv docs/train_fast_track.csv --plot docs/train_fast_track.png
    python examples/train_fast.py --task hover --seed 0 --airframe cf2x --action-mode ctbr --randomize \
        --csv docs/train_fast_hover_cf2x_ctbr.csv --plot docs/train_fast_hover_cf2x_ctbr.png

``--airframe``, ``--action-mode`` and ``--randomize [H]`` (mass, inertia and f_max drawn from
nominal x (1 + U(-H, H)) at every reset, H = 0.2 by default) set the plant of the training
and of the evaluation envs alike (each evaluation episode draws its own plant too).

One compact PPO (clipped surrogate, GAE(0.95), gamma 0.99, a Gaussian policy with a
state-independent log-std whose samples are clipped to the action box, separate 64x64 tanh
actor and critic with orthogonal init) over
``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``: the quadrotors step
inside Rust, in parallel, while the policy sees one (N, 34) batch per step. Each update
collects N envs x 128 steps, then takes 5 epochs of minibatches of 2048 with Adam
(learning rate 3e-3, annealed linearly), gradient clipping at 0.5, advantage
normalization per minibatch and a running mean/std normalization of the observations.
One torch thread: the env steps on every core in Rust, and a second torch thread
contending with it made a run several times slower on two cores.

The vector env autoresets in Gymnasium's next-step mode: the step that ends an episode
returns its true final observation, and the following step ignores the action and returns
the reset observation with reward 0. That following step is therefore no transition; it is
masked out of the loss, and its value, V(final observation), is exactly the bootstrap a
truncated episode needs (terminated episodes are not bootstrapped).

Tasks and stopping criteria (evaluated every few updates with the deterministic, mean
action, on episodes never used in training):

- ``hover``: ``rotorgym/Hover-v0``, N = 128. 20 episodes on seeds 10000-10019 (those of
  examples/train_ppo.py); criterion: crash rate 0 and median final position error
  (‖p − p_ref‖ at the episode's last step, as in examples/train_ppo.py) at most 5 cm. A
  confirmation on 100 further seeds (20000-20099) is printed at the end.
- ``track``: ``rotorgym/Track-v0`` trained on ``scenario="random"`` only, N = 256;
  evaluated on the four thesis scenarios ``smooth``, ``helix``, ``lines``, ``spiral``,
  each flown once to its end and scored by its average position RMS
  (``rotorgym.Rollout.average_rms`` over the rows ``rotorgym.rollout`` records, the figure
  of the tracking table in docs/results-tracking.md). Criterion: no crash and every scenario at most 10 cm.
  A confirmation on 100 random references never trained on is printed at the end.
  The thesis scenarios start harder than any random reference (``lines`` jumps to
  0.8 m/s at t = 0 and turns sharp corners; ``smooth`` and ``helix`` ask for more initial
  acceleration), so training on random references alone learns a policy that tracks them
  to 1 cm and crashes on those. Three things make it robust: all envs restart together
  every 1000 steps (the random episode's length) from starts perturbed off the reference
  (up to 0.5 m, 1 m/s, 0.3 rad, 1 rad/s; ``perturbed_starts``), the rate penalty's
  weight is raised from 0.1 to 0.3 (``reward_rates``, training only), and the policy's
  std stays at least 0.1.

Training stops when the criterion is met (unless ``--no-stop``), at ``--budget-seconds`` of
wall time (60 s hover, 600 s track), or at ``--max-steps`` env steps, and says which. The
learning-rate schedule and the evaluation points depend on env steps and updates only,
never on the wall clock, so with a fixed torch thread count a run is a pure function of its
seed: the same seed gives the same parameters, bit for bit. The wall clock starts when
``train`` does (after the imports).
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from torch import nn

import rotorgym

HOVER_EVAL_SEED = 10_000
HOVER_CONFIRM_SEED = 20_000
TRACK_SCENARIOS = ("smooth", "helix", "lines", "spiral")
#: Training envs are seeded from here on, far above every evaluation seed: the k-th reset of
#: all envs of run seed s seeds env i with TRAIN_SEED + (100000 s + k) num_envs + i.
TRAIN_SEED = 1_000_000


@dataclass
class Config:
    """Hyper-parameters. ``TASKS`` holds each task's values; the test overrides a few."""

    task: str = "hover"
    seed: int = 0
    env_kwargs: dict = field(default_factory=dict)
    num_envs: int = 128
    rollout_steps: int = 128
    epochs: int = 5
    minibatches: int = 8
    lr: float = 3e-3
    #: The learning rate falls linearly to ``lr * lr_end`` over ``schedule_steps`` env steps.
    lr_end: float = 0.0
    schedule_steps: int = 4_000_000
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip: float = 0.2
    vf_coef: float = 0.5
    ent_coef: float = 0.0
    max_grad_norm: float = 0.5
    init_log_std: float = -0.5
    #: Lower bound of the policy's std (0: none). Keeps exploring, and so keeps meeting
    #: disturbances, after the policy has learned the task.
    min_std: float = 0.0
    hidden: int = 64
    reward_scale: float = 0.1
    obs_clip: float = 10.0
    eval_every: int = 2
    eval_episodes: int = 20
    max_steps: int = 10_000_000
    threads: int = 1
    #: Every ``sync_reset_every`` steps all envs are reset together (0: never; Track-v0's
    #: random episodes last 1000 steps), from starts perturbed by ``start_perturbation``
    #: (see ``perturbed_starts``).
    sync_reset_every: int = 0
    start_perturbation: float = 0.0


TASKS: dict[str, dict] = {
    "hover": dict(),
    "track": dict(
        env_kwargs={"scenario": "random", "reward_rates": 0.3},
        sync_reset_every=1000,
        start_perturbation=1.0,
        min_std=0.1,
        num_envs=256,
        minibatches=16,
        schedule_steps=30_000_000,
        max_steps=100_000_000,
        eval_every=10,
    ),
}


def make_config(task: str, **overrides) -> Config:
    if task not in TASKS:
        raise ValueError(f"task must be one of {sorted(TASKS)}, got {task!r}")
    return Config(**{"task": task, **TASKS[task], **overrides})


def plant_kwargs(airframe: str | None = None, action_mode: str | None = None, randomize: float | None = None) -> dict:
    """Environment keywords of ``--airframe``, ``--action-mode`` and ``--randomize H`` (mass,
    inertia and f_max each drawn from nominal x (1 + U(-H, H)) at every reset)."""
    out: dict = {}
    if airframe is not None:
        out["airframe"] = airframe
    if action_mode is not None:
        out["action_mode"] = action_mode
    if randomize is not None:
        if not 0.0 <= randomize < 1.0:
            raise ValueError(f"randomize must be in [0, 1), got {randomize}")
        out["randomize"] = {"mass": randomize, "inertia": randomize, "f_max": randomize}
    return out


def env_id(task: str) -> str:
    return "rotorgym/Hover-v0" if task == "hover" else "rotorgym/Track-v0"


def eval_kwargs(cfg: Config) -> dict:
    """The training env's plant keywords, without the scenario or reward shaping: the
    evaluation flies the task as registered."""
    return {k: v for k, v in cfg.env_kwargs.items() if k != "scenario" and not k.startswith("reward_")}


# ----------------------------------------------------------------------------- model


class RunningNorm(nn.Module):
    """Running mean and variance of observations (parallel Welford), applied with a clip."""

    def __init__(self, dim: int, clip: float) -> None:
        super().__init__()
        self.clip = clip
        self.register_buffer("mean", torch.zeros(dim, dtype=torch.float64))
        self.register_buffer("var", torch.ones(dim, dtype=torch.float64))
        self.register_buffer("count", torch.tensor(1e-4, dtype=torch.float64))

    def update(self, x: torch.Tensor) -> None:
        x = x.double()
        n = x.shape[0]
        mean, var = x.mean(0), x.var(0, unbiased=False)
        delta = mean - self.mean
        total = self.count + n
        self.mean += delta * n / total
        self.var = (self.var * self.count + var * n + delta**2 * self.count * n / total) / total
        self.count = total

    def std(self) -> torch.Tensor:
        return torch.sqrt(self.var + 1e-8).float()

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        z = (x - self.mean.float()) / self.std()
        return z.clamp(-self.clip, self.clip)


def mlp(sizes: list[int], out_gain: float) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
        lin = nn.Linear(a, b)
        last = i == len(sizes) - 2
        nn.init.orthogonal_(lin.weight, out_gain if last else math.sqrt(2.0))
        nn.init.zeros_(lin.bias)
        layers.append(lin)
        if not last:
            layers.append(nn.Tanh())
    return nn.Sequential(*layers)


class Agent(nn.Module):
    """Gaussian actor with a state-independent log-std, and a separate critic."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: Config) -> None:
        super().__init__()
        h = cfg.hidden
        self.norm = RunningNorm(obs_dim, cfg.obs_clip)
        self.actor = mlp([obs_dim, h, h, act_dim], 0.01)
        self.critic = mlp([obs_dim, h, h, 1], 1.0)
        self.log_std = nn.Parameter(torch.full((act_dim,), cfg.init_log_std))
        self.min_log_std = math.log(cfg.min_std) if cfg.min_std > 0.0 else None

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        return self.critic(self.norm(obs)).squeeze(-1)

    def mean_action(self, obs: torch.Tensor) -> torch.Tensor:
        return self.actor(self.norm(obs))

    def dist(self, z: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.actor(z), self.policy_log_std().expand(z.shape[0], -1)

    def policy_log_std(self) -> torch.Tensor:
        if self.min_log_std is None:
            return self.log_std
        return self.log_std.clamp_min(self.min_log_std)


class Adam:
    """Adam (the update of ``torch.optim.Adam``), written out: constructing a torch
    optimizer imports torch._dynamo, about 2 s of a run that takes 10-20 s."""

    def __init__(self, params, lr: float, eps: float = 1e-5, betas: tuple[float, float] = (0.9, 0.999)) -> None:
        self.params = [p for p in params]
        self.lr, self.eps, self.betas, self.t = lr, eps, betas, 0
        self.m = [torch.zeros_like(p) for p in self.params]
        self.v = [torch.zeros_like(p) for p in self.params]

    def zero_grad(self) -> None:
        for p in self.params:
            p.grad = None

    @torch.no_grad()
    def step(self) -> None:
        self.t += 1
        b1, b2 = self.betas
        step_size = self.lr / (1.0 - b1**self.t)
        bc2_sqrt = math.sqrt(1.0 - b2**self.t)
        for p, m, v in zip(self.params, self.m, self.v):
            g = p.grad
            m.lerp_(g, 1.0 - b1)
            v.mul_(b2).addcmul_(g, g, value=1.0 - b2)
            p.addcdiv_(m, (v.sqrt() / bc2_sqrt).add_(self.eps), value=-step_size)


def clip_grad_norm(params: list[torch.Tensor], max_norm: float) -> None:
    grads = [p.grad for p in params]
    norm = torch.linalg.vector_norm(torch.stack([torch.linalg.vector_norm(g) for g in grads]))
    scale = (max_norm / (norm + 1e-6)).clamp(max=1.0)
    for g in grads:
        g.mul_(scale)


LOG_2PI = math.log(2.0 * math.pi)


def gaussian_logp(action: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor) -> torch.Tensor:
    return (-0.5 * ((action - mean) / log_std.exp()) ** 2 - log_std - 0.5 * LOG_2PI).sum(-1)


def ppo_loss(agent: Agent, cfg: Config, mb: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """Clipped-surrogate PPO loss of one minibatch of raw observations; the pieces are
    returned for logging."""
    z = agent.norm(mb["obs"])
    mean, log_std = agent.dist(z)
    logp = gaussian_logp(mb["act"], mean, log_std)
    ratio = torch.exp(logp - mb["logp"])
    adv = mb["adv"]
    adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    policy = -torch.min(ratio * adv, ratio.clamp(1.0 - cfg.clip, 1.0 + cfg.clip) * adv).mean()
    value = 0.5 * ((agent.critic(z).squeeze(-1) - mb["ret"]) ** 2).mean()
    entropy = (log_std + 0.5 * (1.0 + LOG_2PI)).sum(-1).mean()
    loss = policy + cfg.vf_coef * value - cfg.ent_coef * entropy
    with torch.no_grad():
        approx_kl = ((ratio - 1.0) - torch.log(ratio)).mean()
        clip_frac = ((ratio - 1.0).abs() > cfg.clip).float().mean()
    return loss, {"policy": policy, "value": value, "entropy": entropy, "approx_kl": approx_kl, "clip_frac": clip_frac}


def gae(
    rew: torch.Tensor,
    val: torch.Tensor,
    next_val: torch.Tensor,
    term: torch.Tensor,
    done: torch.Tensor,
    gamma: float,
    lam: float,
) -> torch.Tensor:
    """GAE over a (T, N) rollout. ``next_val[t]`` is V of the observation step t returned
    (under next-step autoreset, the final observation when the episode ended there). An
    episode that ended at step t (``done``) carries no advantage over to t + 1; only a
    terminated one loses its bootstrap value."""
    T = rew.shape[0]
    adv = torch.zeros_like(rew)
    last = torch.zeros_like(rew[0])
    for t in reversed(range(T)):
        delta = rew[t] + gamma * next_val[t] * (1.0 - term[t]) - val[t]
        last = delta + gamma * lam * (1.0 - done[t]) * last
        adv[t] = last
    return adv


def perturbed_starts(rng: np.random.Generator, n: int, scale: float) -> np.ndarray:
    """Track-v0 start states: the scenario's start at rest at (0, 0, -1), moved by
    ``scale`` x a per-env fraction U(0, 1) of a uniform draw within 0.5 m, 1 m/s (body
    velocity), 0.3 rad (each Euler angle) and 1 rad/s (body rates)."""
    bound = np.array([0.5] * 3 + [0.3] * 3 + [1.0] * 3 + [1.0] * 3)
    frac = rng.uniform(0.0, 1.0, (n, 1))
    s = scale * frac * rng.uniform(-1.0, 1.0, (n, 12)) * bound
    s[:, 2] -= 1.0
    return s


# ----------------------------------------------------------------------------- evaluation


def deterministic_policy(agent: Agent):
    """The mean action, clipped to the box, as a numpy function of a batch of observations
    (a snapshot of the current parameters; numpy costs far less per call than torch at the
    small batches of an evaluation)."""
    with torch.no_grad():
        mean = agent.norm.mean.float().numpy().copy()
        inv_std = (1.0 / agent.norm.std()).numpy().copy()
        layers = [(m.weight.numpy().T.copy(), m.bias.numpy().copy()) for m in agent.actor if isinstance(m, nn.Linear)]
    clip = agent.norm.clip

    def act(obs: np.ndarray) -> np.ndarray:
        z = np.clip((np.asarray(obs, np.float32) - mean) * inv_std, -clip, clip)
        for k, (w, b) in enumerate(layers):
            z = z @ w + b
            if k < len(layers) - 1:
                np.tanh(z, out=z)
        return np.clip(z, -1.0, 1.0)

    return act


def evaluate_hover(agent: Agent, cfg: Config, episodes: int, seed: int = HOVER_EVAL_SEED) -> dict:
    """``episodes`` deterministic Hover-v0 episodes on seeds ``seed + k`` (one vector env;
    env k equals a single env seeded ``seed + k``). Final error: ‖p − p_ref‖ at the last step."""
    policy = deterministic_policy(agent)
    envs = gym.make_vec(env_id("hover"), num_envs=episodes, vectorization_mode="vector_entry_point", **eval_kwargs(cfg))
    obs, _ = envs.reset(seed=seed)
    active = np.ones(episodes, bool)
    ret = np.zeros(episodes)
    crashed = np.zeros(episodes, bool)
    final_error = np.zeros(episodes)
    while active.any():
        obs, reward, terminated, truncated, info = envs.step(policy(obs))
        ret += np.where(active, reward, 0.0)
        ended = active & (terminated | truncated)
        crashed |= ended & terminated
        err = np.linalg.norm(info["state"][:, :3] - info["reference"], axis=1)
        final_error[ended] = err[ended]
        active &= ~ended
    envs.close()
    return {
        "eval_return": float(ret.mean()),
        "crash_rate": float(crashed.mean()),
        "median_final_error_m": float(np.median(final_error)),
    }


def evaluate_track(agent: Agent, cfg: Config) -> dict:
    """Each thesis scenario flown once, deterministically, to its end (or a crash); the
    recorded rows are the ones ``rotorgym.rollout`` records (state and reference at the
    start of every step), scored by ``rotorgym.Rollout.average_rms``."""
    policy = deterministic_policy(agent)
    kwargs = eval_kwargs(cfg)
    envs = [
        gym.make_vec(env_id("track"), num_envs=1, vectorization_mode="vector_entry_point", scenario=s, **kwargs)
        for s in TRACK_SCENARIOS
    ]
    rows = {s: {"t": [], "state": [], "reference": [], "thrust": [], "reward": []} for s in TRACK_SCENARIOS}
    obs = np.zeros((len(envs), rotorgym._native.OBS_DIM), np.float32)
    snap = []
    for k, env in enumerate(envs):
        o, info = env.reset(seed=0)
        obs[k] = o[0]
        snap.append(info)
    active = [True] * len(envs)
    result: dict[str, float] = {}
    crashes = 0
    while any(active):
        actions = policy(obs)
        for k, (s, env) in enumerate(zip(TRACK_SCENARIOS, envs)):
            if not active[k]:
                continue
            o, reward, terminated, truncated, info = env.step(actions[k : k + 1])
            r = rows[s]
            r["t"].append(snap[k]["t"][0])
            r["state"].append(snap[k]["state"][0])
            r["reference"].append(snap[k]["reference"][0])
            r["thrust"].append(info["thrust"][0])
            r["reward"].append(reward[0])
            obs[k], snap[k] = o[0], info
            if terminated[0] or truncated[0]:
                active[k] = False
                crashes += int(terminated[0])
                run = rotorgym.Rollout(
                    t=np.array(r["t"]),
                    state=np.array(r["state"]),
                    reference=np.array(r["reference"]),
                    thrust=np.array(r["thrust"]),
                    reward=np.array(r["reward"]),
                    solve_time=np.zeros(len(r["t"])),
                    final_state=info["state"][0].copy(),
                    terminated=bool(terminated[0]),
                    termination=None,
                    fallbacks=0,
                )
                result[f"rms_{s}_m"] = run.average_rms if not terminated[0] else float("nan")
    for env in envs:
        env.close()
    rms = [result[f"rms_{s}_m"] for s in TRACK_SCENARIOS]
    result["rms_mean_m"] = float(np.mean(rms))
    result["rms_max_m"] = float(np.max(rms))
    result["crash_rate"] = crashes / len(envs)
    return result


def evaluate_track_random(agent: Agent, cfg: Config, episodes: int, seed: int = HOVER_CONFIRM_SEED) -> dict:
    """``episodes`` deterministic ``scenario="random"`` episodes on references never drawn
    in training (env k seeded ``seed + k``), scored like the thesis scenarios."""
    policy = deterministic_policy(agent)
    envs = gym.make_vec(
        env_id("track"), num_envs=episodes, vectorization_mode="vector_entry_point", scenario="random", **eval_kwargs(cfg)
    )
    obs, info = envs.reset(seed=seed)
    states, refs = [info["state"]], [info["reference"]]
    alive = np.ones(episodes, bool)
    length = np.zeros(episodes, int)
    crashed = np.zeros(episodes, bool)
    while alive.any():
        obs, _, terminated, truncated, info = envs.step(policy(obs))
        length += alive
        crashed |= alive & terminated
        alive &= ~(terminated | truncated)
        states.append(info["state"])
        refs.append(info["reference"])
    envs.close()
    state, ref = np.stack(states), np.stack(refs)
    rms = []
    for k in range(episodes):
        n = length[k]  # rows: the state at the start of each of the episode's steps
        run = rotorgym.Rollout(
            t=np.arange(n) * 0.01,
            state=state[:n, k],
            reference=ref[:n, k],
            thrust=np.zeros((n, 4)),
            reward=np.zeros(n),
            solve_time=np.zeros(n),
            final_state=state[n, k],
            terminated=bool(crashed[k]),
            termination=None,
            fallbacks=0,
        )
        if not crashed[k]:
            rms.append(run.average_rms)
    return {
        "crash_rate": float(crashed.mean()),
        "rms_mean_m": float(np.mean(rms)) if rms else float("nan"),
        "rms_max_m": float(np.max(rms)) if rms else float("nan"),
    }


def evaluate(agent: Agent, cfg: Config) -> dict:
    return evaluate_hover(agent, cfg, cfg.eval_episodes) if cfg.task == "hover" else evaluate_track(agent, cfg)


def criterion_met(cfg: Config, ev: dict) -> bool:
    if cfg.task == "hover":
        return ev["crash_rate"] == 0.0 and ev["median_final_error_m"] <= 0.05
    return ev["crash_rate"] == 0.0 and ev["rms_max_m"] <= 0.10


def describe(cfg: Config, ev: dict) -> str:
    if cfg.task == "hover":
        return (
            f"crash rate {ev['crash_rate']:.2f}, median final error {ev['median_final_error_m'] * 100:.1f} cm, "
            f"eval return {ev['eval_return']:.0f}"
        )
    per = ", ".join(f"{s} {ev[f'rms_{s}_m'] * 100:.1f}" for s in TRACK_SCENARIOS)
    return f"crash rate {ev['crash_rate']:.2f}, average RMS (cm) {per}; mean {ev['rms_mean_m'] * 100:.1f}"


# ----------------------------------------------------------------------------- training


@dataclass
class Result:
    cfg: Config
    agent: Agent
    stop_reason: str
    env_steps: int
    wall_s: float
    rows: list[dict]
    final_eval: dict
    criterion_steps: int | None
    criterion_wall_s: float | None
    #: The loss pieces of the last minibatch (policy, value, entropy, approx_kl, clip_frac).
    losses: dict[str, float]


def train(
    cfg: Config,
    budget_seconds: float | None = None,
    stop_at_criterion: bool = True,
    evaluate_during: bool = True,
    log=print,
) -> Result:
    """Trains until the criterion, ``budget_seconds`` of wall time or ``cfg.max_steps``."""
    start = time.perf_counter()
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    gen = torch.Generator().manual_seed(cfg.seed)
    N, T = cfg.num_envs, cfg.rollout_steps
    envs = gym.make_vec(env_id(cfg.task), num_envs=N, vectorization_mode="vector_entry_point", **cfg.env_kwargs)
    obs_dim = envs.single_observation_space.shape[0]
    act_dim = envs.single_action_space.shape[0]
    agent = Agent(obs_dim, act_dim, cfg)
    opt = Adam(agent.parameters(), lr=cfg.lr, eps=1e-5)

    obs_buf = torch.zeros((T, N, obs_dim))
    act_buf = torch.zeros((T, N, act_dim))
    logp_buf = torch.zeros((T, N))
    rew_buf = torch.zeros((T, N))
    term_buf = torch.zeros((T, N))
    done_buf = torch.zeros((T, N))
    valid_buf = torch.zeros((T, N), dtype=torch.bool)
    val_buf = torch.zeros((T + 1, N))
    boot_buf = torch.zeros((T, N))
    boot_mask = torch.zeros((T, N), dtype=torch.bool)

    start_rng = np.random.default_rng(cfg.seed)
    resets = 0

    def reset_all() -> np.ndarray:
        nonlocal resets
        seed = TRAIN_SEED + (cfg.seed * 100_000 + resets) * N
        resets += 1
        options = None
        if cfg.start_perturbation > 0.0:
            options = {"initial_state": perturbed_starts(start_rng, N, cfg.start_perturbation)}
        return envs.reset(seed=seed, options=options)[0]

    obs_np = reset_all()
    since_reset = 0
    obs = torch.from_numpy(obs_np)
    agent.norm.update(obs)
    # Whether the current observation is a final one (its next step is an autoreset).
    prev_done = torch.zeros(N, dtype=torch.bool)
    ep_ret = np.zeros(N)
    # Returns of the last num_envs training episodes that ran to their end or crashed.
    finished: deque[float] = deque(maxlen=N)
    rows: list[dict] = []
    steps, update = 0, 0
    stop_reason = f"reached {cfg.max_steps:,} env steps"
    criterion_steps = criterion_wall = None
    last_eval: dict = {}
    spent = {"rollout_s": 0.0, "update_s": 0.0, "eval_s": 0.0}

    while True:
        # ---- rollout
        tick = time.perf_counter()
        boot_mask.zero_()
        with torch.inference_mode():
            for t in range(T):
                obs_buf[t] = obs
                valid_buf[t] = ~prev_done
                z = agent.norm(obs)
                mean = agent.actor(z)
                val_buf[t] = agent.critic(z).squeeze(-1)
                log_std = agent.policy_log_std()
                action = mean + log_std.exp() * torch.randn(mean.shape, generator=gen)
                act_buf[t] = action
                logp_buf[t] = gaussian_logp(action, mean, log_std)
                obs_np, reward, terminated, truncated, _ = envs.step(action.clamp(-1.0, 1.0).numpy())
                valid = ~prev_done.numpy()
                ep_ret += np.where(valid, reward, 0.0)
                ended = terminated | truncated
                for i in np.flatnonzero(ended):
                    finished.append(float(ep_ret[i]))
                ep_ret[ended] = 0.0
                rew_buf[t] = torch.from_numpy(reward.astype(np.float32)) * cfg.reward_scale
                term_buf[t] = torch.from_numpy(terminated.astype(np.float32))
                since_reset += 1
                if cfg.sync_reset_every and since_reset == cfg.sync_reset_every:
                    # Every episode ends here, truncated: those at their time limit and
                    # those that restarted after a crash (cut short). Bootstrap from the
                    # observation before the reset.
                    boot_buf[t] = agent.value(torch.from_numpy(obs_np))
                    boot_mask[t] = True
                    done_buf[t] = 1.0
                    ep_ret[:] = 0.0
                    obs_np = reset_all()
                    since_reset = 0
                    prev_done = torch.zeros(N, dtype=torch.bool)
                else:
                    done_buf[t] = torch.from_numpy(ended.astype(np.float32))
                    prev_done = torch.from_numpy(ended)
                obs = torch.from_numpy(obs_np)
            val_buf[T] = agent.value(obs)
            next_val = torch.where(boot_mask, boot_buf, val_buf[1:])
            adv = gae(rew_buf, val_buf[:T], next_val, term_buf, done_buf, cfg.gamma, cfg.gae_lambda)
            ret = adv + val_buf[:T]
        steps += N * T
        update += 1
        tock = time.perf_counter()
        spent["rollout_s"] += tock - tick

        # ---- update
        valid = valid_buf.flatten()
        batch = {
            "obs": obs_buf.flatten(0, 1)[valid],
            "act": act_buf.flatten(0, 1)[valid],
            "logp": logp_buf.flatten()[valid],
            "adv": adv.flatten()[valid],
            "ret": ret.flatten()[valid],
        }
        # The normalizer takes in the rollout before the update: the ratios then compare
        # the policy that acted with the policy as it will act, normalizer included.
        agent.norm.update(batch["obs"])
        frac = min(steps / cfg.schedule_steps, 1.0)
        opt.lr = cfg.lr * (1.0 - frac * (1.0 - cfg.lr_end))
        n = batch["obs"].shape[0]
        size = n // cfg.minibatches
        for _ in range(cfg.epochs):
            perm = torch.randperm(n, generator=gen)
            for k in range(cfg.minibatches):
                idx = perm[k * size : (k + 1) * size]
                loss, pieces = ppo_loss(agent, cfg, {key: v[idx] for key, v in batch.items()})
                opt.zero_grad()
                loss.backward()
                clip_grad_norm(opt.params, cfg.max_grad_norm)
                opt.step()

        tick = time.perf_counter()
        spent["update_s"] += tick - tock

        # ---- log and evaluate
        train_return = float(np.mean(finished)) if finished else float("nan")
        row = {
            "wall_s": time.perf_counter() - start,
            "env_steps": steps,
            "update": update,
            "train_return": train_return,
            "std": float(agent.policy_log_std().detach().exp().mean()),
            "approx_kl": float(pieces["approx_kl"]),
        }
        done = False
        if evaluate_during and update % cfg.eval_every == 0:
            last_eval = evaluate(agent, cfg)
            row.update(last_eval)
            row["wall_s"] = time.perf_counter() - start
            spent["eval_s"] += time.perf_counter() - tick
            log(f"[{row['wall_s']:6.1f} s] {steps:>10,} steps  train return {train_return:7.1f}  {describe(cfg, last_eval)}")
            if criterion_met(cfg, last_eval) and criterion_steps is None:
                criterion_steps, criterion_wall = steps, row["wall_s"]
                if stop_at_criterion:
                    stop_reason = "criterion met"
                    done = True
        row.update(spent)
        rows.append(row)
        if done:
            break
        if steps >= cfg.max_steps:
            break
        if budget_seconds is not None and time.perf_counter() - start >= budget_seconds:
            stop_reason = f"time budget of {budget_seconds:g} s reached"
            break
    envs.close()
    wall = time.perf_counter() - start
    if evaluate_during and "crash_rate" not in rows[-1]:
        # The run ended between evaluation points: evaluate the final policy too.
        last_eval = evaluate(agent, cfg)
        rows[-1].update(last_eval)
        rows[-1]["wall_s"] = time.perf_counter() - start
        rows[-1]["eval_s"] += rows[-1]["wall_s"] - wall
        if criterion_met(cfg, last_eval) and criterion_steps is None:
            criterion_steps, criterion_wall = steps, rows[-1]["wall_s"]
    wall = time.perf_counter() - start
    final = last_eval
    losses = {k: float(v.detach()) for k, v in pieces.items()} | {"loss": float(loss.detach())}
    return Result(cfg, agent, stop_reason, steps, wall, rows, final, criterion_steps, criterion_wall, losses)


# ----------------------------------------------------------------------------- output


def write_csv(rows: list[dict], path: Path, cfg: Config) -> None:
    eval_keys = (
        ["crash_rate", "median_final_error_m", "eval_return"]
        if cfg.task == "hover"
        else ["crash_rate"] + [f"rms_{s}_m" for s in TRACK_SCENARIOS] + ["rms_mean_m", "rms_max_m"]
    )
    keys = ["seed", "wall_s", "env_steps", "update", "train_return", "std", "approx_kl"] + eval_keys
    keys += ["rollout_s", "update_s", "eval_s"]
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({"seed": cfg.seed, **{k: _fmt(r.get(k)) for k in keys if k != "seed"}})


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def plot(rows: list[dict], path: Path, cfg: Config, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    wall = [r["wall_s"] for r in rows]
    ev = [r for r in rows if "crash_rate" in r]
    ew = [r["wall_s"] for r in ev]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    ax = axes[0]
    ax.plot(wall, [r["train_return"] for r in rows], "-", lw=1.2)
    ax.set_ylabel("mean training episode return")
    ax2 = axes[1]
    ax2.plot(ew, [r["crash_rate"] for r in ev], "o-", ms=3, color="C3")
    ax2.set_ylabel("evaluation crash rate")
    ax2.set_ylim(-0.05, 1.05)
    ax3 = axes[2]
    if cfg.task == "hover":
        ax3.semilogy(ew, [r["median_final_error_m"] for r in ev], "o-", ms=3, color="C2")
        ax3.axhline(0.05, color="k", ls="--", lw=0.8, label="criterion 5 cm")
        ax3.set_ylabel("median final position error (m)")
    else:
        for s in TRACK_SCENARIOS:
            ax3.semilogy(ew, [r[f"rms_{s}_m"] for r in ev], "o-", ms=2, label=s)
        ax3.axhline(0.10, color="k", ls="--", lw=0.8, label="criterion 10 cm")
        ax3.set_ylabel("average position RMS (m)")
    ax3.legend(fontsize=7)
    for a in axes:
        a.set_xlabel("wall time (s)")
        a.grid(alpha=0.3)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", choices=sorted(TASKS), default="hover")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--budget-seconds", type=float, default=None, help="default: 60 (hover), 600 (track)")
    parser.add_argument("--max-steps", type=int, default=None, help="stop after this many env steps")
    parser.add_argument("--csv", type=Path, default=None)
    parser.add_argument("--plot", type=Path, default=None)
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default 1)")
    parser.add_argument("--num-envs", type=int, default=None)
    parser.add_argument("--no-stop", action="store_true", help="keep training after the criterion is met")
    parser.add_argument("--airframe", default=None, help="airframe preset (thesis, the default, or cf2x)")
    parser.add_argument("--action-mode", choices=("motor", "ctbr", "attitude"), default=None,
                        help="action mode (default motor)")
    parser.add_argument("--randomize", type=float, nargs="?", const=0.2, default=None, metavar="H",
                        help="a new plant every episode, in training and evaluation: mass, inertia and f_max "
                             "drawn from nominal x (1 + U(-H, H)) (H = 0.2, +-20 %%, when given without a value)")
    args = parser.parse_args()
    overrides = {}
    plant = plant_kwargs(args.airframe, args.action_mode, args.randomize)
    if plant:
        overrides["env_kwargs"] = {**TASKS[args.task].get("env_kwargs", {}), **plant}
    if args.max_steps is not None:
        overrides["max_steps"] = args.max_steps
    if args.threads is not None:
        overrides["threads"] = args.threads
    if args.num_envs is not None:
        overrides["num_envs"] = args.num_envs
    cfg = make_config(args.task, seed=args.seed, **overrides)
    budget = args.budget_seconds if args.budget_seconds is not None else (60.0 if cfg.task == "hover" else 600.0)
    print(f"{env_id(cfg.task)} {cfg.env_kwargs or ''} seed {cfg.seed}: {cfg.num_envs} envs x {cfg.rollout_steps} steps per update, "
          f"{cfg.epochs} epochs of {cfg.minibatches} minibatches, {cfg.threads} torch thread(s), budget {budget:g} s", flush=True)
    res = train(cfg, budget_seconds=budget, stop_at_criterion=not args.no_stop, log=lambda s: print(s, flush=True))
    print(f"stopped: {res.stop_reason} after {res.wall_s:.1f} s and {res.env_steps:,} env steps")
    if res.criterion_steps is not None:
        print(f"criterion first met at {res.criterion_wall_s:.1f} s, {res.criterion_steps:,} env steps")
    else:
        print("criterion not met")
    print(f"final evaluation: {describe(cfg, res.final_eval)}")
    if cfg.task == "hover":
        confirm = evaluate_hover(res.agent, cfg, 100, seed=HOVER_CONFIRM_SEED)
        print(f"confirmation on 100 further seeds: {describe(cfg, confirm)}")
    else:
        confirm = evaluate_track_random(res.agent, cfg, 100)
        print(
            f"confirmation on 100 random references never trained on: crash rate {confirm['crash_rate']:.2f}, "
            f"average RMS mean {confirm['rms_mean_m'] * 100:.1f} cm, worst {confirm['rms_max_m'] * 100:.1f} cm"
        )
    extra = f" {cfg.env_kwargs}" if cfg.env_kwargs else ""
    title = (
        f"examples/train_fast.py: PPO on {env_id(cfg.task)}{extra}, seed {cfg.seed}, "
        f"{cfg.num_envs} envs x {cfg.rollout_steps} steps per update\n"
        f"{res.stop_reason} after {res.wall_s:.1f} s and {res.env_steps / 1e6:.2f} M env steps"
    )
    if res.criterion_steps is not None and res.stop_reason != "criterion met":
        title += f"; criterion first met at {res.criterion_wall_s:.1f} s, {res.criterion_steps / 1e6:.2f} M env steps"
    if args.csv:
        write_csv(res.rows, args.csv, cfg)
    if args.plot:
        plot(res.rows, args.plot, cfg, title)


if __name__ == "__main__":
    main()
