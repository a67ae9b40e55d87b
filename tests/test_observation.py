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
