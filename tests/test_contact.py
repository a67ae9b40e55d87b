"""The slip measure against MuJoCo's own object velocity and contact forces."""

import mujoco
import numpy as np
import pytest

from gimball_env.contact import SlipMeter
from gimball_env.model import SHELL, build_model
from gimball_env.params import ContactParams, RobotParams


def _slipping_states(contact, seconds=6.0):
    m = build_model(contact=contact)
    d = mujoco.MjData(m)
    h = m.opt.timestep
    for i in range(int(seconds / h)):
        t = i * h
        d.ctrl[:] = (1.0 if t < 3 else -1.0, 0.6 * min(1.0, t / 2))
        mujoco.mj_step(m, d)
        if i % 100 == 50:
            yield m, d


@pytest.mark.parametrize("model", ["point", "patch"])
def test_slip_speed_and_spin_match_mj_object_velocity(model):
    contact = ContactParams(model, friction=0.05, patch_diameter=0.03)
    seen_slip = 0.0
    for m, d in _slipping_states(contact):
        meter = SlipMeter(m)
        s = meter(d)  # from qpos/qvel, before any mj_forward
        mujoco.mj_forward(m, d)  # MuJoCo's kinematics of the same state
        vel = np.zeros(6)
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, SHELL)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, body, vel, 0)
        w, v = vel[:3], vel[3:]
        r = np.array([0.0, 0.0, -meter.radius])  # centre -> bottom of the sphere
        vc = v + np.cross(w, r)
        # Same state, same formula: equal to rounding (1e-12 m/s).
        assert s.slip_speed == pytest.approx(np.hypot(vc[0], vc[1]), abs=1e-12)
        assert s.spin_slip == pytest.approx(w[2], abs=1e-12)
        seen_slip = max(seen_slip, s.slip_speed)
    assert seen_slip > 0.05  # the run did slip, so the comparison was not of zeros


def test_friction_usage_is_bounded_by_the_cone_and_saturates_when_sliding():
    """Elliptic cone: |f_t| <= mu f_n.  While sliding the force sits on the cone
    (usage 1 to the solver's tolerance, 1e-3).

    While sliding, MuJoCo's stiff soft contact (solref = 2h) rattles: the shell
    hops by ~30 um and the instantaneous normal force swings between 0 and
    2-3 times the weight (seen with every integrator and solver setting), so
    the normal force is checked on average: the weight 5.1 g, within 5 %.
    """
    contact = ContactParams("point", friction=0.05)
    usages, slips, normal = [], [], []
    for m, d in _slipping_states(contact):
        s = SlipMeter(m)(d)
        normal.append(s.normal_force)
        if not s.airborne:
            usages.append(s.cone_usage)
            slips.append(s.slip_speed)
    usages, slips = np.array(usages), np.array(slips)
    assert np.mean(normal) == pytest.approx(5.1 * 9.81, rel=0.05)
    assert usages.max() <= 1.0 + 1e-3
    # Guard: the run did slide (14 of 25 grounded samples above 2 cm/s), so the
    # saturation check below is not vacuously true of an empty selection.
    sliding = slips > 0.02
    assert sliding.sum() >= 5
    assert np.all(usages[sliding] > 0.99)


def test_airborne_when_lifted():
    m = build_model()
    d = mujoco.MjData(m)
    d.qpos[2] = 0.5
    mujoco.mj_forward(m, d)
    s = SlipMeter(m)(d)
    assert s.airborne and s.normal_force == 0.0 and s.cone_usage == 0.0


def test_a_light_touch_is_not_airborne():
    """Airborne means no normal force at all, however small the force: resting under
    a gravity of 0.05 m/s^2 the floor pushes with m g = 0.26 N, which MuJoCo's
    contact force reports and the meter must count as contact."""
    m = build_model()
    m.opt.gravity[2] = -0.05
    d = mujoco.MjData(m)
    d.qpos[2] = RobotParams().radius - 1e-7  # touching
    mujoco.mj_forward(m, d)
    f = np.zeros(6)
    mujoco.mj_contactForce(m, d, 0, f)
    s = SlipMeter(m)(d)
    assert 0 < f[0] < 1.0 and s.normal_force == pytest.approx(f[0], rel=1e-12) and not s.airborne


