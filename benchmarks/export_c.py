"""An exported policy's cost: the C99 of ``rotorgym.export.c`` compiled by the system's C
compiler and called in a C loop, against ``MlpPolicy`` single calls from Python (the
baseline, same run), for the two shipped student shapes (random weights; the cost does not
depend on them). Also the bytes the C needs: constant parameters (flash on a
microcontroller) and stack buffers (RAM), against the Crazyflie 2.x's STM32F405 (1 MB
flash, 192 KB RAM).

    python benchmarks/export_c.py --json docs/export_c.json

Times are on this machine (stated in the output), not on the flight controller.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import rotorgym
from rotorgym.policies import MlpPolicy

#: The shipped students: the thesis student and the Crazyflie student reading rotor speeds.
SHAPES = {"thesis student": (34, 64, 64, 4), "cf2x student": (38, 256, 256, 4)}
CALLS = 200_000
FLASH, RAM = 1024 * 1024, 192 * 1024

TIMER = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include "rotorgym_policy.h"
int main(void) {
    float obs[ROTORGYM_POLICY_OBS_DIM], action[ROTORGYM_POLICY_ACTION_DIM];
    volatile float sink = 0.0f;
    struct timespec t0, t1;
    for (int i = 0; i < ROTORGYM_POLICY_OBS_DIM; ++i) obs[i] = 0.01f * (float)i;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long k = 0; k < CALLS; ++k) {
        obs[k % ROTORGYM_POLICY_OBS_DIM] += 1e-6f;
        rotorgym_policy(obs, action);
        sink += action[0];
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    printf("%.3f\n", ((double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec)) / CALLS);
    return sink == 12345.0f;
}
"""


def policy(sizes: tuple[int, ...]) -> MlpPolicy:
    rng = np.random.default_rng(0)
    layers = [
        (rng.normal(0.0, a**-0.5, (a, b)).astype(np.float32), np.zeros(b, np.float32))
        for a, b in zip(sizes[:-1], sizes[1:], strict=True)
    ]
    return MlpPolicy(layers)


def c_ns_per_call(p: MlpPolicy, directory: Path) -> tuple[float, int]:
    """ns per call of the compiled C (-O2), and its object's text and read-only data (bytes,
    this host: the code and the constant parameters)."""
    cc = shutil.which("cc") or "cc"
    written = rotorgym.export.c(p, directory)
    (directory / "timer.c").write_text(TIMER.replace("CALLS", str(CALLS)))
    obj = directory / "rotorgym_policy.o"
    subprocess.run([cc, "-std=c99", "-O2", "-c", str(written.source), "-o", str(obj)], check=True)
    exe = directory / "timer"
    subprocess.run(
        [cc, "-std=c99", "-O2", "-I", str(directory), str(directory / "timer.c"), str(obj), "-o", str(exe), "-lm"],
        check=True,
    )
    size = subprocess.run(["size", str(obj)], check=True, capture_output=True, text=True).stdout.split("\n")[1]
    text = int(size.split()[0])
    runs = [float(subprocess.run([str(exe)], capture_output=True, text=True).stdout) for _ in range(3)]
    return min(runs), text


def python_ns_per_call(p: MlpPolicy) -> float:
    obs = np.linspace(0.0, 0.33, p.obs_dim, dtype=np.float32)
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(20_000):
            p(obs)
        best = min(best, (time.perf_counter() - t0) / 20_000 * 1e9)
    return float(best)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    machine = f"{platform.machine()}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}"
    print(f"{machine}; C: cc -O2")
    rows = []
    print(f"{'policy':16} {'shape':18} {'params B':>9} {'stack B':>8} {'code B':>7} {'C ns':>8} {'MlpPolicy ns':>13}")
    for name, sizes in SHAPES.items():
        p = policy(sizes)
        written = rotorgym.export.c(p, Path(tempfile.mkdtemp()))
        with tempfile.TemporaryDirectory() as d:
            c_ns, text = c_ns_per_call(p, Path(d))
        py_ns = python_ns_per_call(p)
        row = {
            "policy": name,
            "shape": list(sizes),
            "parameter_bytes": written.parameter_bytes,
            "stack_bytes": written.stack_bytes,
            "code_bytes_host": text - written.parameter_bytes,
            "flash_fraction": written.parameter_bytes / FLASH,
            "ram_fraction": written.stack_bytes / RAM,
            "c_ns_per_call": c_ns,
            "mlp_policy_ns_per_call": py_ns,
            "multiply_adds": sum(a * b for a, b in zip(sizes[:-1], sizes[1:], strict=True)),
        }
        rows.append(row)
        shape = "-".join(map(str, sizes))
        sizes_text = f"{row['parameter_bytes']:>9} {row['stack_bytes']:>8} {row['code_bytes_host']:>7}"
        print(f"{name:16} {shape:18} {sizes_text} {c_ns:>8.0f} {py_ns:>13.0f}")
    if args.json:
        args.json.write_text(json.dumps({"machine": machine, "calls": CALLS, "rows": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main()
