"""The non-learning baseline (agents.model_based): its analytic pieces and its constant."""

import math

import pytest

from agents import model_based as mb
from gimball_env.params import RobotParams

P = RobotParams()


@pytest.mark.slow  # (the calibration's closed-loop circles: 4 s; docs/testing.md)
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


def test_the_oracle_plans_with_the_drawn_robot_and_the_datasheet_controller_with_the_nominal_one():
    """On a robot whose drive is 20 % slower (no-load speed), the oracle's steady drive command
    u = v / (R omega0) is the drawn robot's: 1.25 times what planning with the datasheet's
    omega0 gives for the same speed set-point (k_speed = 0 leaves the feed-forward alone)."""
    import gymnasium as gym
    import numpy as np

    import gimball_env  # noqa: F401
    from agents.evaluate import make_policy

    env = gym.make("GimBallFast-v2", robot_randomization={"drive_no_load_speed": (0.8, 0.8)})
    obs, _ = env.reset(seed=2)
    u = env.unwrapped
    assert u.robot.drive_no_load_speed == pytest.approx(0.8 * P.drive_no_load_speed, rel=1e-12)
    for _ in range(40):  # under way: the profile's set-point is well above 0
        obs, *_ = env.step(np.array([0.4, 0.0], np.float32))
    told, datasheet = make_policy("model-based"), make_policy("model-based-nominal")
    assert (told.told_robot, datasheet.told_robot, datasheet.name) == (True, False, "model-based-nominal")
    quiet = [mb.ModelBasedController(k_speed=0.0, told_robot=t) for t in (True, False)]  # feed-forward only
    a_told, a_sheet = (float(c(obs, u)[0]) for c in quiet)
    assert 0 < a_sheet < a_told < 1
    assert a_told / a_sheet == pytest.approx(1.0 / 0.8, rel=1e-6)  # (float32 actions: 1e-6)
    assert float(told(obs, u)[1]) == float(datasheet(obs, u)[1])  # the tilt reads nothing the drive changed


@pytest.mark.parametrize("offset", [0.15, -0.15])
def test_told_the_robot_the_oracle_cancels_a_pendulum_offset_along_the_axle(offset):
    """A pendulum whose centre of mass lies 15 % of l off its rod along the axle hangs as if
    tilted by atan(0.15) = 0.149 rad: the nominal robot's controller carries that as a steady
    lean error, 4-5 cm of mean cross-track on gentle 10 s episodes (measured 0.040-0.048 m);
    the oracle told the robot tilts back by it and tracks as on the nominal robot (measured
    0.010-0.014 m). Half the datasheet controller's error separates the two with margin."""
    from agents import protocol as pr
    from agents.rollout import play

    seeds = pr.held_out_set("GimBallFast-v2", {}, 2)["gentle"]
    kw = {
        "robot_randomization": {"pendulum_offset": (offset, offset)},
        "friction": 0.5,
        "contact_model": "point",
        "max_episode_seconds": 10.0,
    }
    cross = {
        told: max(
            pr.episode_metrics(ep)["cross_track"]
            for ep in play(mb.ModelBasedController(told_robot=told), "GimBallFast-v2", kw, seeds)
        )
        for told in (True, False)
    }
    assert cross[True] < 0.5 * cross[False] and cross[True] < 0.02
