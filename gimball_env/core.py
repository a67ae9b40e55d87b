"""The GimBall task over a batch of robots: the one definition of the episode.

:class:`Tasks` holds, for N robots on one compiled model, everything of the
task that is not MuJoCo's state: each robot's path and its place on it, the
previous action, the step count and the floor it was dealt.  From MuJoCo's
state arrays (``qpos`` (n, nq), ``qvel`` (n, nv), ``sensordata`` (n, nsensordata),
rows of one :class:`mujoco.MjData` or of a :class:`mujoco.batch.Batch`) it
computes the observation, the reward terms, the termination and the ``info``
fields, over a leading batch axis with numpy.  ``GimBall-v0``
(:class:`gimball_env.env.GimBallEnv`) is a batch of one; the batched envs
(:mod:`gimball_env.vector`) step N robots in ``mujoco.batch`` and call the same
code, so for the same seeds and actions they give the same numbers
(``tests/test_vector.py``).

The physics owner (the env) steps MuJoCo and resets it; this module never
touches MuJoCo's data.  A reset of robot i is two calls: :meth:`Tasks.deal`
draws its floor, its path and its noisy start state from robot i's RNG (in the
order the single env always drew them), the owner writes that state and runs
``mj_forward``, then :meth:`Tasks.begin` observes it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np

from gimball_env import model as mdl
from gimball_env.components import Actuation, Disturbances, Floor, Robots
from gimball_env.lag import (  # noqa: F401  (the lag's functions, also imported from here)
    FINAL_EPS,
    FINAL_LAG_FORMS,
    LAG_CAP,
    Lag,
    final_shortfall_cost,
    lag_charge,
    lag_potential,
    shortfall_share,
)
from gimball_env.tracking import PREVIEW_DISTANCES, PREVIEW_OFFSETS_ARRAY, Tracking
from gimball_env.contact import (
    SLIP_FIELDS,
    SLIP_SPEED_THRESHOLD,
    arctan2,
    axle_kinematics,
    clip,
    contact_slip,
    cos,
    exp,
    friction_usage,
    hypot,
    maximum,
    minimum,
    shell_frame,
    sin,
    where,
)
from gimball_env.task import (
    TaskParams,
)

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

REWARD_TERMS = ("cross_track", "heading", "progress", "slip", "spin", "ctrl", "lag", "termination")

# the preview entries' names, (x, y) per distance (the observation's and the noise model's)
_PREVIEW_NAMES = tuple((f"preview_x_{d:g}m", f"preview_y_{d:g}m") for d in PREVIEW_DISTANCES)

# info fields of a step, in order (an unstable step has only "sim_unstable")
INFO_FIELDS = (
    *(f"reward_{t}" for t in REWARD_TERMS),
    *SLIP_FIELDS,
    "slipping",
    "cross_track_error",
    "path_curvature",
    "heading_error",
    "progress",
    "path_speed",
    "speed",
    "lean",
    "x_position",
    "y_position",
    "friction",
    "floor_friction",
    "friction_zone",
    "contact_model",
    "reference_speed",
    "reference_distance",
    "sim_unstable",
)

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
    "path": (0.02, ("cross_track_error", *(n for pair in _PREVIEW_NAMES for n in pair))),
}


def noise_scales(obs_names) -> np.ndarray:
    """The white noise's std of each observation entry at observation_noise=1 (0: not noised)."""
    sigma = {name: std for std, names in OBS_NOISE.values() for name in names}
    return np.array([sigma.get(n, 0.0) for n in obs_names])


_ONE = slice(0, 1)  # the single robot's row
# m: a growing path's first length beyond its growth margin (10.4 m in all for the default task);
# each reset builds one and its profile, about 0.1 ms per metre here
# MuJoCo's bound on a sane state value (mjMAXVAL): mj_step resets the data above it
_MAXVAL = 1e10


def cross_track_reward(error, scale):
    """exp(-(e / scale)^2) in (0, 1]: 1 on the path, 1/e at ``scale`` metres off it."""
    e = error / scale
    return exp(-(e * e))


