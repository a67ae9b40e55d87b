"""The exact steady turn (docs/physics.md (39)-(41), analytic.exact_steady_turn) against the
paper's equations in its limits, against MuJoCo's own angular momentum at a hand-set state, and
against the free robot's steady turns on two cells of the validation grid."""

import math

import mujoco
import numpy as np
import pytest

from gimball_env import analytic as an
from gimball_env import validation as val
from gimball_env.model import PENDULUM, SHELL, build_model
from gimball_env.params import YOKE_INERTIA, ContactParams, RobotParams

P = RobotParams()
I0, I, R = P.shell_axial_inertia, P.shell_transverse_inertia, P.radius


@pytest.mark.parametrize(
    "speed, lean, H", [(0.5, 0.1, 0.0), (0.9, 0.3, 0.0), (0.4, 0.7, 0.0), (0.8, 0.2, -4e-4), (0.8, -0.2, 4e-4)]
)
def test_the_exact_turn_is_15_and_17_with_the_poses_inertia(speed, lean, H):
    """Its precession is (15) (with the momentum it is given, (38)) and its radius (17), evaluated
    here from the paper's J = I cos^2 + I0 sin^2 + Ipz with the Ipz of its own pose, written out:
    the check that the bodies' momenta it sums are the paper's J (a slip in a cross product, the
    yoke or the pendulum's own inertia left out, shows here). Rounding only: rel 1e-10. Its Ipz
    lies between the pendulum hanging on the axle's vertical (Ip + yoke) and the paper's worst
    case, the pendulum horizontal (Ip + m l^2 + yoke); a mirrored lean mirrors the turn."""
    t = an.exact_steady_turn(speed, lean, vertical_momentum=H)
    th = abs(lean)
    omega = speed / (R * math.cos(th))
    J = I * math.cos(th) ** 2 + I0 * math.sin(th) ** 2 + t["Ipz"]
    expected = (I0 * omega * math.sin(lean) - H) / J  # (38); H = 0: (15)
    assert t["precession_rate"] == pytest.approx(expected, rel=1e-10)
    assert t["radius"] == pytest.approx(R * math.cos(th) * omega / expected, rel=1e-10)
    assert P.pendulum_inertia + YOKE_INERTIA < t["Ipz"] < P.pendulum_vertical_inertia + YOKE_INERTIA
    assert t["residual"] < 1e-9
    mirror = an.exact_steady_turn(speed, -lean, vertical_momentum=-H)
    assert mirror["radius"] == pytest.approx(-t["radius"], rel=1e-9) and mirror["side"] == pytest.approx(-t["side"])


@pytest.mark.parametrize("speed, lean, H", [(0.8, 0.2, 0.0), (0.5, 0.5, -3e-4), (0.3, 0.9, 2e-4)])
def test_the_side_balance_is_41_written_out(speed, lean, H):
    """GimBall's pendulum (no offsets) swings 0 in the steady turn and hangs at phi = side - lean
    from the vertical, where (41), written out here as a scalar from the paper's symbols, holds:
    m_p g l sin(phi) = Omega [(I0 omega - (I0 - I) Omega sin) cos + m_p l^2 Omega sin(phi) cos(phi)
    + M R v - m_p l (R Omega sin(phi) + v cos(phi))], and its Ipz is (40)'s Ip + I_yoke +
    m_p l^2 sin^2(phi). The model solves (39) as vectors; the two agree to rounding (1e-12 N m,
    1e-15 kg m^2)."""
    t = an.exact_steady_turn(speed, lean, vertical_momentum=H)
    mp, l, M = P.pendulum_mass, P.pendulum_length, P.total_mass
    omega, Om, phi = speed / (R * math.cos(lean)), t["precession_rate"], t["side"] - lean
    assert abs(t["swing"]) < 1e-12 and 0 < phi < math.pi / 2
    rhs = Om * (
        (I0 * omega - (I0 - I) * Om * math.sin(lean)) * math.cos(lean)
        + mp * l * l * Om * math.sin(phi) * math.cos(phi)
        + M * R * speed
        - mp * l * (R * Om * math.sin(phi) + speed * math.cos(phi))
    )
    assert mp * 9.81 * l * math.sin(phi) == pytest.approx(rhs, abs=1e-12)
    assert t["Ipz"] == pytest.approx(P.pendulum_inertia + YOKE_INERTIA + mp * l * l * math.sin(phi) ** 2, abs=1e-15)


def test_a_slow_turn_is_the_paper_with_the_pendulum_on_the_axis():
    """The paper's limit: rolling slowly, the moments (41) asks the pendulum to hold vanish as
    omega^2, so it hangs on the vertical through the ball centre (phi -> 0) and the exact turn is
    (17) with Ipz = Ip + I_yoke, the pendulum's mass on the axis adding nothing about the vertical.
    At 1 cm/s phi is ~1e-4 rad, so Ipz is within m l^2 phi^2 ~ 1e-10 of it and the radius within
    1e-8. (The shell alone, no pendulum, has no steady turn at a lean: nothing would hold it; it
    is (38)'s Ipz = 0.)"""
    t = an.exact_steady_turn(0.01, 0.2)
    assert abs(t["side"] - 0.2) < 1e-3  # the side angle is the lean: the pendulum straight down
    assert t["Ipz"] == pytest.approx(P.pendulum_inertia + YOKE_INERTIA, abs=1e-9)
    assert t["radius"] == pytest.approx(
        an.dynamic_path_radius(0.2, R, I, I0, P.pendulum_inertia + YOKE_INERTIA), rel=1e-8
    )


