"""The slip measure against MuJoCo's own object velocity and contact forces."""

import mujoco
import numpy as np
import pytest

from gimball_env.contact import SlipMeter
from gimball_env.model import SHELL, build_model
from gimball_env.params import ContactParams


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
    assert np.all(usages[slips > 0.02] > 0.99)


def test_airborne_when_lifted():
    m = build_model()
    d = mujoco.MjData(m)
    d.qpos[2] = 0.5
    mujoco.mj_forward(m, d)
    s = SlipMeter(m)(d)
    assert s.airborne and s.normal_force == 0.0 and s.cone_usage == 0.0


def test_patch_reports_torsional_share():
    """With a patch, turning calls on torsional friction; point contact has none."""
    for model, expect in (("patch", True), ("point", False)):
        contact = ContactParams(model, friction=0.5, patch_diameter=0.01)
        tors = [SlipMeter(m)(d).torsion_usage for m, d in _slipping_states(contact)]
        assert (max(tors) > 0.01) is expect


def test_slip_meter_and_batched_formulas_agree():
    """SlipMeter's scalar fast path and the array formulas the slip sweep uses
    (friction_usage, contact_slip) are one measure: equal to rounding."""
    from gimball_env.contact import contact_slip, friction_usage, shell_frame

    contact = ContactParams("patch", friction=0.05, patch_diameter=0.03)
    for m, d in _slipping_states(contact):
        s = SlipMeter(m)(d)
        if d.ncon == 0:  # hopping while sliding (see above): nothing to compare
            assert s.airborne
            continue
        f = np.zeros(6)
        mujoco.mj_contactForce(m, d, 0, f)
        c = d.contact[0]
        cone, tors, total = friction_usage(f[0], np.hypot(f[1], f[2]), abs(f[3]), c.friction[0], c.friction[2])
        assert s.cone_usage == pytest.approx(float(cone), rel=1e-12)
        assert s.torsion_usage == pytest.approx(float(tors), rel=1e-12)
        assert s.friction_usage == pytest.approx(float(total), rel=1e-12)
        _, _, _, w = shell_frame(d.qpos, d.qvel)
        slip, spin = contact_slip(d.qvel[0], d.qvel[1], w[0], w[1], w[2], SlipMeter(m).radius)
        assert s.slip_speed == pytest.approx(slip, rel=1e-12, abs=1e-15)
        assert s.spin_slip == pytest.approx(spin, rel=1e-12, abs=1e-15)