def progress_reward(path_speed, target_speed, reference_speed=None):
    """clip(1 - |v_s - v_r| / v_t, -1, 1): peaks at the speed asked for, v_r, which is the
    target speed v_t (v0 tasks) or the feasible speed profile under the robot
    (``reward_speed="reference"``, the v1 tasks), always scaled by the target.

    Symmetric about v_r, so going faster earns less, never more (a prototype
    policy learnt to overspeed and steer by speed), and going backwards along
    the path costs."""
    want = target_speed if reference_speed is None else reference_speed
    return clip(1.0 - abs(path_speed - want) / target_speed, -1.0, 1.0)


# userdata[0] of every simulation: set by the envs' reset, zeroed by MuJoCo's own reset
SENTINEL = 1.0


def unstable(userdata, qpos, qvel):
    """Which simulations went unstable in a step, from their rows after it (n, ...), or one
    simulation's arrays (a 0-d result):
    MuJoCo reset the data (mj_step does on a bad position, velocity or acceleration,
    with a warning), seen as the sentinel ``userdata[0]`` zeroed, or the state is
    non-finite or beyond MuJoCo's bound on a sane value.  The one test of instability
    of the single and the batched env; returns a bool array (n,)."""
    sane = (np.abs(qpos).max(axis=-1) <= _MAXVAL) & (np.abs(qvel).max(axis=-1) <= _MAXVAL)  # NaN compares False
    return ~sane | (userdata[..., 0] != SENTINEL)


def unstable_one(model: mujoco.MjModel, data: mujoco.MjData) -> bool:
    """:func:`unstable` for one simulation, applied by MuJoCo itself: ``mj_checkPos`` and
    ``mj_checkVel`` test the state after the step by the same rule (mju_isBad: non-finite or
    beyond mjMAXVAL), resetting the data with a warning where it fails, so that the sentinel
    tells both kinds of instability (``mujoco.batch`` has no such call: a batch is tested in
    numpy; ``tests/test_vector.py`` holds the two together)."""
    mujoco.mj_checkPos(model, data)
    mujoco.mj_checkVel(model, data)
    return data.userdata[0] != SENTINEL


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
    for (nx, ny), px, py in zip(_PREVIEW_NAMES, ahead_x, ahead_y):
        dx, dy = px - x, py - y
        out[nx] = c * dx + s * dy  # ahead, in the heading frame
        out[ny] = -s * dx + c * dy  # to the left
    if friction is not None:
        out["friction"] = friction
    if floor_ahead is not None:
        out.update(zip(FLOOR_AHEAD_NAMES, floor_ahead))
    return out


# the progress income's cost of each m/s above the speed asked for, per m/s below it earned: with 1
# a robot ahead of the oracle (it overspeeds where the profile brakes) would about break even, the
# time it gains paid at the episode's end at the full speed of the path there (benchmarks/reward_order.py:
# the oracle blind to the friction zones out-earned the oracle on 11 % of ice episodes with 1)
OVERSPEED_COST = 2.0


def progress_income(path_speed, asked, target_speed):
    """(min(v_s, v_r) - OVERSPEED_COST max(v_s - v_r, 0)) / v_t: the distance gained along the
    path per unit of time, paid up to the speed asked for, v_r; beyond it each m/s costs twice
    what one below earns (so overspeed pays less than v_r, and from 1.5 v_r nothing); negative
    backwards. The v3 reward's only income (``reward_form="progress"``)."""
    return (minimum(path_speed, asked) - OVERSPEED_COST * maximum(path_speed - asked, 0.0)) / target_speed


