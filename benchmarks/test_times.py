"""How long the two test tiers take: the edit loop (`pytest -m "not slow"`) and the whole suite (`pytest`).

    MUJOCO_GL=egl python benchmarks/test_times.py          # -> benchmarks/results/test_times.md

Each tier runs once, in a subprocess of this interpreter, one after the other (nothing else
should run beside it); the table gives its command, how many tests passed and its wall time,
and then each tier's slowest tests (pytest's ``--durations``: setup, call and teardown apart),
which is where to look when a tier outgrows its budget (docs/testing.md). README.md and
docs/testing.md quote the first table (tests/test_docs.py checks that they do).
"""

from __future__ import annotations

import os
import platform
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from gimball_env.files import write_report  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "test_times.md"
# the test that checks the docs against this script's table is left out of the measurement (it
# cannot pass before the table exists): one test fewer than the tier holds
SELF = "tests/test_docs.py::test_the_test_times_quoted_are_the_stored_measurement"
# both tiers on both cores (pytest-xdist, a file per worker: pyproject's --dist loadfile), the whole
# suite as the README and .ci/run run it
TIERS = (("fast tier", ["-n", "2", "-m", "not slow"]), ("whole suite", ["-n", "2"]))
SLOWEST = 12  # tests listed per tier
DURATION = re.compile(r"^(\d+\.\d+)s (setup|call|teardown)\s+(.+)$")


def run(args: list[str]) -> tuple[int, float, str, list[tuple[float, str, str]]]:
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    t0 = time.perf_counter()
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "--deselect",
            SELF,
            f"--durations={SLOWEST}",
            *args,
        ],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - t0
    tail = p.stdout.strip().splitlines()[-1] if p.stdout.strip() else ""
    if p.returncode != 0:
        failed = [ln for ln in p.stdout.splitlines() if ln.startswith("FAILED")]
        raise SystemExit(
            f"benchmarks/test_times.py: pytest {' '.join(args)} failed ({tail}; {failed}); nothing written"
        )
    passed = int(re.search(r"(\d+) passed", tail).group(1))
    slowest = [
        (float(d.group(1)), d.group(2), d.group(3)) for ln in p.stdout.splitlines() if (d := DURATION.match(ln.strip()))
    ]
    return passed, wall, tail, slowest


def main():
    rows, slow = [], []
    for name, args in TIERS:
        passed, wall, tail, slowest = run(args)
        shown = "python -m pytest" + "".join(f" {a}" if " " not in a else f' "{a}"' for a in args)
        rows.append(f"| {name} | `{shown}` | {passed} | {wall:.0f} |")
        print(rows[-1], "--", tail, flush=True)
        slow += [
            "",
            f"The {name}'s {len(slowest)} slowest test phases:",
            "",
            "| s | phase | test |",
            "|---|---|---|",
            *(f"| {t:.1f} | {phase} | `{test}` |" for t, phase, test in slowest),
        ]
    lines = [
        "# Test tiers: wall time",
        "",
        f"`MUJOCO_GL=egl python benchmarks/test_times.py` ({os.cpu_count()} CPU cores, Python "
        f"{platform.python_version()}; each tier run once, one after the other, without the one test that "
        "checks this table).",
        "",
        "| tier | command | tests passed | wall (s) |",
        "|---|---|---|---|",
        *rows,
        *slow,
    ]
    write_report(OUT, lines)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
