"""Does the exact steady turn (docs/physics.md (39)-(41)) move what the feasible profile plans with?

    python benchmarks/exact_turn_use.py            # writes benchmarks/results/exact_turn_use.md

The profile (gimball_env/reference.py) and the oracle take two relations from the paper's model:

- the lean for a curvature on a point contact, ``lean_for_curvature``: (17) solved for the lean
  with the pendulum's own inertia as Ipz;
- the steady lean the pendulum holds at full tilt, the fit lean = sin(beta_max) / (1 + v^2 / V0^2)
  (``V0_SQ``, ``SIN_BETA_MAX``), which caps the speed on a bend (``LEAN_MARGIN``).

This solves the exact steady turn (``analytic.exact_steady_turn``, no vertical momentum: the
paper's assumption, what a plan can know) for each and gives the difference: the lean for a
curvature at the speeds and curvatures the tasks use, and the full-tilt lean at each speed (the
lean at which the tilt command the exact model needs reaches 1), against the margins the profile
keeps (``FRICTION_MARGIN`` on friction, ``LEAN_MARGIN`` on the lean).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from scipy.optimize import brentq  # noqa: E402

from gimball_env import analytic as an  # noqa: E402
from gimball_env import reference as ref  # noqa: E402
from gimball_env.files import atomic_write_text  # noqa: E402
from gimball_env.params import RobotParams  # noqa: E402

ROBOT = RobotParams()


def largest_lean(speed: float) -> float:
    """Nearly the largest lean with a steady turn at ``speed`` (within 1 %): above it the
    pendulum cannot hold the lean (exact_steady_turn raises)."""
    hi = 1.2
    while True:
        try:
            an.exact_steady_turn(speed, hi, ROBOT)
            return hi
        except ValueError:
            hi *= 0.99


def exact_lean_for_curvature(kappa: float, speed: float) -> float | None:
    """The lean whose exact steady turn (point contact, H_Z = 0) at ``speed`` has curvature
    ``kappa``; None where no steady turn the pendulum can hold turns that tightly."""
    f = lambda th: 1.0 / an.exact_steady_turn(speed, th, ROBOT)["radius"] - kappa  # noqa: E731
    hi = largest_lean(speed)
    return brentq(f, 1e-4, hi, xtol=1e-12) if f(hi) > 0 else None


def exact_full_tilt_lean(speed: float) -> float:
    """The steady lean at which the exact model's tilt command reaches 1 (full tilt) at ``speed``."""
    return brentq(
        lambda th: an.exact_steady_turn(speed, th, ROBOT)["tilt_command"] - 1.0, 1e-3, largest_lean(speed), xtol=1e-12
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "exact_turn_use.md")
    args = ap.parse_args(argv)
    rows = []
    for speed in (0.3, 0.5, 0.7, 1.0):
        for kappa in (0.25, 0.5, 1.0):
            plan = ref.lean_for_curvature(kappa, "point", ROBOT)
            exact = exact_lean_for_curvature(kappa, speed)
            if exact is None:
                rows.append(f"| {speed:g} | {kappa:g} | {plan:.4f} | (no steady turn: beyond the pendulum's limit) | |")
                continue
            rows.append(f"| {speed:g} | {kappa:g} | {plan:.4f} | {exact:.4f} | {100 * (plan / exact - 1):+.2f} % |")
    lean_rows = []
    for speed in (0.3, 0.5, 0.7, 0.9, 1.1):
        fit = ref.SIN_BETA_MAX / (1.0 + speed**2 / ref.V0_SQ)
        exact = exact_full_tilt_lean(speed)
        lean_rows.append(f"| {speed:g} | {fit:.4f} | {exact:.4f} | {100 * (fit / exact - 1):+.2f} % |")
    text = (
        "# The exact steady turn against what the profile plans with\n\n"
        "Written by `python benchmarks/exact_turn_use.py` (the exact model: docs/physics.md (39)-(41), "
        "no vertical momentum).\n\n"
        "## The lean for a curvature (point contact)\n\n"
        "`lean_for_curvature` ((17) with the pendulum's own inertia, speed-free) against the exact steady turn's "
        "lean for the same curvature at each speed; the difference is the plan's lean over the exact one.\n\n"
        "| speed (m/s) | curvature (1/m) | planned lean (rad) | exact lean (rad) | planned / exact |\n|---|---|---|---|---|\n"
        + "\n".join(rows)
        + "\n\n## The lean at full tilt\n\n"
        f"The fit sin(beta_max) / (1 + v^2 / V0^2) (V0^2 = {ref.V0_SQ}, sin(beta_max) = {ref.SIN_BETA_MAX}) against "
        "the exact model's lean at a tilt command of 1.\n\n"
        "| speed (m/s) | fit (rad) | exact (rad) | fit / exact |\n|---|---|---|---|\n"
        + "\n".join(lean_rows)
        + f"\n\nThe profile's margins: FRICTION_MARGIN = {ref.FRICTION_MARGIN} (20 % of the friction held back), "
        f"LEAN_MARGIN = {ref.LEAN_MARGIN} (none on the lean).\n"
    )
    atomic_write_text(args.out, text)
    print(text)


if __name__ == "__main__":
    main()