def reward_terms(
    task: TaskParams,
    cross,
    cos_heading,
    path_speed,
    reference_speed,
    slip_speed,
    slipping,
    spin,
    drive,
    tilt,
    lag,
    early,
    rest,
) -> tuple:
    """The weighted reward terms of REWARD_TERMS (their sum is the reward), numbers or arrays
    alike; ``reference_speed`` (the profile's speed under the robot for ``reward_speed="reference"``,
    the reference's own speed now for ``"schedule"``) is not used by ``"target"``. ``lag``: the
    lag term's charge this step before its weight (Lag.step: lag_charge, or the rise of
    lag_potential, with at an early end what standing still to the horizon would add);
    ``early``: the episode ends at this step before its horizon and its path's end; ``rest``:
    the steps after this one to the horizon (TaskParams.horizon_steps).

    ``reward_form="additive"`` (v0-v2): cross-track, heading and progress each an income
    (``progress_reward``), less the slip, spin and control costs. ``"progress"`` (v3): the one
    income is ``progress_income``, u, lost on a step spent slipping (the slip term takes
    w_p max(u, 0) back); tracking and heading are costs, -w_x (1 - exp(-(e / scale)^2)) and
    -w_h (1 - cos), nothing for a robot on the path and heading along it, moving or not. Both
    forms then charge the lag, -w_lag lag (TaskParams.lag_form), and an early end,
    -w_termination. At an early end (``rest`` steps before the horizon) every cost of standing
    still where it ended is charged for the rest: cross-track and heading ``rest`` times more,
    and the lag in ``lag`` (so that ending never pays more than stopping).

    What v3 takes from the racing and path-following literature, and why: the income is the
    progress along the centreline gained each step, as Fuchs et al. 2021 (Gran Turismo) and
    Song et al. 2021 (drone racing, progress along the gates' path) pay it, so that only moving
    along the path earns; unlike a race, the score asks for the feasible profile, not the
    fastest lap, so progress is paid only up to the profile's speed at the robot's own position
    (not at the episode's time: v2 told a robot behind its reference on ice to go as fast as the
    reference on the dry floor ahead) and overspeed costs. Their wall penalty is the tracking
    cost here, and their crash penalty the termination term, with the costs a standing robot
    would still owe, so that an early end never pays more than stopping. Tracking and heading
    are costs, not incomes, so that no term pays a robot that does not move (v2 paid one on the
    path two thirds of the oracle's return); as costs, unlike factors on the income, they still
    teach a slow robot to stay on the path (with them as factors PPO told mu learnt to stand
    still on GimBallFast-v3). The lag term is the success rule's distance share made dense."""
    w = task.weights
    slip_cost = -w["slip"] * slip_speed - w["slipping"] * where(slipping, 1.0, 0.0)
    remaining = where(early, rest, 0.0)  # steps an early end charges each cost of standing still for
    if task.reward_form == "additive":
        ref = None if task.reward_speed == "target" else reference_speed
        cross_term = w["cross_track"] * cross_track_reward(cross, task.tracking_scale)
        heading_term = w["heading"] * cos_heading
        progress_term = w["progress"] * progress_reward(path_speed, task.target_speed, ref)
    else:
        asked = task.target_speed if task.reward_speed == "target" else reference_speed
        u = progress_income(path_speed, asked, task.target_speed)
        progress_term = w["progress"] * u
        slip_cost = slip_cost - w["progress"] * maximum(u, 0.0) * where(slipping, 1.0, 0.0)
        cross_term = -w["cross_track"] * (1.0 - cross_track_reward(cross, task.tracking_scale)) * (1.0 + remaining)
        heading_term = -w["heading"] * (1.0 - cos_heading) * (1.0 + remaining)
    return (
        cross_term,
        heading_term,
        progress_term,
        slip_cost,
        -w["spin"] * abs(spin),
        -w["ctrl"] * (drive * drive + tilt * tilt),
        -w["lag"] * lag,
        -w["termination"] * where(early, 1.0, 0.0),
    )


def terminated(task: TaskParams, cross, lean, swing, progress, end):
    """Whether episodes end: off the path, fallen over (lean or swing beyond the task's
    limits), or at the path's ``end`` (progress, m; inf while the path grows)."""
    return (
        (abs(cross) > task.max_path_error)
        | (abs(lean) > task.max_lean)
        | (abs(swing) > task.max_swing)
        | (progress >= end)
    )


class _Place(NamedTuple):
    """Robots' place on their paths after a step (arrays over them): the closest sample ``index`` and
    its ``flat`` column in the PathTable, the ``progress`` and ``cross`` / ``heading`` errors and
    curvature ``kappa`` there, the reference's ``cursor`` and distance ``ref_d`` at the step's time,
    the profile's speed at the robot ``ref_v`` and the speed the reward asks, ``asked``."""

    index: np.ndarray
    progress: np.ndarray
    cross: np.ndarray
    heading: np.ndarray
    kappa: np.ndarray
    flat: np.ndarray
    cursor: np.ndarray
    ref_d: np.ndarray
    ref_v: np.ndarray
    asked: np.ndarray


