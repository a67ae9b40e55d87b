"""Env-steps per second of GimBall-v0 under the vector envs users have today.

    python benchmarks/vector_env.py [--seconds 3] [--n 8 64]   # -> benchmarks/results/vector_env.md

SB3's DummyVecEnv and SubprocVecEnv (forkserver) and Gymnasium's SyncVectorEnv and
AsyncVectorEnv of ``gym.make("GimBall-v0")``, at each N, random actions, autoreset
as each vector env does it; measured in one run after a warm-up, beside the raw
physics of the same N (``mujoco.batch``, 2 threads: benchmarks/batch_physics.py).
These are the baselines a batched GimBall env has to beat (issue: batched stepping).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import gimball_env  # noqa: F401
from gimball_env.files import write_report

OUT = Path(__file__).resolve().parent / "results" / "vector_env.md"


def make():
    import gimball_env  # noqa: F401  (registers GimBall-v0 in a fresh worker)

    return gym.make("GimBall-v0")


def rate(venv, n: int, seconds: float, sb3: bool) -> float:
    rng = np.random.default_rng(0)
    if sb3:
        venv.reset()
    else:
        venv.reset(seed=0)
    for _ in range(5):  # warm-up
        venv.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32))
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        venv.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32))
        steps += 1
    return n * steps / (time.perf_counter() - t0)


def main(argv=None):
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from batch_physics import batch_rate
    from gimball_env.model import build_model

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--n", type=int, nargs="+", default=[8, 64])
    args = ap.parse_args(argv)
    kinds = {
        "SB3 DummyVecEnv": (lambda n: DummyVecEnv([make] * n), True),
        "SB3 SubprocVecEnv": (lambda n: SubprocVecEnv([make] * n, start_method="forkserver"), True),
        "Gymnasium SyncVectorEnv": (lambda n: gym.vector.SyncVectorEnv([make] * n), False),
        "Gymnasium AsyncVectorEnv": (lambda n: gym.vector.AsyncVectorEnv([make] * n, context="forkserver"), False),
    }
    m = build_model()
    lines = ["# GimBall-v0 under today's vector envs", "",
             f"`python benchmarks/vector_env.py --seconds {args.seconds:g} --n {' '.join(map(str, args.n))}`: "
             f"{os.cpu_count()} cores, random actions, measured in one run (env-steps/s).", "",
             "| vector env | " + " | ".join(f"N = {n}" for n in args.n) + " |",
             "|---|" + "---:|" * len(args.n)]  # fmt: skip
    results = {}
    for name, (build, sb3) in kinds.items():
        row = []
        for n in args.n:
            venv = build(n)
            try:
                row.append(rate(venv, n, args.seconds, sb3))
            finally:
                venv.close()
            print(f"{name}, N = {n}: {row[-1]:.0f} env-steps/s", flush=True)
        results[name] = row
        lines.append(f"| {name} | " + " | ".join(f"{r:.0f}" for r in row) + " |")
    raw = [batch_rate(m, n, 2, args.seconds) for n in args.n]
    lines.append("| raw physics, mujoco.batch 2 threads (no env) | " + " | ".join(f"{r:.0f}" for r in raw) + " |")
    write_report(OUT, lines)


if __name__ == "__main__":
    main()
