"""Observation entries against independent computations from a hand-placed robot.

The robot is placed by hand beside a circle (centre (0, R), counter-clockwise from
the origin), at rest; the expected cross-track error, heading error and path
preview come from the circle's closed-form geometry and MuJoCo's own rotation
matrix of the shell (``data.xmat``), not from the env's code.
"""

import math

import mujoco
import numpy as np
import pytest

from gimball_env import model as mdl
from gimball_env.env import OBS_NAMES, PREVIEW_DISTANCES, GimBallEnv

R = 2.0  # circle radius (m)


def _circle_point(s):
    phi = s / R
    return np.array([R * math.sin(phi), R * (1 - math.cos(phi))]), phi  # point, tangent heading


def _placed(s, offset, dpsi):
    """At rest, ``offset`` m left of the circle at arc length ``s``, heading ``dpsi`` rad left of the tangent."""
    env = GimBallEnv(path="circle", path_radius=R, reset_noise_scale=0.0)
    env.reset(seed=0)
    p, phi = _circle_point(s)
    left = np.array([-math.sin(phi), math.cos(phi)])
    xy = p + offset * left
    psi = phi + dpsi
    qpos = env.init_qpos.copy()
    qpos[0:2] = xy
    qpos[3:7] = [math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2)]
    env.set_state(qpos, np.zeros(env.model.nv))
    obs = env.step(np.zeros(2))[0]  # at rest it stays put (test_model_physics: < 1e-5 m drift)
    return env, obs


@pytest.mark.parametrize("offset", [0.12, -0.2])
@pytest.mark.parametrize("dpsi", [0.25, -0.4])
def test_cross_track_heading_error_and_preview(offset, dpsi):
    s = 0.3
    env, obs = _placed(s, offset, dpsi)
    o = dict(zip(OBS_NAMES, obs))
    x, y = env.data.qpos[0], env.data.qpos[1]
    # cross-track: the signed radial offset from the circle, + = left (inside a CCW circle)
    expect_xte = R - math.hypot(x - 0.0, y - R)
    # 1e-4 m: the path is sampled every 1 cm; projecting on the closest sample's tangent errs by
    # (5 mm)^2 / (2 R) < 1e-5 m, and the robot settles by < 1e-5 m in the step
    assert o["cross_track_error"] == pytest.approx(expect_xte, abs=1e-4)
    assert o["cross_track_error"] == pytest.approx(offset, abs=1e-4)
    # heading from MuJoCo's rotation: forward = axle x e_z, the axle the shell's local y
    bid = mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_BODY, mdl.SHELL)
    axle = env.data.xmat[bid].reshape(3, 3)[:, 1]
    fwd = np.cross(axle, [0.0, 0.0, 1.0])
    heading = math.atan2(fwd[1], fwd[0])
    # the path heading at the robot's projection onto the circle
    phi_robot = math.atan2(x, R - y)  # angle swept from the start, seen from the centre
    herr = phi_robot - heading
    # 2e-3 rad: the path heading is that of the closest 1 cm sample (+-0.0025 rad on R = 2 m)
    assert math.atan2(o["sin_heading_error"], o["cos_heading_error"]) == pytest.approx(herr, abs=3e-3)
    assert herr == pytest.approx(-dpsi, abs=3e-3)
    # preview: the circle's points 0.5 .. 2 m further along, in the robot's heading frame
    c, sn = math.cos(heading), math.sin(heading)
    for d in PREVIEW_DISTANCES:
        p, _ = _circle_point(phi_robot * R + d)
        dx, dy = p[0] - x, p[1] - y
        # 6 mm: the preview is taken d / 1 cm samples past the closest sample, whose arc length
        # is within 5 mm of the robot's projection
        assert o[f"preview_x_{d:g}m"] == pytest.approx(c * dx + sn * dy, abs=6e-3)
        assert o[f"preview_y_{d:g}m"] == pytest.approx(-sn * dx + c * dy, abs=6e-3)
    assert o["path_curvature"] == pytest.approx(1 / R, rel=1e-3)  # the sampled curvature of the circle


