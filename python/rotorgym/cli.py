"""Command line: ``python -m rotorgym table``, ``python -m rotorgym fly`` and ``python -m rotorgym dataset``."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import _native
from .rollouts import rollout

__all__ = [
    "ACTION_MODES",
    "CONTROLLERS",
    "SCENARIOS",
    "TASKS",
    "THESIS_RMS",
    "dataset",
    "dataset_destination",
    "env_keyword",
    "fly",
    "json_object",
    "main",
    "merged_env_kwargs",
    "table",
]

#: The scenarios ``table`` flies by default: the thesis's four.
SCENARIOS: tuple[str, ...] = tuple(_native.THESIS_SCENARIOS)
#: What ``fly`` and ``dataset`` take as ``--scenario``: every scenario, and ``hover``.
TASKS: tuple[str, ...] = tuple(_native.TASKS)
CONTROLLERS: tuple[str, ...] = tuple(_native.CONTROLLERS)
ACTION_MODES: tuple[str, ...] = tuple(_native.ACTION_MODES)
#: Per-axis and average RMS position errors (m) reported in the thesis (the crate's table,
#: ``rotorgym.THESIS_RMS``): Table 4.2 (SDRE), Table 5.2 (NMPC) and Table 6.2 (blend). The
#: linear MPC has no such table.
THESIS_RMS: dict[str, dict[str, tuple[float, float, float, float]]] = dict(_native.THESIS_RMS)


def env_keyword(text: str) -> tuple[str, Any]:
    """``KEY=VALUE`` → ``(KEY, value)``; the value is read as JSON (numbers, booleans,
    lists, dicts) and kept as a string when it is not JSON (``airframe=cf2x``)."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value


