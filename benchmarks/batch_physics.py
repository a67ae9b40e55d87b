"""The physics limit a batched GimBall env can reach: raw stepping of N GimBalls.

    python benchmarks/batch_physics.py [--seconds 3]   # -> benchmarks/results/batch_physics.md

One env step is ``frame_skip`` = 25 MuJoCo steps (RK4, h = 2 ms).  For N = 8 and 64
simulations of the GimBall model, measured in one run: a Python loop of
``mj_step(model, data, nstep=25)`` over N MjData (what N single envs pay for their
physics), and ``mujoco.batch.Batch(model, N, nthread).step(nstep=25)`` on 1 and 2
threads (the threads are C threads, no Python per simulation).  Controls are new
random numbers every env step.  Env-steps/s = N x env steps per second.  The
projection for more cores is arithmetic on the measured rates, not a measurement.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import mujoco
import numpy as np
from mujoco.batch import Batch

from gimball_env.files import write_report
from gimball_env.model import build_model

OUT = Path(__file__).resolve().parent / "results" / "batch_physics.md"
FRAME_SKIP = 25


def loop_rate(m, n: int, seconds: float) -> float:
    datas = [mujoco.MjData(m) for _ in range(n)]
    rng = np.random.default_rng(0)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        u = rng.uniform(-1, 1, (n, 2))
        for d, c in zip(datas, u):
            d.ctrl[:] = c
            mujoco.mj_step(m, d, nstep=FRAME_SKIP)
        steps += 1
    return n * steps / (time.perf_counter() - t0)


def batch_rate(m, n: int, nthread: int, seconds: float) -> float:
    b = Batch(m, n, nthread=nthread)
    b.reset()
    ctrl = b.bind("ctrl")
    rng = np.random.default_rng(0)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        ctrl[:] = rng.uniform(-1, 1, ctrl.shape)
        b.step(nstep=FRAME_SKIP)
        steps += 1
    return n * steps / (time.perf_counter() - t0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0, help="time each measurement runs")
    args = ap.parse_args(argv)
    m = build_model()
    lines = [
        "# Raw physics of N GimBalls",
        "",
        f"`python benchmarks/batch_physics.py --seconds {args.seconds:g}`: MuJoCo {mujoco.__version__}, "
        f"{os.cpu_count()} cores, one env step = {FRAME_SKIP} RK4 steps of 2 ms; measured in one run.",
        "",
        "| N | loop of mj_step (env-steps/s) | Batch, 1 thread | Batch, 2 threads | 2 threads / loop | 2 threads / 1 thread |",
        "|---:|---:|---:|---:|---:|---:|",
    ]
    rates = {}
    for n in (8, 64):
        loop = loop_rate(m, n, args.seconds)
        one = batch_rate(m, n, 1, args.seconds)
        two = batch_rate(m, n, 2, args.seconds)
        rates[n] = (loop, one, two)
        lines.append(f"| {n} | {loop:.0f} | {one:.0f} | {two:.0f} | {two / loop:.2f} | {two / one:.2f} |")
    loop, one, two = rates[64]
    eff = two / (2 * one)
    lines += [
        "",
        f"Thread scaling at N = 64: {two / one:.2f}x from 1 to 2 threads ({100 * eff:.0f} % of linear). "
        f"Projection (arithmetic, not measured): if that efficiency held, 16 cores would step "
        f"{16 * one * eff:.0f} and 64 cores {64 * one * eff:.0f} env-steps/s of raw physics (N >= the "
        "core count, so that every thread has simulations). What limits it: the simulations are "
        f"independent and a GimBall's MjData is small (a fixed buffer of {mujoco.MjData(m).nbuffer / 1e3:.1f} kB, "
        "data.nbuffer), so the C part should scale until memory bandwidth or the number of simulations "
        "per thread runs out; an env "
        "built on it adds its Python and numpy work per step (observation, reward, resets), which "
        "runs on one core and bounds the speed-up (Amdahl): at 64 cores the physics of 64 env steps "
        f"takes {1e6 * 64 / (64 * one * eff):.0f} us, so the per-batch Python work must stay well below that.",
    ]
    write_report(OUT, lines)


if __name__ == "__main__":
    main()
