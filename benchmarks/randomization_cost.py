"""What robot randomisation (and the hardware kwargs) cost in env steps per second, against "none".

    python benchmarks/randomization_cost.py [--steps 3000] [--n 64] [--repeats 3]   # -> benchmarks/results/randomization_cost.md

GimBallFast-v2 under random actions, resetting when an episode ends (600 steps), for each
setting: the nominal robot (``robot_randomization="none"``), ``"mild"``, ``"hard"``, and
``"hard"`` with observation noise, latency and pushes (the robust baseline's training task).
The single env (``gym.make``) and SB3's batched ``GimBallVecEnv`` of ``--n`` robots on one
thread (as the baselines train), and the time of one reset of the single env (a randomised
reset writes the robot into the model and runs ``mj_setConst``). The settings are measured in
turn within each repeat, best of ``--repeats``, all in this one run: only the ratios to "none"
compare across machines. The hinges' dry friction (``joint_friction``, in "mild" and "hard")
adds two friction constraint rows to MuJoCo's solver, part of what it costs per step.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import gimball_env  # noqa: F401
from gimball_env.files import write_report
from gimball_env.sb3 import GimBallVecEnv

OUT = Path(__file__).resolve().parent / "results" / "randomization_cost.md"
ENV_ID = "GimBallFast-v2"
SETTINGS = {
    "none": {},
    "mild": {"robot_randomization": "mild"},
    "hard": {"robot_randomization": "hard"},
    "hard + noise, latency, pushes": {
        "robot_randomization": "hard",
        "observation_noise": 1.0,
        "action_latency": (0, 2),
        "pushes": 0.2,
    },
}


def single(kwargs: dict, steps: int) -> tuple[float, float]:
    """(steps/s, seconds per reset) of one gym.make env."""
    env = gym.make(ENV_ID, **kwargs)
    rng = np.random.default_rng(0)
    actions = (rng.uniform(-1, 1, (steps, 2)) * 0.5).astype(np.float32)
    env.reset(seed=0)
    t0 = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    t1 = time.perf_counter()
    resets = 20
    r0 = time.perf_counter()
    for s in range(resets):
        env.reset(seed=100 + s)
    r1 = time.perf_counter()
    env.close()
    return steps / (t1 - t0), (r1 - r0) / resets


def batched(kwargs: dict, steps: int, n: int) -> float:
    """env steps/s of SB3's GimBallVecEnv of n robots on one thread (same-step resets)."""
    venv = GimBallVecEnv.make(ENV_ID, n, nthread=1, **kwargs)
    venv.seed(0)
    venv.reset()
    rng = np.random.default_rng(0)
    batches = max(1, steps // n)
    actions = (rng.uniform(-1, 1, (batches, n, 2)) * 0.5).astype(np.float32)
    t0 = time.perf_counter()
    for a in actions:
        venv.step(a)
    t1 = time.perf_counter()
    venv.close()
    return batches * n / (t1 - t0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000, help="env steps per measurement")
    ap.add_argument("--n", type=int, default=64, help="robots in the batch")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    best = {name: {"single": 0.0, "reset": np.inf, "batched": 0.0} for name in SETTINGS}
    single(SETTINGS["none"], 200), batched(SETTINGS["none"], 2 * args.n, args.n)  # warm-up
    for _ in range(args.repeats):
        for name, kw in SETTINGS.items():  # in turn, so that the machine's drift meets every setting
            sps, reset = single(kw, args.steps)
            best[name]["single"] = max(best[name]["single"], sps)
            best[name]["reset"] = min(best[name]["reset"], reset)
            best[name]["batched"] = max(best[name]["batched"], batched(kw, args.steps * 4, args.n))
    base = best["none"]
    lines = [
        "# What robot randomisation costs in env steps per second",
        "",
        f"`python benchmarks/randomization_cost.py --steps {args.steps} --n {args.n} --repeats {args.repeats}` "
        f"on {platform.machine()}, {os.cpu_count()} CPUs (`{ENV_ID}`, random actions, resets when an episode "
        "ends; best of the repeats, every setting measured in turn within each repeat). Ratios to `none` are "
        "what compares across machines.",
        "",
        f"| setting | single env (steps/s) | vs none | one reset (ms) | vs none | batched, N = {args.n}, "
        "1 thread (steps/s) | vs none |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, b in best.items():
        lines.append(
            f"| {name} | {b['single']:.0f} | {b['single'] / base['single']:.2f} | {1e3 * b['reset']:.2f} | "
            f"{b['reset'] / base['reset']:.2f} | {b['batched']:.0f} | {b['batched'] / base['batched']:.2f} |"
        )
    write_report(args.out, lines)


if __name__ == "__main__":
    main()