def _table_row(controller: str, scenario: str, seed: int, env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """One rollout of ``controller`` on ``scenario``, as a row of :func:`table`."""
    r = rollout(scenario, controller, seed=seed, **env_kwargs)
    times = r.solve_time * 1e3
    thesis = THESIS_RMS.get(controller, {}).get(scenario)
    return {
        "controller": controller,
        "scenario": scenario,
        "rms": r.rms,
        "average": r.average_rms,
        "thesis_average": None if thesis is None else thesis[3],
        "median_ms": float(np.median(times)),
        "p99_ms": float(np.percentile(times, 99)),
        "max_ms": float(times.max()),
        "completed": not r.terminated,
        "fallbacks": r.fallbacks,
    }


def _print_table_header(markdown: bool) -> None:
    """Prints the header of :func:`table`'s table, as Markdown or as plain columns."""
    header = [
        "controller",
        "scenario",
        "x RMS (m)",
        "y RMS (m)",
        "z RMS (m)",
        "average (m)",
        "thesis average (m)",
        "median solve (ms)",
        "p99 solve (ms)",
        "completed",
    ]
    if markdown:
        print("| " + " | ".join(header) + " |")
        print("|" + "---|" * len(header))
    else:
        print(
            f"{'controller':<9} {'scenario':<7} {'x RMS':>8} {'y RMS':>8} {'z RMS':>8} {'avg':>8} {'thesis':>8} "
            f"{'med ms':>7} {'p99 ms':>7} done"
        )


def _print_table_row(row: dict[str, Any], markdown: bool) -> None:
    """Prints one row of :func:`table`'s table, as Markdown or as plain columns."""
    th = "-" if row["thesis_average"] is None else f"{row['thesis_average']:.4f}"
    x, y, z = row["rms"]
    if markdown:
        print(
            f"| {row['controller']} | {row['scenario']} | {x:.4f} | {y:.4f} | {z:.4f} | {row['average']:.4f} | "
            f"{th} | {row['median_ms']:.3f} | {row['p99_ms']:.2f} | {'yes' if row['completed'] else 'no'} |"
        )
    else:
        print(
            f"{row['controller']:<9} {row['scenario']:<7} {x:8.4f} {y:8.4f} {z:8.4f} {row['average']:8.4f} "
            f"{th:>8} {row['median_ms']:7.3f} {row['p99_ms']:7.2f} {'yes' if row['completed'] else 'NO'}"
        )


def table(
    controllers: Sequence[str] = CONTROLLERS,
    scenarios: Sequence[str] = SCENARIOS,
    seed: int = 0,
    markdown: bool = False,
    **env_kwargs: Any,
) -> list[dict[str, Any]]:
    """Run every controller on every scenario; print and return the rows.

    ``env_kwargs`` (e.g. ``action_mode="ctbr"``) override environment parameters of every
    rollout, as in :func:`rotorgym.rollout`."""
    rows: list[dict[str, Any]] = []
    start = time.perf_counter()
    for c in controllers:
        for s in scenarios:
            rows.append(_table_row(c, s, seed, env_kwargs))
    wall = time.perf_counter() - start
    _print_table_header(markdown)
    for row in rows:
        _print_table_row(row, markdown)
    settings = ", ".join(f"{k}={v}" for k, v in env_kwargs.items()) or "defaults"
    print(f"wall time for {len(rows)} rollouts: {wall:.1f} s (control period Ts = 10 ms; environment: {settings})")
    return rows


def fly(controller: str, scenario: str, seed: int, rrd: str | None, **env_kwargs: Any) -> None:
    start = time.perf_counter()
    r = rollout(scenario, controller, seed=seed, rrd=rrd, **env_kwargs)
    wall = time.perf_counter() - start
    x, y, z = r.rms
    print(
        f"{controller} on {scenario}: {len(r.t)} steps, RMS x {x:.4f} y {y:.4f} z {z:.4f} m, "
        f"average {r.average_rms:.4f} m"
    )
    outcome = "terminated: " + str(r.termination) if r.terminated else "flew to the end"
    print(
        f"solve time median {np.median(r.solve_time) * 1e3:.3f} ms, "
        f"p99 {np.percentile(r.solve_time, 99) * 1e3:.2f} ms; fallbacks {r.fallbacks}; {outcome}; wall {wall:.2f} s"
    )
    if rrd:
        print(f"wrote {rrd}; view it with: rerun {rrd}  (viewer: pip install rerun-sdk==0.36.3)")


def json_object(text: str) -> dict[str, Any]:
    """A JSON object given on the command line (``--expert-options '{"horizon": 30}'``)."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as e:
        raise argparse.ArgumentTypeError(f"not JSON: {e}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object, got {text!r}")
    return value


def merged_env_kwargs(
    json_kwargs: dict[str, Any], pairs: list[tuple[str, Any]], airframe: str | None, action_mode: str | None
) -> dict[str, Any]:
    """The environment keywords of ``--env KEY=VALUE ...``, ``--airframe``, ``--action-mode``
    and the deprecated ``--env-kwargs JSON`` together; one keyword given two different
    values is refused (``ValueError``)."""
    out: dict[str, Any] = {}
    named = [(k, v, "--env-kwargs") for k, v in json_kwargs.items()] + [(k, v, "--env") for k, v in pairs]
    named += [
        (k, v, f"--{k.replace('_', '-')}")
        for k, v in (("airframe", airframe), ("action_mode", action_mode))
        if v is not None
    ]
    source: dict[str, str] = {}
    for key, value, where in named:
        if key in out and out[key] != value:
            raise ValueError(f"{key} is {out[key]!r} by {source[key]} and {value!r} by {where}")
        out[key], source[key] = value, where
    return out


def dataset_destination(out: str | None, dataset_id: str | None, default_id: str) -> tuple[str, str | None]:
    """``(dataset id, data path)`` for ``dataset --out OUT [--id ID]``.

    ``OUT`` is a directory (written under it, as ``MINARI_DATASETS_PATH`` would) when it
    exists as one, ends in a path separator, starts with ``.``, ``~`` or ``/``, or is not a
    Minari id; otherwise it is the dataset id, in Minari's default root
    (``MINARI_DATASETS_PATH`` or ``~/.minari/datasets``)."""
    from .datasets import is_dataset_id

    if out is None:
        return dataset_id or default_id, None
    is_dir = (
        os.path.isdir(out)
        or out.endswith(("/", os.sep))
        or out.startswith((".", "~", "/", os.sep))
        or not is_dataset_id(out)
    )
    if is_dir:
        return dataset_id or default_id, os.path.expanduser(out)
    if dataset_id is not None and dataset_id != out:
        raise ValueError(f"--out {out!r} is a dataset id; --id {dataset_id!r} would contradict it")
    return out, None


def dataset(
    expert: str,
    scenario: str,
    episodes: int,
    out: str | None,
    dataset_id: str | None,
    seed: int,
    env_kwargs: dict[str, Any],
    expert_options: dict[str, Any],
    data_format: str,
    progress: bool,
    num_envs: int = 1,
) -> None:
    from . import datasets

    name, data_path = dataset_destination(out, dataset_id, datasets.default_dataset_id(scenario, expert))
    start = time.perf_counter()
    ds = datasets.write(
        name,
        expert=expert,
        scenario=scenario,
        episodes=episodes,
        seed=seed,
        env_kwargs=env_kwargs,
        expert_options=expert_options,
        progress=progress,
        data_path=data_path,
        data_format=data_format,
        num_envs=num_envs,
    )
    wall = time.perf_counter() - start
    meta = ds.storage.metadata
    print(
        f"{name}: {ds.total_episodes} episodes, {ds.total_steps} steps, mean return "
        f"{meta['rotorgym']['mean_return']:.1f} (random actions {meta['ref_min_score']:.1f}), "
        f"written to {ds.storage.data_path.parent} in {wall:.1f} s"
    )


def _add_dataset_arguments(d: argparse.ArgumentParser) -> None:
    """Adds the ``dataset`` sub-command's own options to its parser ``d``."""
    d.add_argument("--expert", default="nmpc", choices=CONTROLLERS)
    d.add_argument(
        "--scenario",
        default="random",
        choices=TASKS,
        help="a Track-v0 scenario, or hover for Hover-v0 (default random)",
    )
    d.add_argument("--episodes", type=int, default=200)
    d.add_argument("--seed", type=int, default=0, help="episode k resets with seed + k (default 0)")
    d.add_argument(
        "--out",
        default=None,
        metavar="DIR_OR_ID",
        help="a directory to write under (as MINARI_DATASETS_PATH) or a Minari dataset id "
        "(namespace/name-vN) in the default Minari root; default: the default id in the default root",
    )
    d.add_argument(
        "--id",
        dest="dataset_id",
        default=None,
        help="dataset id when --out is a directory (default rotorgym/track-<scenario>-<expert>-v0, "
        "or rotorgym/hover-<expert>-v0)",
    )
    d.add_argument(
        "--env-kwargs",
        type=json_object,
        default=None,
        metavar="JSON",
        help="deprecated: give environment keywords with --env KEY=VALUE; a JSON object of them "
        "is still read, merged with --env by the same rule",
    )
    d.add_argument(
        "--expert-options",
        type=json_object,
        default={},
        metavar="JSON",
        help="expert keywords as a JSON object, e.g. '{\"horizon\": 30}'",
    )
    d.add_argument(
        "--format",
        dest="data_format",
        default="arrow",
        choices=("arrow", "parquet"),
        help="Minari storage format (default arrow)",
    )
    d.add_argument(
        "--num-envs",
        type=int,
        default=1,
        help="episodes flown at a time in the native vector env, labelled by the batched expert "
        "on every core (same episodes, same floats; default 1)",
    )
    d.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")


def _add_env_arguments(p: argparse.ArgumentParser) -> None:
    """Adds the environment options every sub-command takes (``--airframe``, ``--action-mode``,
    ``--env``) to its parser ``p``."""
    p.add_argument(
        "--airframe",
        choices=tuple(_native.AIRFRAMES),
        default=None,
        help="airframe preset (default thesis; cf2x is the Crazyflie 2.x with its motor lag)",
    )
    p.add_argument(
        "--action-mode",
        choices=ACTION_MODES,
        default=None,
        help="action mode of the environment (default motor); the experts' planned thrusts "
        "are turned into the mode's action",
    )
    p.add_argument(
        "--env",
        action="extend",
        nargs="+",
        type=env_keyword,
        default=[],
        metavar="KEY=VALUE",
        help="environment keywords, values as JSON or plain strings; repeat it or list several "
        "(e.g. --env airframe=cf2x --env drag=0.1)",
    )


def _parser() -> argparse.ArgumentParser:
    """The parser of ``python -m rotorgym`` with its sub-commands ``table``, ``fly`` and ``dataset``."""
    parser = argparse.ArgumentParser(prog="python -m rotorgym", description="rotorgym command line")
    sub = parser.add_subparsers(dest="command", required=True)
    t = sub.add_parser("table", help="every controller on every scenario, beside the thesis's figures")
    t.add_argument("--controllers", nargs="+", default=list(CONTROLLERS), choices=CONTROLLERS)
    t.add_argument("--scenarios", nargs="+", default=list(SCENARIOS), choices=SCENARIOS)
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--markdown", action="store_true", help="print a Markdown table")
    f = sub.add_parser("fly", help="one controller on one scenario, optionally logged to an .rrd file")
    f.add_argument("--controller", default="nmpc", choices=CONTROLLERS)
    f.add_argument("--scenario", default="helix", choices=TASKS)
    f.add_argument("--seed", type=int, default=0)
    f.add_argument("--rrd", default=None, help="write a rerun recording here")
    d = sub.add_parser(
        "dataset",
        help="expert episodes written as a Minari dataset (needs rotorgym[datasets])",
        description="Fly an expert through the Gymnasium environment and write the episodes as a "
        "Minari dataset (observations, expert actions, rewards, terminations, "
        "truncations, infos); load it with minari.load_dataset(id).",
    )
    _add_dataset_arguments(d)
    for p in (t, f, d):
        _add_env_arguments(p)
    return parser


def _run_dataset(args: argparse.Namespace, env_kwargs: dict[str, Any]) -> int:
    """Runs the ``dataset`` sub-command on the parsed ``args``; returns the exit code."""
    try:
        dataset(
            args.expert,
            args.scenario,
            args.episodes,
            args.out,
            args.dataset_id,
            args.seed,
            env_kwargs,
            args.expert_options,
            args.data_format,
            args.progress,
            args.num_envs,
        )
    except (ImportError, ValueError, TypeError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    json_kwargs = getattr(args, "env_kwargs", None)
    if json_kwargs is not None:
        print("warning: --env-kwargs is deprecated; give environment keywords as --env KEY=VALUE ...", file=sys.stderr)
    try:
        env_kwargs = merged_env_kwargs(json_kwargs or {}, args.env, args.airframe, args.action_mode)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.command == "dataset":
        return _run_dataset(args, env_kwargs)
    try:
        if args.command == "table":
            table(args.controllers, args.scenarios, args.seed, args.markdown, **env_kwargs)
        else:
            fly(args.controller, args.scenario, args.seed, args.rrd, **env_kwargs)
    except (ValueError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0
