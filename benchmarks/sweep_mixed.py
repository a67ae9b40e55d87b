"""A slip-sweep grid that mixes manoeuvres of different lengths, against its parts run alone.

    python benchmarks/sweep_mixed.py   # -> benchmarks/results/sweep_mixed.md

A batch of rig runs is stepped for its longest run, so a grid mixing 12 s circles and
ramps with onset scans (each 48 runs of 1.05 s) used to step the scans for 12 s.
``simulate.length_groups`` runs items of similar length together (within
``GROUP_WASTE``); this script times, in one run on the default ``process`` backend:
the mixed grid, each manoeuvre's cells alone (their sum is the reference), and the
mixed grid again with grouping switched off (GROUP_WASTE = 1: one group per batch,
the old behaviour).  It also checks that the mixed grid's rows equal the parts' rows.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path

from gimball_env import slip_sweep as sw
from gimball_env.files import write_report
from gimball_env.slip_sweep import simulate

OUT = Path(__file__).resolve().parent / "results" / "sweep_mixed.md"
MUS = [0.07, 0.14, 0.28, 0.56, 1.0]
CONTACTS = ["point", "patch:1", "patch:4"]
MANOEUVRES = ["circle", "ramp", "onset"]


def timed(cells):
    t0 = time.perf_counter()
    rows = sw.run_sweep(cells, progress=False)
    return time.perf_counter() - t0, rows


def same(a, b):
    for k in sw.COLUMNS:
        x, y = a[k], b[k]
        if not ((isinstance(x, float) and math.isnan(x) and isinstance(y, float) and math.isnan(y)) or x == y):
            return False
    return True


def main():
    mixed = sw.make_grid(MUS, CONTACTS, MANOEUVRES, duration=12.0)
    parts = {m: sw.make_grid(MUS, CONTACTS, [m], duration=12.0) for m in MANOEUVRES}
    t_mixed, rows_mixed = timed(mixed)
    t_parts, rows_parts = {}, {}
    for m, cells in parts.items():
        t_parts[m], rows = timed(cells)
        rows_parts.update({r["cell"]: r for r in rows})
    simulate.GROUP_WASTE = 1.0  # the old behaviour: every batch stepped for its longest run
    t_old, rows_old = timed(mixed)
    simulate.GROUP_WASTE = 0.2
    identical = all(same(r, rows_parts[r["cell"]]) for r in rows_mixed) and all(
        same(a, b) for a, b in zip(rows_mixed, rows_old))
    total = sum(t_parts.values())
    n = len(mixed)
    lines = ["# Slip sweep: a mixed grid against its parts", "",
             f"`python benchmarks/sweep_mixed.py`: {n} cells ({len(MUS)} mu x {len(CONTACTS)} contacts x "
             f"{', '.join(MANOEUVRES)}; 12 s runs, onset scans of 48 runs of 1.05 s), default `process` backend, "
             f"{os.cpu_count()} cores, measured in one run.", "",
             "| run | wall (s) | cells/s |", "|---|---:|---:|"]  # fmt: skip
    for m in MANOEUVRES:
        lines.append(f"| {m} cells alone | {t_parts[m]:.1f} | {len(parts[m]) / t_parts[m]:.2f} |")
    lines += [f"| sum of the parts | {total:.1f} | {n / total:.2f} |",
              f"| mixed grid, grouped by length | {t_mixed:.1f} | {n / t_mixed:.2f} |",
              f"| mixed grid, one group per batch (before) | {t_old:.1f} | {n / t_old:.2f} |", "",
              f"Mixed against the sum of its parts: **{total / t_mixed:.2f}x** (before: {total / t_old:.2f}x). "
              f"Rows of the mixed grid identical to the parts' and to the ungrouped run's: {identical}."]  # fmt: skip
    write_report(OUT, lines)


if __name__ == "__main__":
    main()
