"""Where the time of a batched GimBall step goes: MuJoCo, the task, its resets, the vector env.

    python benchmarks/profile_step.py [--seconds 4] [--n 1 8 64 256]   # -> benchmarks/results/profile_step.md

SB3's ``GimBallVecEnv`` (2 threads) steps N robots with random actions (their episodes end
and reset as training's do), for ``--seconds`` per N after a warm-up, in one run.  Each step's
time is split by timing, inside that same run, the calls it makes:

- **MuJoCo**: ``Batch.step``, and ``Batch.reset``/``Batch.forward`` of the resets;
- **task step**: ``Tasks.step``, the task's per-step numpy (observation, reward, termination,
  info, the path lookups of ``PathTable``);
- **task resets**: the rest of ``reset_envs`` (``Tasks.deal`` and ``Tasks.begin``: a new path,
  its speed profile, the start state; mostly Python);
- **vector env**: everything else, SB3's per-env info dicts, the autoreset bookkeeping, the
  action check.

The last column is the env's own time per batch step (everything but MuJoCo).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from gimball_env.files import write_report

OUT = Path(__file__).resolve().parent / "results" / "profile_step.md"


class _Clock:
    """Adds up the seconds spent in the wrapped callables, by name."""

    def __init__(self):
        self.seconds = {}

    def wrap(self, name, fn):
        def timed(*args, **kwargs):
            t = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - t

        return timed


def profile(n: int, seconds: float, nthread: int = 2) -> dict:
    from gimball_env.sb3 import GimBallVecEnv

    venv = GimBallVecEnv(n, nthread=nthread)
    e = venv.engine
    clock = _Clock()
    batch = e.batch

    class Timed:  # the batch's calls, timed
        def __getattr__(self, name):
            attr = getattr(batch, name)
            return clock.wrap("mujoco", attr) if name in ("step", "reset", "forward") else attr

    e.batch = Timed()
    e.tasks.step = clock.wrap("task", e.tasks.step)
    reset_envs = e.reset_envs

    def resets(ids):  # its own time: less the Batch.reset/forward inside it
        before, t = clock.seconds.get("mujoco", 0.0), time.perf_counter()
        out = reset_envs(ids)
        inside = clock.seconds.get("mujoco", 0.0) - before
        clock.seconds["resets"] = clock.seconds.get("resets", 0.0) + time.perf_counter() - t - inside
        return out

    e.reset_envs = resets
    rng = np.random.default_rng(0)
    venv.seed(0)
    venv.reset()
    for _ in range(5):
        venv.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32))
    clock.seconds.clear()
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        venv.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32))
        steps += 1
    total = time.perf_counter() - t0
    venv.close()
    s = clock.seconds
    parts = {key: s.get(key, 0.0) for key in ("mujoco", "task", "resets")}
    parts["vector env"] = total - sum(parts.values())
    return {
        "n": n,
        "steps": steps,
        "step_ms": 1e3 * total / steps,
        "shares": {k: v / total for k, v in parts.items()},
        "own_ms": 1e3 * (total - parts["mujoco"]) / steps,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--n", type=int, nargs="+", default=[1, 8, 64, 256])
    args = ap.parse_args(argv)
    rows = []
    for n in args.n:
        r = profile(n, args.seconds)
        rows.append(r)
        print(
            f"N = {n}: {r['step_ms']:.2f} ms per step, " + ", ".join(f"{k} {v:.1%}" for k, v in r["shares"].items()),
            flush=True,
        )
    lines = [
        "# Where a batched step's time goes",
        "",
        f"`python benchmarks/profile_step.py --seconds {args.seconds:g} --n {' '.join(map(str, args.n))}`: "
        f"SB3 GimBallVecEnv, 2 threads, random actions (episodes end and reset), {os.cpu_count()} cores, "
        "measured in one run (benchmarks/profile_step.py's doc says what each column holds).",
        "",
        "| N | step (ms) | MuJoCo | task step | task resets | vector env | env's own time per step (ms) |",
        "|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        sh = r["shares"]
        lines.append(
            f"| {r['n']} | {r['step_ms']:.2f} | {sh['mujoco']:.1%} | {sh['task']:.1%} | {sh['resets']:.1%} "
            f"| {sh['vector env']:.1%} | {r['own_ms']:.3f} |"
        )
    write_report(OUT, lines)


if __name__ == "__main__":
    main()