def _turn(tilt):
    """Mean lean, yaw rate and tilt angle over the last 2.5 s of a 6 s run at drive 0.6 (the
    lean mode is lightly damped: a single step can catch it on the wrong side of zero)."""
    env = GimBallEnv(path="circle", path_radius=50.0, reset_noise_scale=0.0)
    env.reset(seed=0)
    rows = []
    for i in range(120):
        o = dict(zip(OBS_NAMES, env.step(np.array([0.6, tilt if i >= 10 else 0.0]))[0]))
        if i == 9:
            first = o
        rows.append((o["lean"], o["yaw_rate"], o["tilt_angle"]))
    return first, np.mean(rows[-50:], axis=0)


def test_lean_and_swing_signs():
    """A positive drive swings the pendulum forward (+ swing) and rolls the ball forward; a
    positive tilt leans the robot left (+ lean, + tilt angle) and it turns left (+ yaw rate),
    a negative one right."""
    first, (lean, yaw, tilt) = _turn(0.8)
    assert first["pendulum_swing"] > 0.05 and first["forward_speed"] > 0.05 and first["rolling_rate"] > 0
    assert tilt > 0.3 and lean > 0.02 and yaw > 0.02
    _, (lean, yaw, tilt) = _turn(-0.8)
    assert tilt < -0.3 and lean < -0.02 and yaw < -0.02


# -- every entry of a moving robot against MuJoCo's own kinematics ----------------------------


def _mj_angles(m, d):
    """(heading, lean, swing) from MuJoCo's rotation matrices: the shell's axle is its local
    y axis, forward = axle x e_z, lean + = left end down; the pendulum hangs along the yoke's
    -z axis, its swing measured in the vertical plane of the heading, + = forward."""
    axle = d.xmat[m.body(mdl.SHELL).id].reshape(3, 3)[:, 1]
    fwd = np.cross(axle, [0.0, 0.0, 1.0])
    fwd /= np.linalg.norm(fwd)
    down = -d.xmat[m.body(mdl.YOKE).id].reshape(3, 3)[:, 2]
    return math.atan2(fwd[1], fwd[0]), -math.asin(axle[2]), math.atan2(fwd @ down, -down[2])


def _rates_by_finite_difference(env, h=1e-6):
    """d/dt of (heading, lean, swing): MuJoCo stepped by h from a copy of the state."""
    m, d = env.model, env.data
    d2 = mujoco.MjData(m)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, state, spec)
    mujoco.mj_setState(m, d2, state, spec)
    d2.ctrl[:] = d.ctrl
    mujoco.mj_forward(m, d2)
    a0 = np.array(_mj_angles(m, d2))
    saved = m.opt.timestep
    m.opt.timestep = h
    try:
        mujoco.mj_step(m, d2)
    finally:
        m.opt.timestep = saved
    mujoco.mj_forward(m, d2)
    diff = np.array(_mj_angles(m, d2)) - a0
    diff[0] = math.remainder(diff[0], 2 * math.pi)
    return diff / h