def test_patch_reports_torsional_share():
    """With a patch, turning calls on torsional friction; point contact has none.

    The 1 cm patch at mu = 0.5 cannot hold this turn without spinning: its
    torsional moment sits on its capacity (usage 0.99-1.00 in these samples, the
    solver's 1e-3 tolerance), so the patch's peak must be near 1; a point contact
    has no torsional row at all, so its usage is exactly 0."""
    patch = ContactParams("patch", friction=0.5, patch_diameter=0.01)
    tors = [SlipMeter(m)(d).torsion_usage for m, d in _slipping_states(patch)]
    assert max(tors) == pytest.approx(1.0, abs=0.01)
    point = ContactParams("point", friction=0.5, patch_diameter=0.01)
    assert max(SlipMeter(m)(d).torsion_usage for m, d in _slipping_states(point)) == 0.0


def test_slip_meter_and_batched_formulas_against_mujocos_forces_and_velocity():
    """SlipMeter's scalar fast path and the array formulas the slip sweep uses
    (friction_usage, contact_slip) each against the definitions computed here
    from MuJoCo's own queries: mj_contactForce in the contact frame (normal,
    two tangential, torsional) with the pair's mu and mu_torsion, and the
    bottom point's velocity from mj_objectVelocity.  Same numbers, different
    arithmetic: equal to rounding (rel 1e-12)."""
    from gimball_env.contact import contact_slip, friction_usage, shell_frame

    contact = ContactParams("patch", friction=0.05, patch_diameter=0.03)
    compared = 0
    for m, d in _slipping_states(contact):
        s = SlipMeter(m)(d)
        if d.ncon == 0:  # hopping while sliding (see above): nothing to compare
            assert s.airborne
            continue
        f = np.zeros(6)
        mujoco.mj_contactForce(m, d, 0, f)
        mu, mu_t = m.pair_friction[0, 0], m.pair_friction[0, 2]
        cone = np.hypot(f[1], f[2]) / (mu * f[0])
        tors = abs(f[3]) / (mu_t * f[0])
        total = np.sqrt(cone**2 + tors**2)
        assert s.cone_usage == pytest.approx(cone, rel=1e-12)
        assert s.torsion_usage == pytest.approx(tors, rel=1e-12)
        assert s.friction_usage == pytest.approx(total, rel=1e-12)
        arr = friction_usage(f[0], np.hypot(f[1], f[2]), abs(f[3]), mu, mu_t)
        np.testing.assert_allclose(arr, (cone, tors, total), rtol=1e-12)

        mujoco.mj_forward(m, d)
        vel = np.zeros(6)
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, SHELL)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, body, vel, 0)
        radius = m.geom_size[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, SHELL), 0]
        bottom = vel[3:] + np.cross(vel[:3], [0.0, 0.0, -radius])
        _, _, _, w = shell_frame(d.qpos, d.qvel)
        np.testing.assert_allclose(w, vel[:3], rtol=1e-12, atol=1e-14)
        slip, spin = contact_slip(d.qvel[0], d.qvel[1], w[0], w[1], w[2], radius)
        assert slip == pytest.approx(np.hypot(*bottom[:2]), rel=1e-12, abs=1e-15)
        assert spin == pytest.approx(vel[2], rel=1e-12, abs=1e-15)
        compared += 1
    assert compared >= 10  # most samples are in contact: the comparison ran


def test_array_formulas_on_hand_values():
    """friction_usage and contact_slip on numbers worked by hand, arrays included:
    no normal force gives zero usage (not a division by zero), no torsional
    friction gives zero torsion usage."""
    from gimball_env.contact import contact_slip, friction_usage

    # normal forces 10, 0 (airborne), 4 (no torsional friction: a point contact), 0.5 N (a light touch)
    cone, tors, total = friction_usage(
        np.array([10.0, 0.0, 4.0, 0.5]),
        np.array([3.0, 1.0, 1.0, 0.1]),
        np.array([0.004, 1.0, 0.5, 1e-4]),
        0.5,
        np.array([0.001, 0.001, 0.0, 0.001]),
    )
    np.testing.assert_allclose(cone, [0.6, 0.0, 0.5, 0.4], rtol=1e-15)  # 3 / (0.5 * 10), -, 1 / (0.5 * 4), 0.1 / 0.25
    np.testing.assert_allclose(tors, [0.4, 0.0, 0.0, 0.2], rtol=1e-15)  # 0.004 / (0.001 * 10), -, -, 1e-4 / 5e-4
    np.testing.assert_allclose(total, [np.hypot(0.6, 0.4), 0.0, 0.5, np.hypot(0.4, 0.2)], rtol=1e-15)
    # rolling without slip: v = (R wy, -R wx); any spin wz is reported, not mixed in
    slip, spin = contact_slip(0.3, -0.2, 2.0, 3.0, 0.7, 0.1)
    assert slip == pytest.approx(0.0, abs=1e-15) and spin == 0.7
    slip, _ = contact_slip(1.0, 0.0, 0.0, 0.0, 0.0, 0.1)  # pure sliding at 1 m/s
    assert slip == 1.0
    slip, _ = contact_slip(0.0, 0.0, 0.0, 0.0, 5.0, 0.1)  # spinning in place: no slip speed
    assert slip == 0.0
    slip, _ = contact_slip(0.0, 0.0, 0.0, 3.0, 0.0, 0.1)  # the ball turns, centre still: slides back at R wy
    assert slip == pytest.approx(0.3, rel=1e-15)


