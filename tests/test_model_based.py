"""The non-learning baseline (agents.model_based): its analytic pieces and its constant."""

import math

import pytest

from agents import model_based as mb
from gimball_env.params import RobotParams

P = RobotParams()


def test_hard_coded_lean_constant_is_what_calibration_gives(capsys):
    """V0_SQ is printed by `python -m agents.model_based --calibrate` to 4 decimals;
    the constant in the code must be that number (a recalibrated model needs a new one)."""
    v0sq = mb.main(["--calibrate"])
    assert mb.V0_SQ == round(v0sq, 4)
    assert f"V0^2 = {mb.V0_SQ:.4f} m^2/s^2" in capsys.readouterr().out


def test_without_calibrate_it_prints_help_and_refuses_unknown_options(capsys, refused):
    assert mb.main([]) is None
    assert "--calibrate" in capsys.readouterr().out
    refused(mb.main, ["--calibrat", "x"], "python -m agents.model_based")


@pytest.mark.parametrize("kappa", [0.05, 0.5, 2.0])
def test_lean_for_curvature_solves_the_precession_models(kappa):
    """Patch: (6) tan(lean) = R kappa.  Point: (17) 1/r = I0 sin(lean) / (R cos(lean) J(lean)),
    J = I cos^2 + I0 sin^2 + I_p, solved by fixed point iteration; its residual,
    evaluated here from the formula, within 1e-6 of kappa (eight iterations of a
    contraction with factor ~0.2 at these leans)."""
    R, I0, I, Ip = P.radius, P.shell_axial_inertia, P.shell_transverse_inertia, P.pendulum_inertia
    patch = mb.lean_for_curvature(kappa, "patch", P)
    assert math.tan(patch) == pytest.approx(R * kappa, rel=1e-12)
    point = mb.lean_for_curvature(kappa, "point", P)
    J = I * math.cos(point) ** 2 + I0 * math.sin(point) ** 2 + Ip
    assert I0 * math.sin(point) / (R * math.cos(point) * J) == pytest.approx(kappa, rel=1e-6)
    assert point > patch  # the dynamic path needs more lean for the same curvature
    assert mb.lean_for_curvature(-kappa, "point", P) == -point  # mirror symmetric
    assert mb.lean_for_curvature(0.0, "point", P) == 0.0