def test_the_patch_turn_is_the_kinematic_one():
    """On a patch that holds (no spin) the precession is (3)'s omega sin(theta) and the radius
    (6)'s R / tan(theta) (rel 1e-12: rounding); in the steady turn the floor then needs no
    vertical torque (the robot's vertical momentum is constant), only while it accelerates ((27))."""
    t = an.exact_steady_turn(0.7, 0.25, contact_model="patch")
    assert t["radius"] == pytest.approx(R / math.tan(0.25), rel=1e-12)
    assert abs(t["floor_torque"]) < 1e-12


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="contact_model"):
        an.exact_steady_turn(0.5, 0.2, contact_model="line")
    with pytest.raises(ValueError, match="lean"):
        an.exact_steady_turn(0.5, 0.0)
    with pytest.raises(ValueError, match="speed"):
        an.exact_steady_turn(-0.5, 0.2)
    with pytest.raises(ValueError, match="cannot hold that lean"):  # beyond the pendulum's limit
        an.exact_steady_turn(1.0, 0.4)


@pytest.mark.parametrize("offsets", [(0.0, 0.0), (0.012, -0.009)])
def test_the_exact_turns_momentum_is_mujocos_at_the_hand_set_state(offsets):
    """MuJoCo's model set by hand to the turn the model solved for (the shell leaning, the yoke and
    pendulum at the solved swing and side angles, the shell rolling and precessing, the yoke and
    pendulum turning with the frame): MuJoCo's own angular momentum about the ball centre
    (mj_subtreeAngmom about the centre of mass, moved to the centre with relative velocities) and
    its pendulum's centre of mass (xipos) are the model's, to 1e-9 (float64 rounding in two
    different sums). A robot with its pendulum off-centre (the randomised robots' offsets) holds
    the offsets' part; a flipped side angle or an offset left out moves the pendulum by
    centimetres."""
    robot = RobotParams(pendulum_offset_x=offsets[0], pendulum_offset_y=offsets[1])
    speed, lean = 0.7, 0.3
    t = an.exact_steady_turn(speed, lean, robot, vertical_momentum=-2e-4)
    omega, Omega = speed / (robot.radius * math.cos(lean)), t["precession_rate"]
    m = build_model(robot, ContactParams("point", 1.0))
    d = mujoco.MjData(m)
    # the shell turned -lean about the world x: its axle (local y) is (0, cos, -sin), left end down
    d.qpos[:7] = [0.0, 0.0, robot.radius, math.cos(lean / 2), -math.sin(lean / 2), 0.0, 0.0]
    axle = np.array([0.0, math.cos(lean), -math.sin(lean)])
    w = Omega * np.array([0.0, 0.0, 1.0]) + omega * axle
    rot = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(lean), math.sin(lean)], [0.0, -math.sin(lean), math.cos(lean)]])
    d.qvel[:6] = [speed, 0.0, 0.0, *(rot.T @ w)]
    d.qpos[7], d.qpos[8] = t["swing"], t["side"]
    d.qvel[6], d.qvel[7] = omega, 0.0  # the yoke turns back by the shell's roll: it precesses with the frame
    mujoco.mj_forward(m, d)
    mujoco.mj_subtreeVel(m, d)
    sh, pe = m.body(SHELL).id, m.body(PENDULUM).id
    np.testing.assert_allclose(d.xipos[pe] - d.xipos[sh], t["pendulum_centre"], atol=1e-12)
    res = np.zeros(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, sh, res, 0)
    G, vG, HG = d.subtree_com[sh], d.subtree_linvel[sh], d.subtree_angmom[sh]
    H = HG + m.body_subtreemass[sh] * np.cross(G - d.xipos[sh], vG - res[3:])
    np.testing.assert_allclose(H, t["momentum"], rtol=1e-9, atol=1e-12)
    assert -H[2] == pytest.approx(-2e-4, rel=1e-9)  # the vertical momentum it was given, in the paper's sign
    assert val.vertical_momentum(m, d, sh) == pytest.approx(-H[2], rel=1e-12)


def test_the_exact_turn_is_the_free_robots_on_two_grid_cells():
    """Two cells of `python -m gimball_env.validation`'s free-robot grid (point contact, mu = 1,
    2 ms): a middle one and full tilt at the slowest drive (the largest lean, 0.71 rad). The
    exact model at MuJoCo's measured speed, lean and vertical momentum gives its steady radius
    within the issue's 0.1 % (measured 0.021 % and 0.074 %: the nutation the 6 s average leaves);
    the tilt command it solves for to hold the turn is the one the robot was given, within 0.02
    (measured 0.001 and 0.014: the servo's command is the pose checked independently of the
    radius); (17) with the pose's Ipz is off by more than 0.3 % (measured 0.37 %, 0.61 %: the
    momentum the manoeuvre left) and with the worst case by more than 3 % (7.6 %, 6.8 %)."""
    rows = val.exact_turn_grid(drives=(0.45,), tilts=(0.5,)) + val.exact_turn_grid(drives=(0.3,), tilts=(1.0,))
    for r in rows:
        assert abs(r["exact_pct"]) <= 0.1, r
        assert r["tilt_command_exact"] == pytest.approx(r["tilt"], abs=0.02), r
        assert r["eq17_pose_pct"] > 0.3 and r["eq17_worst_pct"] > 3.0, r