class _Where(NamedTuple):
    """What the reward and the termination read of a step's place on the path (one robot's numbers
    or a batch's arrays): progress now and ``before`` the step, the path's ``end``, the progress at
    the reset ``start``, the step's count since it ``steps``."""

    progress: object
    ref_v: object
    asked: object
    ref_d: object
    before: object
    end: object
    start: object
    steps: object


class _Contact(NamedTuple):
    """The floor under a step: ``mu_c``, ``torsion_c``, ``zone_c`` of its last substeps (the slip
    measures'), the episode's base friction ``mu``, the contact ``models`` and the ball's ``radius``."""

    mu_c: object
    torsion_c: object
    zone_c: object
    mu: object
    models: object
    radius: object


def _info(k, obs, terms, measured, where, path_speed, contact, bad) -> dict:
    """A step's info (in INFO_FIELDS' order) from its kinematics, observation terms, reward
    ``terms``, the contact's ``measured`` (slip speed, spin, cone / torsion / friction usage,
    normal force, airborne, slipping), its place and its floor."""
    slip_speed, spin, cone, tors, usage, fn, airborne, slipping = measured
    cos_h = obs["cos_heading_error"]
    return {
        "reward_cross_track": terms[0],
        "reward_heading": terms[1],
        "reward_progress": terms[2],
        "reward_slip": terms[3],
        "reward_spin": terms[4],
        "reward_ctrl": terms[5],
        "reward_lag": terms[6],
        "reward_termination": terms[7],
        "slip_speed": slip_speed,
        "spin_slip": spin,
        "cone_usage": cone,
        "torsion_usage": tors,
        "friction_usage": usage,
        "normal_force": fn,
        "airborne": airborne,
        "slipping": slipping,
        "cross_track_error": obs["cross_track_error"],
        "path_curvature": obs["path_curvature"],
        "heading_error": arctan2(obs["sin_heading_error"], cos_h),
        "progress": where.progress,
        "path_speed": path_speed,
        "speed": hypot(k["v0"], k["v1"]),
        "lean": k["lean"],
        "x_position": k["x"],
        "y_position": k["y"],
        "friction": contact.mu,
        "floor_friction": contact.mu_c,
        "friction_zone": contact.zone_c,
        "contact_model": contact.models,
        "reference_speed": where.ref_v,
        "reference_distance": where.ref_d,
        "sim_unstable": bad,
    }


