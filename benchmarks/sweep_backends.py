"""Cells per second of the slip sweep's backends on one grid, measured in one run.

    python benchmarks/sweep_backends.py [--ray]   # -> benchmarks/results/sweep_backends.md

Grid: 10 mu x 5 contacts x (circle, brake) = 100 cells (98 valid: two patches
fall below MuJoCo's torsion floor at the lowest mu), 10 s each on the lean rig.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from gimball_env import slip_sweep as sw
from gimball_env.files import atomic_write_text

OUT = Path(__file__).resolve().parent / "results" / "sweep_backends.md"

MUS = [0.05, 0.07, 0.1, 0.14, 0.2, 0.28, 0.4, 0.56, 0.8, 1.0]
CONTACTS = ["point", "patch:0.5", "patch:1", "patch:2", "patch:4"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ray", action="store_true", help="also time a local Ray instance")
    ap.add_argument("--duration", type=float, default=10.0)
    args = ap.parse_args()
    cells = sw.make_grid(MUS, CONTACTS, ["circle", "brake"], duration=args.duration)
    n = os.cpu_count()
    lines = [
        "# Slip-sweep backends",
        "",
        f"`python benchmarks/sweep_backends.py{' --ray' if args.ray else ''} --duration {args.duration:g}`: "
        f"{len(cells)} cells x {args.duration:g} s on {n} cores, measured in one run.",
        "",
        "| backend | wall (s) | cells/s |",
        "|---|---|---|",
    ]
    print("\n".join(lines), flush=True)
    backends = [
        ("process (default)", {"workers": n}),
        ("rollout, 2 threads" if n == 2 else f"rollout, {n} threads", {"workers": n}),
        ("rollout, 1 thread", {"workers": 1}),
    ]
    if args.ray:
        import ray

        ray.init(num_cpus=n, include_dashboard=False, log_to_driver=False)
        backends.append((f"ray (local, {n} CPUs)", {"workers": n}))
    for name, kw in backends:
        t0 = time.perf_counter()
        sw.run_sweep(cells, backend=name.split(" ")[0].rstrip(","), progress=False, **kw)
        wall = time.perf_counter() - t0
        lines.append(f"| {name} | {wall:.1f} | {len(cells) / wall:.1f} |")
        print(lines[-1], flush=True)
    atomic_write_text(OUT, "\n".join(lines) + "\n")  # printed row by row above
    print(f"wrote {OUT}", file=sys.stderr)


if __name__ == "__main__":
    main()
