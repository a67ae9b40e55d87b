"""Cells per second of the slip sweep's backends on one grid, measured in one run.

    python benchmarks/sweep_backends.py [--ray]

Grid: 10 mu x 5 contacts x (circle, brake) = 100 cells (98 valid: two patches
fall below MuJoCo's torsion floor at the lowest mu), 10 s each on the lean rig.
"""

from __future__ import annotations

import argparse
import os
import time

from gimball_env import slip_sweep as sw

MUS = [0.05, 0.07, 0.1, 0.14, 0.2, 0.28, 0.4, 0.56, 0.8, 1.0]
CONTACTS = ["point", "patch:0.5", "patch:1", "patch:2", "patch:4"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ray", action="store_true", help="also time a local Ray instance")
    ap.add_argument("--duration", type=float, default=10.0)
    args = ap.parse_args()
    cells = sw.make_grid(MUS, CONTACTS, ["circle", "brake"], duration=args.duration)
    n = os.cpu_count()
    print(f"{len(cells)} cells x {args.duration:g} s on {n} cores")
    print("| backend | wall (s) | cells/s |")
    print("|---|---|---|")
    backends = [("rollout", {"workers": n}), ("rollout, 1 thread", {"workers": 1}), ("process", {"workers": n})]
    if args.ray:
        import ray

        ray.init(num_cpus=n, include_dashboard=False, log_to_driver=False)
        backends.append(("ray", {"workers": n}))
    for name, kw in backends:
        t0 = time.perf_counter()
        sw.run_sweep(cells, backend=name.split(",")[0], progress=False, **kw)
        wall = time.perf_counter() - t0
        print(f"| {name} | {wall:.1f} | {len(cells) / wall:.1f} |", flush=True)


if __name__ == "__main__":
    main()
