"""What a GimBall observes: the observation's entries, declared by name beside the functions that
compute them (dm_control composer's observables, declared where they live).

:func:`observation_names` lists a task's entries; :func:`kinematics` gives the shell's
heading-frame quantities from MuJoCo's state arrays; :func:`observation_terms` every entry by
name from them and the robot's place on its path; :func:`assemble` orders them into the
observation. Each works on one robot's Python floats or a batch's arrays alike, to the same bits
(``tests/test_vector.py``). ``OBS_NOISE`` is the sensor model that ``observation_noise`` scales.
"""

from __future__ import annotations

import math

import numpy as np

from gimball_env.contact import arctan2, axle_kinematics, cos, shell_frame, sin
from gimball_env.task import TaskParams
from gimball_env.tracking import PREVIEW_DISTANCES

OBS_NAMES = (
    "cross_track_error",
    "sin_heading_error",
    "cos_heading_error",
    "forward_speed",
    "lateral_speed",
    "target_speed",
    "lean",
    "lean_rate",
    "pendulum_swing",
    "pendulum_swing_rate",
    "tilt_angle",
    "tilt_rate",
    "rolling_rate",
    "shell_spin",
    "yaw_rate",
    "path_curvature",
    *(f"preview_{c}_{d:g}m" for d in PREVIEW_DISTANCES for c in "xy"),
    "previous_drive",
    "previous_tilt",
)
# observe_floor_ahead=True: the floor's friction at the four preview points (after "friction")
FLOOR_AHEAD_NAMES = tuple(f"floor_friction_{d:g}m" for d in PREVIEW_DISTANCES)

# the preview entries' names, (x, y) per distance (the observation's and the noise model's)
PREVIEW_NAMES = tuple((f"preview_x_{d:g}m", f"preview_y_{d:g}m") for d in PREVIEW_DISTANCES)

# observation_noise=1: each entry of a group gets white Gaussian noise of std sigma every step and
# a bias drawn per episode, uniform in +-sigma/2 (docs/environment.md#sensing-and-acting-like-hardware).
# The scales are legged_gym's (Rudin et al. 2022: angular rates 0.2, joint angles 0.01, linear
# velocity 0.1, as uniform noise amplitudes, i.e. std amplitude / sqrt(3)) for the shell's IMU and
# the joints' encoders; the path terms a localisation error of 2 cm. Not noised: what the task
# states (target speed), the map (curvature, the floor ahead), the robot's own command and mu.
OBS_NOISE = {
    "rate": (
        0.2 / math.sqrt(3),
        ("lean_rate", "pendulum_swing_rate", "tilt_rate", "rolling_rate", "shell_spin", "yaw_rate"),
    ),
    "angle": (0.01 / math.sqrt(3), ("lean", "pendulum_swing", "tilt_angle", "sin_heading_error", "cos_heading_error")),
    "speed": (0.1 / math.sqrt(3), ("forward_speed", "lateral_speed")),
    "path": (0.02, ("cross_track_error", *(n for pair in PREVIEW_NAMES for n in pair))),
}


def noise_scales(obs_names) -> np.ndarray:
    """The white noise's std of each observation entry at observation_noise=1 (0: not noised)."""
    sigma = {name: std for std, names in OBS_NOISE.values() for name in names}
    return np.array([sigma.get(n, 0.0) for n in obs_names])


def observation_names(task: TaskParams) -> tuple[str, ...]:
    """The observation's entries for a task: OBS_NAMES, then "friction" with observe_friction,
    then FLOOR_AHEAD_NAMES with observe_floor_ahead."""
    return (
        OBS_NAMES
        + (("friction",) if task.observe_friction else ())
        + (FLOOR_AHEAD_NAMES if task.observe_floor_ahead else ())
    )


