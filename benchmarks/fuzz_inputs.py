"""Fuzz every input a user can get wrong, and count what did not behave as documented.

    python benchmarks/fuzz_inputs.py [--scale 50]   # -> benchmarks/results/fuzz_inputs.md

Runs the property-based tests of the inputs (``tests/test_env_input.py``,
``tests/test_cli_input.py``) with ``--scale`` times their CI example counts,
plus their explicit cases, and writes how many inputs each tried and how many
ended in anything but the documented behaviour:

- env kwargs: an invalid one raises TypeError/ValueError naming the parameter;
  a valid set runs 50 steps with finite observations and rewards, or truncates
  with ``sim_unstable``;
- actions: an invalid one raises naming ``action`` and leaves the simulation untouched;
- command lines: a mistake prints one line ``<prog>: error: ...``, exits 2, writes nothing.

Hypothesis stops a test at its first failing input (and shrinks it), so a
failure is reported with the input; the target is 0.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TESTS = ["tests/test_env_input.py", "tests/test_cli_input.py"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=int, default=50, help="times the CI example counts")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "fuzz_inputs.md")
    args = ap.parse_args()
    env = {**os.environ, "GIMBALL_FUZZ_SCALE": str(args.scale), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    t0 = time.time()
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            *TESTS,
            "-rA",
            "--hypothesis-show-statistics",
            "--hypothesis-seed=0",
        ],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
    )
    wall = time.time() - t0
    out = proc.stdout
    rows = []
    # hypothesis statistics: "<test id>:\n\n  - during generate phase ...\n    - N passing, M failing, K invalid"
    for block in re.split(r"\n(?=tests/\S+::\S+:\n)", out):
        m = re.match(r"(tests/\S+::(\S+)):\n", block)
        if not m:
            continue
        counts = [tuple(map(int, c)) for c in re.findall(r"(\d+) passing, (\d+) failing", block)]
        passing, failing = (sum(c[0] for c in counts), sum(c[1] for c in counts)) if counts else (0, 0)
        rows.append((m.group(2), passing + failing, failing))
    explicit = re.findall(r"^(PASSED|FAILED) (tests/\S+)", out, re.M)
    param = [(s, t) for s, t in explicit if "[" in t]  # the parametrized explicit cases (inputs that once failed)
    tried = sum(r[1] for r in rows) + len(param)
    wrong = sum(r[2] for r in rows) + sum(s == "FAILED" for s, _ in param)
    summary = re.findall(r"^=*\s*(\d+ passed.*?|\d+ failed.*?) in [\d.]+s", out, re.M)
    lines = [
        "# Input fuzz: inputs tried and inputs that did not behave as documented",
        "",
        f"Produced by `python benchmarks/fuzz_inputs.py --scale {args.scale}` ({wall:.0f} s on {os.cpu_count()} "
        f"cores; hypothesis seed 0; pytest: {summary[-1] if summary else proc.returncode}).",
        "",
        "| property test | inputs tried | not as documented |",
        "|---|---|---|",
        *(f"| `{name}` | {n} | {bad} |" for name, n, bad in rows),
        f"| explicit cases: inputs that once went wrong, `--help` of every CLI | {len(param)} "
        f"| {sum(s == 'FAILED' for s, _ in param)} |",
        f"| **all** | **{tried}** | **{wrong}** |",
        "",
    ]
    if proc.returncode != 0:
        lines += ["Failures:", "", "```", out[-6000:], "```", ""]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines))
    print("\n".join(lines))
    raise SystemExit(0 if proc.returncode == 0 else 1)


if __name__ == "__main__":
    main()