@pytest.mark.parametrize("psi", [0.0, 2.5, -1.2])
def test_axle_kinematics_on_hand_set_axles(psi):
    """Heading psi: the axle points left of it, a = (-sin psi, cos psi, 0) rotated so
    that its left end dips by the lean theta; spinning about the vertical at Omega is a
    yaw rate Omega, turning about the heading direction at p raises the left end
    (lean rate -p).  Each by hand, to rounding."""
    from gimball_env.contact import axle_kinematics

    theta, omega_z, p = 0.3, 0.7, 0.4
    left = np.array([-np.sin(psi), np.cos(psi), 0.0])
    forward = np.array([np.cos(psi), np.sin(psi), 0.0])
    a = np.cos(theta) * left + np.array([0.0, 0.0, -np.sin(theta)])
    heading, lean, yaw_rate, lean_rate = axle_kinematics(a, (0.0, 0.0, omega_z))
    assert heading == pytest.approx(psi, abs=1e-12)
    assert lean == pytest.approx(theta, abs=1e-12)
    assert yaw_rate == pytest.approx(omega_z, abs=1e-12)
    assert lean_rate == pytest.approx(0.0, abs=1e-12)
    _, _, yaw_rate, lean_rate = axle_kinematics(a, p * forward)
    assert yaw_rate == pytest.approx(0.0, abs=1e-12)
    assert lean_rate == pytest.approx(-p, abs=1e-12)


def test_shell_frame_against_mujocos_rotation_matrix():
    """The shell's axes and world angular velocity from qpos/qvel against
    mju_quat2Mat and the body-to-world rotation of the free joint's velocity."""
    from gimball_env.contact import shell_frame

    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        qvel = rng.normal(size=6)
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, q)
        mat = mat.reshape(3, 3)
        ex, a, ez, w = shell_frame(np.r_[0.0, 0.0, 0.1, q], qvel)
        np.testing.assert_allclose(np.c_[ex, a, ez], mat, atol=1e-12)
        np.testing.assert_allclose(w, mat @ qvel[3:], atol=1e-12)


@pytest.mark.parametrize("contact_model", ["point", "patch"])
def test_the_envs_slip_fields_equal_slipmeters_contact_forces(contact_model):
    """The env (and the batched env, through the same gimball_env.core code) reads the
    contact force from the model's net-force contact sensor (world frame), a form a
    mujoco.batch run can bind; SlipMeter reads mj_contactForce in each contact's own
    frame. Both are MuJoCo's force at the start of the step's last substep when the
    integrator is Euler, and then agree to rounding (rel 1e-9: the sensor rotates the
    contact-frame force into the world frame) on a sliding, hopping ball, airborne steps
    included. (With RK4, mj_step leaves data.contact and efc_force at its last stage's
    intermediate state while sensors stay at the substep's start: on a chattering contact
    the two single-step samples differ, their averages do not; the env reports the sensor.)"""
    from gimball_env.env import GimBallEnv

    env = GimBallEnv(
        contact_model=contact_model,
        friction=0.1,
        max_path_error=50.0,
        max_lean=1.5,
        max_swing=3.1,
        integrator="Euler",
        timestep=0.0005,
        frame_skip=100,
    )
    env.reset(seed=2)
    meter = SlipMeter(env.model)
    sliding = airborne = 0
    for i in range(80):
        _, _, term, trunc, info = env.step(np.array([1.0 if i < 40 else -1.0, 1.0 if i % 20 < 10 else -1.0]))
        s = meter(env.data)
        for key in ("cone_usage", "torsion_usage", "friction_usage", "normal_force"):
            assert info[key] == pytest.approx(getattr(s, key), rel=1e-9, abs=1e-9), (i, key)
        assert info["airborne"] == s.airborne
        assert info["slip_speed"] == pytest.approx(s.slip_speed, rel=1e-12, abs=1e-15)
        sliding += s.friction_usage > 0.99
        airborne += s.airborne
        if term or trunc:
            break
    assert i >= 60 and sliding >= 5 and airborne >= 5, (
        i,
        sliding,
        airborne,
    )  # the comparison covered the cone, where the usage saturates
