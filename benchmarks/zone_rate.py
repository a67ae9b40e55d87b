"""Friction zones: the cost of switching the pair every substep, and the error of coarser rates.

    python benchmarks/zone_rate.py [--episodes 8] [--seconds 3]   # -> benchmarks/results/zone_rate.md

The floor-shell pair follows the zone under the contact point every
``zone_update_substeps`` MuJoCo substeps (1: every substep, the definition). For
rates 1, 5 and 25 (once per env step): the error of the ball's position against
rate 1 after a run across an ice disc (the same braking run as
tests/test_zones.py: drive 0.5, brake -0.5 from x = 0.8 m, a mu = 0.02 disc of
radius 0.4 m at x = 1.3 m, both contact models, ``--episodes`` reset seeds), and
the env-steps/s of ``GimBallIce-v0`` single (random actions) and batched (64
envs, 2 threads), measured in one run beside the same without zones.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import gimball_env  # noqa: F401
from gimball_env.env import GimBallEnv
from gimball_env.files import write_report

OUT = Path(__file__).resolve().parent / "results" / "zone_rate.md"
RATES = (1, 5, 25)
ICE = [(1.3, 0.0, 0.4, 0.02)]
STRAIGHT = dict(path="random", max_curvature=1e-6, max_path_error=50.0, max_lean=1.5, max_swing=3.1, friction=1.0)


def braking_run(rate: int, contact_model: str, seed: int) -> np.ndarray:
    env = GimBallEnv(contact_model=contact_model, friction_zones=ICE, zone_update_substeps=rate, **STRAIGHT)
    env.reset(seed=seed)
    for _ in range(60):
        brake = env.data.qpos[0] > 0.8
        _, _, term, _, _ = env.step(np.array([-0.5 if brake else 0.5, 0.0]))
        if term:
            break
    return env.data.qpos[:2].copy()


def single_rate(kwargs: dict, seconds: float) -> float:
    env = gym.make("GimBallIce-v0", **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        _, _, te, tr, _ = env.step(env.action_space.sample())
        steps += 1
        if te or tr:
            env.reset()
    return steps / (time.perf_counter() - t0)


def batch_rate(kwargs: dict, seconds: float, n: int = 64) -> float:
    env = gym.make_vec("GimBallIce-v0", num_envs=n, vectorization_mode="vector_entry_point", nthread=2, **kwargs)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        env.step(rng.uniform(-1, 1, (n, 2)))
        steps += 1
    return n * steps / (time.perf_counter() - t0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--seconds", type=float, default=3.0)
    args = ap.parse_args(argv)
    lines = [
        "# Friction zones: switching rate",
        "",
        f"`python benchmarks/zone_rate.py --episodes {args.episodes} --seconds {args.seconds:g}`: "
        f"{os.cpu_count()} cores, measured in one run.",
        "",
        "| zone_update_substeps | position error after the ice run, mean / max (mm) | single env steps/s | batched env-steps/s (64 envs, 2 threads) |",
        "|---:|---|---:|---:|",
    ]
    ref = {(cm, s): braking_run(1, cm, s) for cm in ("point", "patch") for s in range(args.episodes)}
    for rate in RATES:
        err = [np.hypot(*(braking_run(rate, cm, s) - ref[cm, s])) * 1e3 for cm, s in ref]
        one = single_rate({"zone_update_substeps": rate}, args.seconds)
        many = batch_rate({"zone_update_substeps": rate}, args.seconds)
        lines.append(f"| {rate} | {np.mean(err):.2f} / {np.max(err):.2f} | {one:.0f} | {many:.0f} |")
        print(lines[-1], flush=True)
    one = single_rate({"friction_zones": None}, args.seconds)
    many = batch_rate({"friction_zones": None}, args.seconds)
    lines.append(f"| no zones (GimBallFast-v0) | – | {one:.0f} | {many:.0f} |")
    write_report(OUT, lines)


if __name__ == "__main__":
    main()
