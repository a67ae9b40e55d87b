"""Env-steps per second of GimBall-v0 under each vector env, the batched ones included.

    python benchmarks/vector_env.py [--seconds 3] [--n 8 64 256] [--repeats 3]   # -> benchmarks/results/vector_env.md

SB3's DummyVecEnv and SubprocVecEnv (forkserver) and Gymnasium's SyncVectorEnv and
AsyncVectorEnv of ``gym.make("GimBall-v0")``, and GimBall's batched envs on
``mujoco.batch`` (``gym.make_vec(..., vectorization_mode="vector_entry_point")`` and
SB3's ``GimBallVecEnv``, 2 threads), at each N, random actions, autoreset as each
vector env does it; measured in one run after a warm-up.  Beside them the raw
physics of the same N (``Batch.step`` on a fresh batch: benchmarks/batch_physics.py)
and, for the batched SB3 env, the share of its step time spent in ``Batch.step``
itself (timed inside the same run, on the same states), and the env's own time per batch
step two ways: the batched step less the raw physics' step, and less its own ``Batch.step``.
The vector envs of single envs run up to N = 64 (above, one process or env object per robot
is not what anyone would run on 2 cores).
"""

from __future__ import annotations

import argparse
import math
import os
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

from gimball_env.files import write_report

OUT = Path(__file__).resolve().parent / "results" / "vector_env.md"


def make():
    import gimball_env  # noqa: F401  (registers GimBall-v0 in a fresh worker)

    return gym.make("GimBall-v0")


class _Timed:
    """Wraps a Batch's step to add up the time spent in it."""

    def __init__(self, batch):
        self.batch, self.seconds = batch, 0.0

    def step(self, *args, **kwargs):
        t = time.perf_counter()
        self.batch.step(*args, **kwargs)
        self.seconds += time.perf_counter() - t

    def __getattr__(self, name):
        return getattr(self.batch, name)


SINGLE_ENV_MAX_N = 64  # the vector envs of single envs are measured up to this N


def physics_share(n: int, seconds: float) -> tuple[float, float]:
    """Share of GimBallVecEnv's step time spent in Batch.step (2 threads), and the time per
    batch step spent elsewhere (s)."""
    from gimball_env.sb3 import GimBallVecEnv

    venv = GimBallVecEnv(n, nthread=2)
    timed = _Timed(venv.engine.batch)
    venv.engine.batch = timed
    rng = np.random.default_rng(0)
    venv.reset()
    for _ in range(5):
        venv.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32))
    timed.seconds, steps, t0 = 0.0, 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        venv.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32))
        steps += 1
    total = time.perf_counter() - t0
    return timed.seconds / total, (total - timed.seconds) / steps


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
    ap.add_argument("--n", type=int, nargs="+", default=[8, 64, 256])
    ap.add_argument("--repeats", type=int, default=3, help="interleaved rounds; each figure is the best of them")
    args = ap.parse_args(argv)
    from gimball_env.sb3 import GimBallVecEnv

    kinds = {
        "GimBall batched, SB3 GimBallVecEnv (2 threads)": (lambda n: GimBallVecEnv(n, nthread=2), True),
        "GimBall batched, gym.make_vec vector_entry_point (2 threads)": (
            lambda n: gym.make_vec("GimBall-v0", num_envs=n, vectorization_mode="vector_entry_point", nthread=2),
            False,
        ),
        "SB3 DummyVecEnv": (lambda n: DummyVecEnv([make] * n), True),
        "SB3 SubprocVecEnv": (lambda n: SubprocVecEnv([make] * n, start_method="forkserver"), True),
        "Gymnasium SyncVectorEnv": (lambda n: gym.vector.SyncVectorEnv([make] * n), False),
        "Gymnasium AsyncVectorEnv": (lambda n: gym.vector.AsyncVectorEnv([make] * n, context="forkserver"), False),
    }
    m = build_model()
    lines = [
        "# GimBall-v0 under each vector env",
        "",
        f"`python benchmarks/vector_env.py --seconds {args.seconds:g} --n {' '.join(map(str, args.n))} "
        f"--repeats {args.repeats}`: {os.cpu_count()} cores, random actions, measured in one run, each figure the "
        f"best of {args.repeats} interleaved rounds (env-steps/s).",
        "",
        "| vector env | " + " | ".join(f"N = {n}" for n in args.n) + " |",
        "|---|" + "---:|" * len(args.n),
    ]
    # every measurement --repeats times, in interleaved rounds, keeping the best (the fastest
    # rate, the smallest overhead): this machine's speed drifts by tens of percent over minutes,
    # and a ratio of two numbers taken minutes apart would measure the drift
    best = {
        name: [math.nan if not name.startswith("GimBall batched") and n > SINGLE_ENV_MAX_N else 0.0 for n in args.n]
        for name in kinds
    }
    raw, share, own = [0.0] * len(args.n), [0.0] * len(args.n), [math.inf] * len(args.n)
    for rep in range(args.repeats):
        for j, n in enumerate(args.n):
            for name, (build, sb3) in kinds.items():
                if math.isnan(best[name][j]):
                    continue
                venv = build(n)
                try:
                    best[name][j] = max(best[name][j], rate(venv, n, args.seconds, sb3))
                finally:
                    venv.close()
                print(f"round {rep + 1}: {name}, N = {n}: best {best[name][j]:.0f} env-steps/s", flush=True)
            raw[j] = max(raw[j], batch_rate(m, n, 2, args.seconds))
            sh, ow = physics_share(n, args.seconds)
            if ow < own[j]:
                share[j], own[j] = sh, ow
    results = best
    for name, row in results.items():
        lines.append(f"| {name} | " + " | ".join("—" if math.isnan(r) else f"{r:.0f}" for r in row) + " |")
    lines.append("| raw physics, mujoco.batch 2 threads (no env) | " + " | ".join(f"{r:.0f}" for r in raw) + " |")
    batched, dummy = results["GimBall batched, SB3 GimBallVecEnv (2 threads)"], results["SB3 DummyVecEnv"]
    cell = lambda x, f: "—" if math.isnan(x) else f.format(x)  # noqa: E731
    lines += [
        "",
        "| ratio | " + " | ".join(f"N = {n}" for n in args.n) + " |",
        "|---|" + "---:|" * len(args.n),
        "| batched SB3 env / DummyVecEnv | " + " | ".join(cell(b / d, "{:.2f}") for b, d in zip(batched, dummy)) + " |",
        "| batched SB3 env / raw physics | " + " | ".join(f"{b / r:.2f}" for b, r in zip(batched, raw)) + " |",
        "| share of the batched SB3 env's step time in Batch.step | " + " | ".join(f"{x:.2f}" for x in share) + " |",
        "| the env's own time per batch step: batched − raw physics (ms) | "
        + " | ".join(f"{1e3 * n * (1 / b - 1 / r):.2f}" for n, b, r in zip(args.n, batched, raw))
        + " |",
        "| the env's own time per batch step: batched − its own Batch.step (ms) | "
        + " | ".join(f"{1e3 * x:.2f}" for x in own)
        + " |",
    ]
    write_report(OUT, lines)


if __name__ == "__main__":
    main()