def kinematics(q, v, qd: int, vd: int, qt: int, vt: int) -> dict:
    """Heading-frame quantities of shells from their ``qpos`` q and ``qvel`` v, indexed as
    qpos and qvel: Python floats for one robot (``qpos.tolist()``), or rows of arrays over a
    batch (``qpos.T``), alike and to the same bits (``qd``, ``vd``, ``qt``, ``vt``: the drive
    and tilt joints' addresses).  The frame is :func:`gimball_env.contact.shell_frame`'s and
    :func:`~gimball_env.contact.axle_kinematics`', the one definition of heading and lean."""
    ex, a, ez, w = shell_frame(q, v)
    heading, lean, yaw_rate, lean_rate = axle_kinematics(a, w)
    c, s = cos(heading), sin(heading)
    sd, cd = sin(q[qd]), cos(q[qd])
    pend = (sd * ex[0] - cd * ez[0], sd * ex[1] - cd * ez[1], sd * ex[2] - cd * ez[2])  # the yoke's -z, world
    roll = w[0] * a[0] + w[1] * a[1] + w[2] * a[2]
    v0, v1 = v[0], v[1]
    return {
        "w": w,
        "x": q[0],
        "y": q[1],
        "v0": v0,
        "v1": v1,
        "heading": heading,
        "cos": c,
        "sin": s,
        "forward_speed": c * v0 + s * v1,
        "lateral_speed": -s * v0 + c * v1,
        "lean": lean,
        "lean_rate": lean_rate,
        "swing": arctan2(c * pend[0] + s * pend[1], -pend[2]),
        "swing_rate": v[vd] - roll,
        "rolling_rate": roll,
        "spin": w[2],
        "yaw_rate": yaw_rate,
        "tilt": q[qt],
        "tilt_rate": v[vt],
    }


# observation entries read straight from the kinematics
_OBS_KINEMATICS = (
    ("forward_speed", "forward_speed"),
    ("lateral_speed", "lateral_speed"),
    ("lean", "lean"),
    ("lean_rate", "lean_rate"),
    ("pendulum_swing", "swing"),
    ("pendulum_swing_rate", "swing_rate"),
    ("tilt_angle", "tilt"),
    ("tilt_rate", "tilt_rate"),
    ("rolling_rate", "rolling_rate"),
    ("shell_spin", "spin"),
    ("yaw_rate", "yaw_rate"),
)


def observation_terms(
    k: dict,
    cross,
    path_heading,
    curvature,
    ahead_x,
    ahead_y,
    target_speed: float,
    previous,
    friction=None,
    floor_ahead=None,
) -> dict:
    """The observation's entries by name (:func:`observation_names`) from the kinematics ``k``,
    the closest path point (``cross``-track error, the path's heading and curvature there), the
    preview points ``ahead_x``, ``ahead_y`` (world, one per PREVIEW_DISTANCES), the previous
    action ``previous`` (drive, tilt), the friction under the ball and the floor's friction at
    the preview points (the optional entries): numbers or arrays (n,), alike."""
    herr = path_heading - k["heading"]
    out = {
        "cross_track_error": cross,
        "sin_heading_error": sin(herr),
        "cos_heading_error": cos(herr),
        "target_speed": target_speed,
        "path_curvature": curvature,
        "previous_drive": previous[0],
        "previous_tilt": previous[1],
    }
    for name, key in _OBS_KINEMATICS:
        out[name] = k[key]
    c, s, x, y = k["cos"], k["sin"], k["x"], k["y"]
    for (nx, ny), px, py in zip(PREVIEW_NAMES, ahead_x, ahead_y):
        dx, dy = px - x, py - y
        out[nx] = c * dx + s * dy  # ahead, in the heading frame
        out[ny] = -s * dx + c * dy  # to the left
    if friction is not None:
        out["friction"] = friction
    if floor_ahead is not None:
        out.update(zip(FLOOR_AHEAD_NAMES, floor_ahead))
    return out


def assemble(obs_names: tuple[str, ...], terms: dict):
    """The observation in the order of ``obs_names`` from :func:`observation_terms`' ``terms``: an
    array (obs,) of one robot's floats, (n, obs) of a batch's arrays."""
    cross = terms["cross_track_error"]
    if not isinstance(cross, np.ndarray):
        return np.array(list(map(terms.__getitem__, obs_names)))
    obs = np.empty((len(cross), len(obs_names)))
    for j, name in enumerate(obs_names):
        obs[:, j] = terms[name]
    return obs
