"""A slip-sweep grid that mixes manoeuvres of different lengths, against its parts run alone.

    python benchmarks/sweep_mixed.py [--repeats 5]   # -> benchmarks/results/sweep_mixed.md

A batch of rig runs is stepped for its longest run, so a grid mixing 12 s circles and
ramps with onset scans (each 48 runs of 1.05 s) used to step the scans for 12 s.
``simulate.length_groups`` runs items of similar length together (within
``GROUP_WASTE``); this script times, in one run on the default ``process`` backend:
the mixed grid, each manoeuvre's cells alone (their sum is the reference), and the
mixed grid again with grouping switched off (GROUP_WASTE = 1: one group per batch,
the old behaviour).  It also checks that the mixed grid's rows equal the parts' rows.

The three are timed ``--repeats`` times in interleaved rounds, and the table gives each
round's ratio with their median and range: a sweep of a few seconds on this machine varies
by tens of percent between runs (0.89x and 1.37x an hour apart), so a single ratio is not
evidence of a regression.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="interleaved rounds of the three timings")
    args = ap.parse_args(argv)
    mixed = sw.make_grid(MUS, CONTACTS, MANOEUVRES, duration=12.0)
    parts = {m: sw.make_grid(MUS, CONTACTS, [m], duration=12.0) for m in MANOEUVRES}
    rounds, identical = [], True
    for _ in range(args.repeats):
        t_mixed, rows_mixed = timed(mixed)
        t_parts, rows_parts = {}, {}
        for m, cells in parts.items():
            t_parts[m], rows = timed(cells)
            rows_parts.update({r["cell"]: r for r in rows})
        simulate.GROUP_WASTE = 1.0  # the old behaviour: every batch stepped for its longest run
        t_old, rows_old = timed(mixed)
        simulate.GROUP_WASTE = 0.2
        identical &= all(same(r, rows_parts[r["cell"]]) for r in rows_mixed) and all(
            same(a, b) for a, b in zip(rows_mixed, rows_old)
        )
        rounds.append((t_parts, t_mixed, t_old))
        print(
            f"round {len(rounds)}: parts {sum(t_parts.values()):.1f} s, mixed {t_mixed:.1f} s, ungrouped {t_old:.1f} s",
            flush=True,
        )
    n = len(mixed)
    lines = [
        "# Slip sweep: a mixed grid against its parts",
        "",
        f"`python benchmarks/sweep_mixed.py --repeats {args.repeats}`: {n} cells ({len(MUS)} mu x "
        f"{len(CONTACTS)} contacts x {', '.join(MANOEUVRES)}; 12 s runs, onset scans of 48 runs of 1.05 s), "
        f"default `process` backend, {os.cpu_count()} cores, {args.repeats} interleaved rounds in one run.",
        "",
        "| round | "
        + " | ".join(f"{m} alone (s)" for m in MANOEUVRES)
        + " | sum of the parts (s) | mixed, grouped (s) | mixed, one group per batch (s) | parts / mixed "
        "| parts / ungrouped |",
        "|---:|" + "---:|" * (len(MANOEUVRES) + 5),
    ]
    ratios, before = [], []
    for k, (t_parts, t_mixed, t_old) in enumerate(rounds, 1):
        total = sum(t_parts.values())
        ratios.append(total / t_mixed)
        before.append(total / t_old)
        lines.append(
            f"| {k} | "
            + " | ".join(f"{t_parts[m]:.1f}" for m in MANOEUVRES)
            + f" | {total:.1f} | {t_mixed:.1f} | {t_old:.1f} | {ratios[-1]:.2f} | {before[-1]:.2f} |"
        )
    lines += [
        "",
        f"Mixed against the sum of its parts: **{statistics.median(ratios):.2f}x** (median of "
        f"{len(ratios)} rounds, range {min(ratios):.2f}-{max(ratios):.2f}; one group per batch: "
        f"{statistics.median(before):.2f}x, {min(before):.2f}-{max(before):.2f}). Rows of the mixed grid "
        f"identical to the parts' and to the ungrouped run's in every round: {identical}.",
    ]
    write_report(OUT, lines)


if __name__ == "__main__":
    main()