class Tasks:
    """The task state of ``n`` robots on one compiled GimBall ``model`` (see the module doc).

    ``time_limit_steps``: the step count at which an episode is truncated, or None
    (the single env: its TimeLimit wrapper does it, and ``max_episode_seconds``).

    A batch steps with :meth:`step`, over arrays, its path lookups in a :class:`PathTable`;
    the single env (``single=True``, n = 1) with :meth:`step_one`, the same functions on one
    robot's Python floats and its path's own lookups, which cost a batch of one less than
    numpy's per-call overhead; both give the same bits (``tests/test_vector.py``).
    """

    def __init__(
        self, task: TaskParams, model: mujoco.MjModel, n: int, time_limit_steps: int | None = None, single: bool = False
    ):
        if single and n != 1:
            raise ValueError(f"single=True is a batch of one robot, got n = {n}")
        self.task, self.n, self.dt, self.single = task, n, task.dt, single
        self.obs_names = observation_names(task)
        joint = lambda name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)  # noqa: E731
        self.qd, self.qt = (int(model.jnt_qposadr[joint(j)]) for j in (mdl.DRIVE, mdl.TILT))
        self.vd, self.vt = (int(model.jnt_dofadr[joint(j)]) for j in (mdl.DRIVE, mdl.TILT))
        self.mocap = int(model.body_mocapid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, mdl.TARGET)])
        self.sensor = int(model.sensor_adr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, mdl.CONTACT_SENSOR)])
        self.radius = float(model.geom_size[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, mdl.SHELL), 0])
        self.time_limit_steps = time_limit_steps
        # the parts that own per-robot state (gimball_env.components, gimball_env.tracking)
        self._all = list(range(n))
        self.steps = np.zeros(n, dtype=np.int64)
        self.floor = Floor(task, n)
        self.actuation = Actuation(task, n, self.steps)
        noise = noise_scales(self.obs_names) * task.observation_noise if task.observation_noise > 0 else None
        self.disturbances = Disturbances(task, n, noise, self.dt)
        self.robots = Robots(task, n, self.radius)
        self.tracking = Tracking(task, n, self.floor, self.robots, single)
        self.shell = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, mdl.SHELL))  # the body pushes act on
        self.prev_action = np.zeros((n, 2))
        self.lag = Lag(task, n, self.tracking)
        self.last_obs = np.zeros((n, len(self.obs_names)))

    # -- reset ---------------------------------------------------------------
    def deal(self, i: int, rng: np.random.Generator, init_qpos: np.ndarray, init_qvel: np.ndarray):
        """Start robot ``i``'s episode: draw its floor (when the kwargs ask for ranges), its
        path and its start state from ``rng``.  Returns ``(contact, qpos, qvel)``, contact
        the :class:`ContactParams` the owner must apply, or None when it is unchanged."""
        task = self.task
        contact = self.floor.draw_contact(i, rng)
        self.tracking.deal(i, rng)
        noise = task.reset_noise_scale
        qpos = init_qpos.copy()
        qvel = init_qvel + rng.uniform(-noise, noise, len(init_qvel))
        qpos[0:2] += rng.uniform(-noise, noise, 2)
        yaw = rng.uniform(-noise, noise)
        qpos[3:7] = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
        qpos[self.qd] += rng.uniform(-noise, noise)
        qpos[self.qt] += rng.uniform(-noise, noise)
        # each later part draws after the ones before, so that a seed's other draws stay as they were
        if self.floor.zoned:
            self.tracking.paths[i] = self.floor.deal_zones(i, rng, self.tracking.paths[i], bool(self.tracking.grows[i]))
        self.actuation.deal_latency(i, rng)
        self.disturbances.deal(i, rng)
        robot = self.robots.deal(i, rng)  # the owner writes it into its model
        if robot is not None:
            qpos[2] = robot.radius  # resting on the floor
        self.actuation.deal_lag(i, rng)
        self.tracking.profile(i)
        self.tracking.hint[i] = 0
        self.prev_action[i] = 0.0
        self.steps[i] = 0
        self.lag.phi[i] = 0.0
        return contact, qpos, qvel

    def begin(self, ids, qpos, qvel) -> np.ndarray:
        """Observations (len(ids), obs) of robots ``ids`` at the start states the owner set."""
        k = kinematics(qpos.T, qvel.T, self.qd, self.vd, self.qt, self.vt)
        if self.floor.zoned:
            self.floor.locate(ids, k["x"], k["y"])
        xs, ys = k["x"].tolist(), k["y"].tolist()
        pps = [self.tracking.paths[i].locate((x, y), 0) for i, x, y in zip(ids, xs, ys)]
        looks = [self.tracking.look_ahead(i, pp.index) for i, pp in zip(ids, pps)]
        for i, pp in zip(ids, pps):
            self.tracking.hint[i] = pp.index
            self.tracking.progress[i] = self.tracking.start[i] = pp.progress
            self.tracking.targets[i] = self.tracking.paths[i].points[pp.index]
        _, progress, cross, heading, kappa = np.array(pps, dtype=np.float64).T
        ax = np.array([look[0] for look in looks]).T  # (4, len(ids)): a row per preview distance
        ay = np.array([look[1] for look in looks]).T
        fa = np.array([look[2] for look in looks]).T if self.task.observe_floor_ahead else None
        obs, _ = self._observation(
            k, cross, heading, kappa, ax, ay, fa, self.prev_action[ids].T, self.floor.mu_now[ids]
        )
        if self.disturbances.noise is not None:
            obs = self.disturbances.noisy(ids, obs)
        self.last_obs[ids] = obs
        return obs

    def _observation(self, k, cross, heading, kappa, ax, ay, fa, previous, mu_now):
        """The observation, assembled by name (self.obs_names) from :func:`observation_terms`:
        an array (obs,) of one robot's floats, (n, obs) of a batch's arrays; and the terms."""
        terms = observation_terms(
            k,
            cross,
            heading,
            kappa,
            ax,
            ay,
            self.task.target_speed,
            previous,
            mu_now if self.task.observe_friction else None,
            fa,
        )
        if not isinstance(cross, np.ndarray):
            return np.array(list(map(terms.__getitem__, self.obs_names))), terms
        obs = np.empty((len(cross), len(self.obs_names)))
        for j, name in enumerate(self.obs_names):
            obs[:, j] = terms[name]
        return obs, terms

    # -- step ----------------------------------------------------------------
    def physics(self, sim, rows, sel, ids, actions, delay_rows) -> None:
        """The physics of one env step, the one sequence both envs run over their backend ``sim``
        (:class:`gimball_env.simulators.DataSim`, :class:`~gimball_env.simulators.BatchSim`):
        this step's pushes on, the actions through the latency and lag to the motors, the
        substeps (:meth:`substeps`), the pushes off. ``rows``: the robots' indices (a list),
        ``sel`` the same as the backend indexes its arrays, ``ids`` as it steps (None: all),
        ``delay_rows`` as the actuation takes them (an int: one robot's (2,) actions)."""
        push = None if self.task.pushes is None else self.disturbances.push_forces(rows)
        if push is not None:  # through the whole step, then off
            sim.push(sel, push)
        sim.control(sel, actions if not self.actuation.acts_later else self.actuation.delayed(delay_rows, actions))
        self.substeps(sim, sel, ids, self.task.frame_skip)
        if push is not None:
            sim.push(sel, 0.0)

    def substeps(self, sim, sel, ids, nstep: int) -> None:
        """``nstep`` MuJoCo steps of robots ``sel`` / ``ids`` on ``sim``; with friction zones, the
        pair's friction follows the floor under each contact point between chunks of
        zone_update_substeps (Floor.chunks of an env step)."""
        floor = self.floor
        if not floor.zoned:
            sim.advance(ids, nstep)
            return
        for c, n in enumerate(floor.chunks() if nstep == self.task.frame_skip else [nstep]):
            if c:
                floor.locate(sel, *sim.contact_points(sel))
            sim.floor(sel, floor.rows(sel))
            sim.advance(ids, n)

    def step(self, ids, actions, qpos, qvel, sensordata, bad):
        """One env step of robots ``ids`` (a list, or None for all), whose physics the owner has just stepped
        with ``actions`` (len(ids), 2), clipped to [-1, 1]; ``qpos``, ``qvel``, ``sensordata``
        their rows after the step, ``bad`` which of them went :func:`unstable`.

        Returns ``(obs, reward, terminated, truncated, info)``, arrays over ``ids``, info a
        dict of arrays keyed by :data:`INFO_FIELDS`.  An unstable robot's row is its last
        finite observation, reward 0, truncated, ``info["sim_unstable"]`` True and its other
        info fields meaningless (the envs drop them); its task state is left as it was.
        """
        if ids is None:  # all robots: slices, cheaper than fancy indexing
            ids, sel, rows = self._all, slice(None), np.arange(self.n)
        else:
            sel = rows = np.asarray(ids, dtype=np.int64)
        self.steps[sel] += 1
        k = kinematics(qpos.T, qvel.T, self.qd, self.vd, self.qt, self.vt)
        floor = self.floor
        mu_c, torsion_c, zone_c = floor.moved(sel, k["x"], k["y"])
        good = ~bad
        t = self.steps[sel] * self.dt
        self.tracking.grow_near(sel, rows, t, good)  # a growing path is extended before the robot nears its end
        place, ahead, fa = self._place(sel, rows, k, t)
        any_bad = not good.all()
        kept = self.prev_action[sel].copy() if any_bad else None
        self.prev_action[sel] = actions
        obs, terms = self._observation(
            k, place.cross, place.heading, place.kappa, ahead[0].T, ahead[1].T, fa, actions.T, floor.mu_now[sel]
        )
        tracking = self.tracking
        where = _Where(
            place.progress,
            place.ref_v,
            place.asked,
            place.ref_d,
            tracking.progress[sel],
            tracking.end[sel],
            tracking.start[sel],
            self.steps[sel],
        )
        contact = _Contact(mu_c, torsion_c, zone_c, floor.friction[sel], floor.models[sel], self.robots.radius_of(sel))
        reward, term, info, phi = self._outcome(
            k, terms, where, contact, actions[:, 0], actions[:, 1], sensordata.T, bad, rows, self.lag.phi[sel]
        )
        if self.disturbances.noise is not None:  # (the unstable robots draw none: their rows are replaced below)
            good_rows = np.flatnonzero(good)
            obs[good_rows] = self.disturbances.noisy(rows[good_rows], obs[good_rows])
        limit = self.time_limit_steps
        truncated = np.zeros(len(ids), dtype=bool) if limit is None else self.steps[sel] >= limit
        if not any_bad:
            self._keep(sel, place, phi, obs)
        else:  # the unstable robots keep their task state; their rows are the last finite ones
            good_rows = np.flatnonzero(good)
            phi = np.broadcast_to(phi, len(rows))[good_rows]
            self._keep(rows[good_rows], _Place(*(a[good_rows] for a in place)), phi, obs[good_rows])
            bad_rows = np.flatnonzero(bad)
            b = rows[bad_rows]
            self.prev_action[b] = kept[bad_rows]
            obs[bad_rows] = self.last_obs[b]
            reward[bad_rows], term[bad_rows], truncated[bad_rows] = 0.0, False, True
        return obs, reward, term, truncated, info

    def _place(self, sel, rows, k, t):
        """Robots ``rows``' place on their paths after a step (a :class:`_Place` of arrays), with the
        preview points ahead (x, y rows) and, with ``observe_floor_ahead``, the friction there."""
        table = self.tracking.table
        index, progress, cross, heading, kappa, flat = table.locate(
            rows, k["x"], k["y"], self.tracking.hint[sel], 15, self.tracking.locate_ahead
        )
        cursor, ref_d = table.advance(rows, self.tracking.ref_cursor[sel], t)
        ref_v = table.row("speed", flat)
        # reward_speed="schedule": the speed of the reference itself at this time (its last sample reached)
        asked = table.row("speed", table.offset[rows] + cursor) if self.task.reward_speed == "schedule" else ref_v
        floor_ahead = self.task.observe_floor_ahead
        at = table.ahead(rows, index, PREVIEW_OFFSETS_ARRAY)  # the preview points' columns, once
        look = table.row(("x", "y", "mu") if floor_ahead else ("x", "y"), at)
        place = _Place(index, progress, cross, heading, kappa, flat, cursor, ref_d, ref_v, asked)
        return place, look[:2], look[2].T if floor_ahead else None

    def _keep(self, where, place, phi, obs) -> None:
        """Store the task state of the robots ``where`` (a slice or indices) after a good step."""
        tracking = self.tracking
        tracking.hint[where], tracking.ref_cursor[where] = place.index, place.cursor
        tracking.targets[where] = tracking.table.row(("x", "y"), place.flat).T
        tracking.progress[where] = place.progress
        self.lag.phi[where] = phi
        self.last_obs[where] = obs

    def step_one(self, action, qpos, qvel, sensordata, bad: bool):
        """:meth:`step` of a single robot (``single=True``) on Python floats: ``action`` (drive,
        tilt) clipped, ``qpos``, ``qvel``, ``sensordata`` its MjData's arrays after the step.
        Returns ``(obs, reward, terminated, truncated, info)``: obs (obs,), Python numbers and
        an info dict of them (INFO_FIELDS), or, for an unstable step, the last finite
        observation, 0, False, True and ``{"sim_unstable": True}``."""
        self.steps[0] += 1
        if bad:  # its task state is left as it was
            return self.last_obs[0].copy(), 0.0, False, True, {"sim_unstable": True}
        q, v = qpos.tolist(), qvel.tolist()
        k = kinematics(q, v, self.qd, self.vd, self.qt, self.vt)
        floor = self.floor
        mu_c, torsion_c, zone_c = float(floor.mu_now[0]), float(floor.torsion_now[0]), int(floor.zone_now[0])
        if floor.zoned:
            floor.locate(_ONE, np.array([k["x"]]), np.array([k["y"]]))
        steps = int(self.steps[0])
        t = steps * self.dt
        tracking = self.tracking
        if tracking.grows[0]:
            tracking.grow(0, t)
        path, prof = tracking.paths[0], tracking.profiles[0]
        pp = path.locate((k["x"], k["y"]), int(tracking.hint[0]), ahead=tracking.locate_ahead)
        cursor, ref_d = prof.advance(int(tracking.ref_cursor[0]), t)
        ref_v = prof.speeds[pp.index]
        asked = prof.speeds[cursor] if self.task.reward_speed == "schedule" else ref_v
        ax, ay, fa = tracking.look_ahead(0, pp.index)
        obs, terms = self._observation(
            k, pp.cross_track, pp.heading, pp.curvature, ax, ay, fa, action, float(floor.mu_now[0])
        )
        where = _Where(
            pp.progress,
            ref_v,
            asked,
            ref_d,
            float(tracking.progress[0]),
            float(tracking.end[0]),
            float(tracking.start[0]),
            steps,
        )
        radius = self.robots.radius if self.robots.radii is None else float(self.robots.radii[0])
        contact = _Contact(mu_c, torsion_c, zone_c, float(floor.friction[0]), floor.models[0], radius)
        reward, term, info, phi = self._outcome(
            k, terms, where, contact, action[0], action[1], sensordata.tolist(), False, (0,), float(self.lag.phi[0])
        )
        if self.disturbances.noise is not None:
            obs = self.disturbances.noisy([0], obs[None])[0]
        self.prev_action[0] = action
        tracking.hint[0], tracking.ref_cursor[0], tracking.progress[0] = pp.index, cursor, pp.progress
        self.lag.phi[0] = phi
        tracking.targets[0] = path.points[pp.index]
        self.last_obs[0] = obs
        truncated = self.time_limit_steps is not None and steps >= self.time_limit_steps
        return obs, reward, term, truncated, info  # Python numbers throughout (tests/test_env.py)

    def _outcome(self, k, obs, where, contact, drive, tilt, sensors, bad, rows, phi_before):
        """(reward, terminated, info, lag potential) of a step from its kinematics ``k``, observation terms
        ``obs``, its place on the path ``where`` (:class:`_Where`) and the floor under it ``contact``
        (:class:`_Contact`): the task's reward, termination and info, one robot's numbers or a
        batch's arrays alike (``sensors``: sensordata indexed by sensor, its rows for a batch;
        ``rows``: the robots' indices, ``phi_before``: their lag potentials before the step, Lag.step)."""
        task = self.task
        progress = where.progress
        path_speed = (progress - where.before) / self.dt
        w = k["w"]
        slip_speed, spin = contact_slip(k["v0"], k["v1"], w[0], w[1], w[2], contact.radius)
        cross, cos_h = obs["cross_track_error"], obs["cos_heading_error"]
        slipping = slip_speed > SLIP_SPEED_THRESHOLD
        term = terminated(task, cross, k["lean"], k["swing"], progress, where.end)
        early = term & (progress < where.end)  # (not at the path's end: the task done)
        lag, phi = self.lag.step(where.ref_d, progress - where.start, where.steps, early, bad, rows, phi_before)
        rest = maximum(task.horizon_steps - where.steps, 0) * 1.0  # the steps after this one to the horizon
        terms = reward_terms(
            task, cross, cos_h, path_speed, where.asked, slip_speed, slipping, spin, drive, tilt, lag, early, rest
        )
        reward = terms[0] + terms[1] + terms[2] + terms[3] + terms[4] + terms[5] + terms[6] + terms[7]
        a = self.sensor  # the contact sensor: found, force, torque (world)
        fn = sensors[a + 3]
        usage = friction_usage(
            fn, hypot(sensors[a + 1], sensors[a + 2]), abs(sensors[a + 6]), contact.mu_c, contact.torsion_c
        )
        measured = (slip_speed, spin, *usage, fn, fn <= 0.0, slipping)
        return reward, term, _info(k, obs, terms, measured, where, path_speed, contact, bad), phi
