"""env.step time against frame_skip x raw mj_step time, next to Gymnasium's Hopper-v5.

    python benchmarks/env_step.py [--steps 3000] [--repeats 5]

For each env: the time of env.step (through gym.make's wrappers, and on the
unwrapped env) over random actions, divided by the time of
mj_step(model, data, nstep=frame_skip) on the same model, all measured in
this one run, interleaved, best of ``--repeats``.  Ratios, not absolute
times, are what compare across machines.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import mujoco
import numpy as np

import gimball_env  # noqa: F401


def _time(fn, n):
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n


def measure(env_id: str, steps: int, repeats: int, **kwargs):
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    u = env.unwrapped
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, *env.action_space.shape)).astype(np.float32) * 0.3

    def run(e):
        i = [0]

        def step():
            _, _, term, trunc, _ = e.step(actions[i[0] % steps])
            i[0] += 1
            if term or trunc:
                e.reset()

        return step

    m, d = u.model, u.data
    raw_d = mujoco.MjData(m)
    raw_d.qpos[:] = d.qpos
    best = {"wrapped": np.inf, "unwrapped": np.inf, "raw": np.inf}
    for _ in range(repeats):
        env.reset(seed=0)
        best["wrapped"] = min(best["wrapped"], _time(run(env), steps))
        env.reset(seed=0)
        best["unwrapped"] = min(best["unwrapped"], _time(run(u), steps))
        mujoco.mj_resetData(m, raw_d)
        raw_d.qpos[:] = u.init_qpos
        raw_d.ctrl[:] = actions[0]
        best["raw"] = min(best["raw"], _time(lambda: mujoco.mj_step(m, raw_d, nstep=u.frame_skip), steps))
    env.close()
    return {
        "env": env_id,
        "frame_skip": u.frame_skip,
        "raw_us": 1e6 * best["raw"],
        "step_us": 1e6 * best["wrapped"],
        "unwrapped_us": 1e6 * best["unwrapped"],
        "ratio": best["wrapped"] / best["raw"],
        "ratio_unwrapped": best["unwrapped"] / best["raw"],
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
    print("| env | frame_skip | frame_skip x mj_step (us) | env.step (us) | ratio (gym.make) | ratio (unwrapped) |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['env']} | {r['frame_skip']} | {r['raw_us']:.0f} | {r['step_us']:.0f} | {r['ratio']:.3f} | {r['ratio_unwrapped']:.3f} |")


if __name__ == "__main__":
    main()