@pytest.mark.parametrize("tilt", [0.3, -0.5])
def test_every_entry_of_a_moving_robot(tilt):
    """After 2 s of driving (eased in) and tilting (the ball rolls at ~0.8 m/s, leans,
    turns, its pendulum swings), each observation entry and info field against MuJoCo's own
    queries of the same state: rotation matrices (data.xmat), object velocities
    (mj_objectVelocity), joint values by name, and rates by a 1 us finite difference
    of MuJoCo's own stepping.  Tolerances: 1e-9 where the same state gives the number
    by other arithmetic; 2e-3 rad/s for the finite-difference rates (h x the angular
    accelerations, < 100 rad/s^2 here, plus rounding over h = 1e-6 s)."""
    env = GimBallEnv(path="circle", path_radius=4.0, target_speed=0.37, reset_noise_scale=0.0, max_path_error=50.0)
    env.reset(seed=0)
    for i in range(40):
        obs, _, term, _, info = env.step(np.array([min(0.6, 0.05 * i), tilt if i > 5 else 0.0]))
        assert not term
    obs, _, _, _, info = env.step(np.array([1.7, 0.6 * tilt]))  # out of range: clipped to 1
    o = dict(zip(OBS_NAMES, obs))
    m, d = env.model, env.data
    mujoco.mj_forward(m, d)
    heading, lean, swing = _mj_angles(m, d)
    vel = np.zeros(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, m.body(mdl.SHELL).id, vel, 0)
    w = vel[:3]  # the shell's angular velocity, world frame
    axle = d.xmat[m.body(mdl.SHELL).id].reshape(3, 3)[:, 1]
    v = d.qvel[:2]
    c, s = math.cos(heading), math.sin(heading)
    assert abs(o["forward_speed"]) > 0.3 and abs(o["lean"]) > 0.02 and abs(o["pendulum_swing"]) > 0.05
    assert o["forward_speed"] == pytest.approx(c * v[0] + s * v[1], abs=1e-9)
    assert o["lateral_speed"] == pytest.approx(-s * v[0] + c * v[1], abs=1e-9)
    assert o["target_speed"] == 0.37
    assert o["lean"] == pytest.approx(lean, abs=1e-9) and info["lean"] == o["lean"]
    assert o["pendulum_swing"] == pytest.approx(swing, abs=1e-9)
    assert o["tilt_angle"] == d.joint(mdl.TILT).qpos[0] and o["tilt_rate"] == d.joint(mdl.TILT).qvel[0]
    assert o["rolling_rate"] == pytest.approx(w @ axle, abs=1e-9)
    assert o["shell_spin"] == pytest.approx(w[2], abs=1e-9)
    yaw_rate, lean_rate, swing_rate = _rates_by_finite_difference(env)
    # not a test of zeros: the lean mode nutates at ~1 rad/s in this run
    assert min(abs(yaw_rate), abs(lean_rate), abs(swing_rate)) > 0.02 and abs(lean_rate) > 0.2
    assert o["yaw_rate"] == pytest.approx(yaw_rate, abs=2e-3)
    assert o["lean_rate"] == pytest.approx(lean_rate, abs=2e-3)
    # the swing rate is the pendulum's rotation rate about the axle (the yoke's, - for the
    # swing's sign), which is d(swing)/dt when the axle is level; leaning and turning add
    # to the projected angle's rate (here 2-7 %), so it is checked against MuJoCo's yoke
    # velocity, and against the finite difference only loosely
    yoke = np.zeros(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, m.body(mdl.YOKE).id, yoke, 0)
    assert o["pendulum_swing_rate"] == pytest.approx(-(yoke[:3] @ axle), abs=1e-9)
    assert o["pendulum_swing_rate"] == pytest.approx(swing_rate, rel=0.1)
    assert (o["previous_drive"], o["previous_tilt"]) == (1.0, pytest.approx(0.6 * tilt, abs=1e-7))
    assert o["path_curvature"] == pytest.approx(1 / 4.0, rel=1e-3)
    # info: positions and speeds straight from the state, the floor's mu from MuJoCo's pair
    assert (info["x_position"], info["y_position"]) == (d.qpos[0], d.qpos[1])
    assert info["speed"] == pytest.approx(math.hypot(*v), abs=1e-12)
    assert info["friction"] == m.pair_friction[0, 0] and info["contact_model"] == "point" and m.pair_dim[0] == 3
    assert info["slipping"] is (info["slip_speed"] > 5e-3) and info["sim_unstable"] is False
    herr = info["heading_error"]
    assert -math.pi < herr <= math.pi
    assert (math.sin(herr), math.cos(herr)) == (
        pytest.approx(o["sin_heading_error"], abs=1e-12),
        pytest.approx(o["cos_heading_error"], abs=1e-12),
    )
    assert info["cross_track_error"] == o["cross_track_error"]
    # progress along the circle from its start: R times the angle swept, seen from the centre
    # (0, R), to 1 cm (the path's sampling), and the path speed its rate over the step
    phi = math.atan2(d.qpos[0], 4.0 - d.qpos[1]) % (2 * math.pi)
    assert info["progress"] == pytest.approx(4.0 * phi, abs=0.01)
