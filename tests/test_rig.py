"""The ideal lean rig (gimball_env.rig): does it impose what it claims?

The rig holds the shell at a fixed lean theta, drives the spin omega(t) and
transmits no vertical torque.  Each claim against a hand computation from the
robot's numbers; the precession models themselves are checked against it in
tests/test_validation.py."""

import math

import numpy as np
import pytest

from gimball_env.params import ContactParams, RobotParams
from gimball_env.rig import YAW_FRAME_INERTIA, RigConfig, run_rig

P = RobotParams()


@pytest.fixture(scope="module")
def point_run():
    # 3 s of the paper's profile: 1 rad/s^2 for 1 s, then 1 rad/s
    return run_rig(RigConfig(theta=0.2), 3.0, contact=ContactParams("point", 1.0), record_every=0.01)


def test_the_drive_imposes_the_spin_profile(point_run):
    r = point_run
    past_start = r.t > 0.1  # the PD drive's start-up transient (kp 400, kv 20: ~0.05 s)
    omega = np.minimum(r.t, 1.0)  # omega(t) = a min(t, Ta)
    # the PD + feed-forward drive tracks within 2e-4 rad/s (measured 1.8e-4); 1e-3 is
    # 0.1 % of the 1 rad/s plateau, far below what moves the precession checks
    assert np.abs(r.spin_rate[past_start] - omega[past_start]).max() < 1e-3


def test_vertical_inertia_and_no_vertical_torque(point_run):
    """J = I cos^2 + I0 sin^2 (+ the yaw frame's 1e-9); a point contact and the
    carriage exert no vertical torque, so H_Z = I0 omega sin(theta) - Omega J stays
    0 from rest: Omega = I0 omega sin(theta) / J at every instant (to rounding)."""
    r = point_run
    I, I0, th = P.shell_transverse_inertia, P.shell_axial_inertia, 0.2
    J = I * math.cos(th) ** 2 + I0 * math.sin(th) ** 2 + YAW_FRAME_INERTIA
    assert r.J == pytest.approx(J, rel=1e-12) and r.I0 == I0
    # measured 1.3e-15 rad/s: momentum conservation holds to rounding in this rig
    np.testing.assert_allclose(r.yaw_rate, I0 * r.spin_rate * math.sin(th) / J, rtol=0, atol=1e-9)


def test_the_ball_rolls_at_R_omega_cos_theta(point_run):
    """The contact point lies R cos(theta) from the tilted axle: rolling without slip
    moves the centre at R omega cos(theta).  Velocity by central differences of the
    recorded position (10 ms apart): 1e-3 m/s leaves room for the difference
    quotient at the profile's corner (measured 5.5e-4)."""
    r = point_run
    v = np.hypot(np.gradient(r.x, r.t), np.gradient(r.y, r.t))
    inner = slice(15, -5)  # past the start-up, away from the array ends
    np.testing.assert_allclose(v[inner], P.radius * r.spin_rate[inner] * math.cos(0.2), rtol=0, atol=1e-3)


def test_a_patch_holds_the_kinematic_precession():
    """With a 20 mm patch at mu = 1 the spin does not slip: Omega = omega sin(theta),
    spin_slip ~ 0 (measured 2.5e-8 rad/s; 1e-5 is MuJoCo's soft-contact creep scale)."""
    r = run_rig(RigConfig(theta=0.2), 2.0, contact=ContactParams("patch", 1.0, 0.02), record_every=0.01)
    past_start = r.t > 0.1
    assert np.abs(r.spin_slip[past_start]).max() < 1e-5
    np.testing.assert_allclose(r.spin_slip, r.yaw_rate - r.spin_rate * math.sin(0.2), rtol=0, atol=1e-15)
