"""The single env's step time now against an earlier commit's, paired in one run.

    python benchmarks/env_step_paired.py --before 366bf44            # -> benchmarks/results/env_step_paired.md
    python benchmarks/env_step_paired.py --before HEAD~3 --rounds 9 --steps 2000 --out /tmp/p.md

A refactor must not slow the single env (issue "A codebase the next maintainer can live in").
Timings on a shared machine drift by more than the difference sought, so the two versions are
measured in alternation: ``--rounds`` rounds, each timing ``--steps`` ``env.step`` calls of
``gym.make(ENV_ID)`` (fixed actions after one reset, seed 0) in a fresh process of each version,
the order within a round alternating; each time is the process's CPU time (``time.process_time``:
the single env runs on one thread, and a process's CPU time moves less than its wall time when
something else runs beside it). The earlier commit runs from a temporary ``git worktree``
(removed after), the same interpreter and packages. Each round gives a ratio (now / before);
the table has every round and their median, which a load change during one round moves little.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from gimball_env.cli import ArgumentParser, UsageError, run as run_cli  # noqa: E402
from gimball_env.files import atomic_write_text  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "env_step_paired.md"
ENV_IDS = ("GimBall-v0", "GimBallFast-v2")  # (both registered at the commits compared)

# run in a fresh interpreter with the checkout first on sys.path: microseconds per env.step
_TIMER = """
import sys, time
sys.path.insert(0, sys.argv[1])
import gymnasium as gym, numpy as np, gimball_env
assert gimball_env.__file__.startswith(sys.argv[1]), gimball_env.__file__
env = gym.make(sys.argv[2])
env.reset(seed=0)
a = np.array([0.5, 0.2], dtype=np.float32)
for _ in range(200):
    env.step(a)
n = int(sys.argv[3])
t = time.process_time()
for _ in range(n):
    _, _, term, trunc, _ = env.step(a)
    if term or trunc:
        env.reset(seed=0)
print((time.process_time() - t) / n * 1e6)
"""


def _time(checkout: Path, env_id: str, steps: int) -> float:
    out = subprocess.run(
        [sys.executable, "-c", _TIMER, str(checkout), env_id, str(steps)], capture_output=True, text=True, cwd="/"
    )
    if out.returncode != 0:
        raise RuntimeError(f"timing {env_id} at {checkout} failed: {out.stderr.strip().splitlines()[-1:]}")
    return float(out.stdout.strip().splitlines()[-1])


def measure(before: str, rounds: int, steps: int, env_ids=ENV_IDS) -> dict:
    """{env id: [(before µs, now µs), ...]} over ``rounds`` alternating rounds."""
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "before"
        add = subprocess.run(
            ["git", "worktree", "add", "--detach", str(old), before], cwd=ROOT, capture_output=True, text=True
        )
        if add.returncode != 0:
            raise UsageError(f"--before: git cannot check out {before!r} ({add.stderr.strip()})")
        try:
            out = {}
            for env_id in env_ids:
                pairs = []
                for r in range(rounds):
                    first, second = (old, ROOT) if r % 2 == 0 else (ROOT, old)
                    t = {first: _time(first, env_id, steps), second: _time(second, env_id, steps)}
                    pairs.append((t[old], t[ROOT]))
                out[env_id] = pairs
            return out
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(old)], cwd=ROOT, capture_output=True)


def main(argv=None):
    ap = ArgumentParser(prog="python benchmarks/env_step_paired.py", description=__doc__.splitlines()[0])
    ap.add_argument("--before", required=True, metavar="REV", help="the earlier commit")
    ap.add_argument("--rounds", type=int, default=7, help="alternating rounds (default 7)")
    ap.add_argument("--steps", type=int, default=3000, help="env.step calls timed per process (default 3000)")
    ap.add_argument("--out", type=Path, default=OUT, help=f"the table (default {OUT.relative_to(ROOT)})")
    a = ap.parse_args(argv)

    def go(_):
        if a.rounds < 1 or a.steps < 1:
            raise UsageError(f"--rounds and --steps must be >= 1, got {a.rounds} and {a.steps}")
        results = measure(a.before, a.rounds, a.steps)
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True)
        lines = [
            f"# env.step now ({head.stdout.strip()}, with the working tree's changes) against {a.before}, paired",
            "",
            f"`python benchmarks/env_step_paired.py --before {a.before} --rounds {a.rounds} --steps {a.steps}` "
            "(see its docstring): CPU µs per `env.step` of `gym.make(ENV_ID)`, each round timing both versions in "
            "fresh processes, alternately first.",
            "",
            "| env | round | before (µs) | now (µs) | now / before |",
            "|---|---:|---:|---:|---:|",
        ]
        for env_id, pairs in results.items():
            lines += [f"| {env_id} | {i + 1} | {b:.1f} | {n:.1f} | {n / b:.3f} |" for i, (b, n) in enumerate(pairs)]
        lines += [""]
        for env_id, pairs in results.items():
            lines.append(f"- {env_id}: median now / before {statistics.median(n / b for b, n in pairs):.3f}.")
        atomic_write_text(a.out, "\n".join(lines) + "\n")
        print("\n".join(lines))

    return run_cli("python benchmarks/env_step_paired.py", go, None)


if __name__ == "__main__":
    main()
