"""env.step time against frame_skip x raw mj_step time, next to Gymnasium's Hopper-v5.

    python benchmarks/env_step.py [--steps 3000] [--repeats 5]   # -> benchmarks/results/env_step.md

For each env: the time of env.step (through gym.make's wrappers, and on the
unwrapped env) over random actions, divided by the time of
mj_step(model, data, nstep=frame_skip) on the same model from the same
state with the same control (paired step by step), all measured in this one
run, best of ``--repeats``.  Ratios, not absolute times, are what compare
across machines.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

import gimball_env  # noqa: F401
from gimball_env.files import write_report

OUT = Path(__file__).resolve().parent / "results" / "env_step.md"


def measure(env_id: str, steps: int, repeats: int, **kwargs):
    """Paired timing: before each env.step the full physics state is saved; the
    raw reference steps a second MjData from that same state with the same
    (clipped) control, so both see the same contacts and solver work."""
    env = gym.make(env_id, **kwargs)
    u = env.unwrapped
    m = u.model
    raw = mujoco.MjData(m)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(m, spec))
    rng = np.random.default_rng(0)
    lo, hi = env.action_space.low, env.action_space.high
    best = {"wrapped": np.inf, "unwrapped": np.inf}
    for rep in range(repeats):
        for target, key in ((env, "wrapped"), (u, "unwrapped")):
            env.reset(seed=rep)
            t_env = t_raw = 0.0
            for i in range(steps):
                a = (rng.uniform(lo, hi) * 0.3).astype(np.float32)
                mujoco.mj_getState(m, u.data, state, spec)
                t0 = time.perf_counter()
                _, _, term, trunc, _ = target.step(a)
                t1 = time.perf_counter()
                mujoco.mj_setState(m, raw, state, spec)
                raw.ctrl[:] = np.clip(a, m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1])
                t2 = time.perf_counter()
                mujoco.mj_step(m, raw, nstep=u.frame_skip)
                t3 = time.perf_counter()
                t_env += t1 - t0
                t_raw += t3 - t2
                if term or trunc:
                    env.reset()
            best[key] = min(best[key], t_env / t_raw)
            best[key + "_us"] = 1e6 * t_env / steps
            best["raw_us"] = 1e6 * t_raw / steps
    env.close()
    return {
        "env": env_id,
        "frame_skip": u.frame_skip,
        "raw_us": best["raw_us"],
        "step_us": best["wrapped_us"],
        "unwrapped_us": best["unwrapped_us"],
        "ratio": best["wrapped"],
        "ratio_unwrapped": best["unwrapped"],
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    rows = [
        measure("GimBall-v0", args.steps, args.repeats),
        measure("GimBall-v0", args.steps, args.repeats, contact_model="patch"),
        measure("Hopper-v5", args.steps, args.repeats),
    ]
    rows[1]["env"] = "GimBall-v0 (patch)"
    lines = [
        "# env.step against raw MuJoCo",
        "",
        f"`python benchmarks/env_step.py --steps {args.steps} --repeats {args.repeats}` (best of {args.repeats}; "
        f"{os.cpu_count()} CPU cores, Python {platform.python_version()}, MuJoCo {mujoco.__version__}).",
        "",
        "| env | frame_skip | frame_skip × mj_step (µs) | env.step (µs) | env steps/s | ratio (gym.make) | ratio (unwrapped) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['env']} | {r['frame_skip']} | {r['raw_us']:.0f} | {r['step_us']:.0f} | {1e6 / r['step_us']:.0f} "
            f"| {r['ratio']:.3f} | {r['ratio_unwrapped']:.3f} |"
        )
    write_report(OUT, lines)


if __name__ == "__main__":
    main()
