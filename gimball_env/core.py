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

import mujoco
import numpy as np

from gimball_env import model as mdl
from gimball_env.contact import SLIP_FIELDS, SLIP_SPEED_THRESHOLD, contact_slip, friction_usage
from gimball_env.params import ContactParams
from gimball_env.paths import SAMPLE_SPACING, PathPoint, make_path
from gimball_env.reference import braking_distance, path_profile
from gimball_env.task import DEFAULT_EPISODE_STEPS, MAX_PATH_LENGTH, RANDOM_ZONES, TaskParams, path_length_for

PREVIEW_DISTANCES = np.array([0.5, 1.0, 1.5, 2.0])  # m of path ahead shown in the observation
_PREVIEW_OFFSETS = [int(round(d / SAMPLE_SPACING)) for d in PREVIEW_DISTANCES]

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

REWARD_TERMS = ("cross_track", "heading", "progress", "slip", "spin", "ctrl")

# info fields of a step, in order (an unstable step has only "sim_unstable")
INFO_FIELDS = (
    *(f"reward_{t}" for t in REWARD_TERMS),
    *SLIP_FIELDS,
    "slipping", "cross_track_error", "path_curvature", "heading_error", "progress", "path_speed", "speed", "lean",
    "x_position", "y_position", "friction", "floor_friction", "friction_zone", "contact_model", "reference_speed",
    "reference_distance", "sim_unstable",
)  # fmt: skip

# shell_frame's rotation matrix from the quaternion (w, x, y, z) = q[0..3]: entry R_ij =
# [i == j] + 2 (s1 q_a q_b + s2 q_c q_d), the pairs as flat indices 4 a + b of q q^T
_W, _X, _Y, _Z = range(4)
_PAIRS = {
    (0, 0): ((_Y, _Y, -1), (_Z, _Z, -1)), (0, 1): ((_X, _Y, 1), (_W, _Z, -1)), (0, 2): ((_X, _Z, 1), (_W, _Y, 1)),
    (1, 0): ((_X, _Y, 1), (_W, _Z, 1)), (1, 1): ((_X, _X, -1), (_Z, _Z, -1)), (1, 2): ((_Y, _Z, 1), (_W, _X, -1)),
    (2, 0): ((_X, _Z, 1), (_W, _Y, -1)), (2, 1): ((_Y, _Z, 1), (_W, _X, 1)), (2, 2): ((_X, _X, -1), (_Y, _Y, -1)),
}  # fmt: skip
_QUAT_PAIRS = np.array([4 * p + r for ij in sorted(_PAIRS) for p, r, _ in _PAIRS[ij]])
_QUAT_SIGNS = np.array([float(sg) for ij in sorted(_PAIRS) for _, _, sg in _PAIRS[ij]])
_EYE9 = np.eye(3).ravel()
# observation columns copied from the kinematics
_OBS_COLUMNS = tuple((OBS_NAMES.index(name), key) for name, key in (
    ("forward_speed", "forward_speed"), ("lateral_speed", "lateral_speed"), ("lean", "lean"),
    ("lean_rate", "lean_rate"), ("pendulum_swing", "swing"), ("pendulum_swing_rate", "swing_rate"),
    ("tilt_angle", "tilt"), ("tilt_rate", "tilt_rate"), ("rolling_rate", "rolling_rate"), ("shell_spin", "spin"),
    ("yaw_rate", "yaw_rate"),
))  # fmt: skip

_NOWHERE = PathPoint(0, 0.0, 0.0, 0.0, 0.0)  # stands in for an unstable robot's closest point

# m: a growing path's first length (the default task's episodes rarely go farther: 15 m at
# the 0.5 m/s target for 30 s); each reset builds one, about 0.1 ms per metre here
START_PATH_LENGTH = 20.0

# samples: a growing path is extended while the robot or the reference point (the profile's
# distance since the reset) is within this many samples of its end, besides the search's own
# margin, so that the profile's backward pass never sees the path's end where the robot or its
# reference is: twice the profile's braking distance from the target speed at the task's lowest
# mu (a bend brakes less hard than a straight), and at least this (5 m)
MIN_PROFILE_HORIZON = 500

# MuJoCo's bound on a sane state value (mjMAXVAL): mj_step resets the data above it
_MAXVAL = 1e10


def cross_track_reward(error, scale):
    """exp(-(e / scale)^2) in (0, 1]: 1 on the path, 1/e at ``scale`` metres off it."""
    return np.exp(-((error / scale) ** 2))


def progress_reward(path_speed, target_speed, reference_speed=None):
    """clip(1 - |v_s - v_r| / v_t, -1, 1): peaks at the speed asked for, v_r, which is the
    target speed v_t (v0 tasks) or the feasible speed profile under the robot
    (``reward_speed="reference"``, the v1 tasks), always scaled by the target.

    Symmetric about v_r, so going faster earns less, never more (a prototype
    policy learnt to overspeed and steer by speed), and going backwards along
    the path costs."""
    want = target_speed if reference_speed is None else reference_speed
    return np.minimum(1.0, np.maximum(-1.0, 1.0 - np.abs(path_speed - want) / target_speed))


# userdata[0] of every simulation: set by the envs' reset, zeroed by MuJoCo's own reset
SENTINEL = 1.0


def unstable(userdata, qpos, qvel):
    """Which simulations went unstable in a step, from their rows after it (n, ...):
    MuJoCo reset the data (mj_step does on a bad position, velocity or acceleration,
    with a warning), seen as the sentinel ``userdata[0]`` zeroed, or the state is
    non-finite or beyond MuJoCo's bound on a sane value.  The one test of instability
    of the single and the batched env; returns a bool array (n,)."""
    sane = (np.abs(qpos).max(axis=1) <= _MAXVAL) & (np.abs(qvel).max(axis=1) <= _MAXVAL)  # NaN compares False
    return ~sane | (userdata[:, 0] != SENTINEL)


def zone_under(zones: np.ndarray, x, y) -> np.ndarray:
    """The friction zone under each floor point (x[j], y[j]) among its discs ``zones[j]``
    ((m, k, 4): x, y, radius, mu; radius 0 for none): the lowest-mu disc that contains the
    point, -1 where none does. The one rule of which zone a contact meets."""
    inside = (x[:, None] - zones[:, :, 0]) ** 2 + (y[:, None] - zones[:, :, 1]) ** 2 < zones[:, :, 2] ** 2
    k = np.where(inside, zones[:, :, 3], np.inf).argmin(axis=1)
    return np.where(inside.any(axis=1), k, -1)


def observation_names(task: TaskParams) -> tuple[str, ...]:
    """The observation's entries for a task: OBS_NAMES, then "friction" with observe_friction,
    then FLOOR_AHEAD_NAMES with observe_floor_ahead."""
    return (OBS_NAMES + (("friction",) if task.observe_friction else ())
            + (FLOOR_AHEAD_NAMES if task.observe_floor_ahead else ()))  # fmt: skip


class Tasks:
    """The task state of ``n`` robots on one compiled GimBall ``model`` (see the module doc).

    ``time_limit_steps``: the step count at which an episode is truncated, or None
    (the single env: its TimeLimit wrapper does it, and ``max_episode_seconds``).
    """

    def __init__(self, task: TaskParams, model: mujoco.MjModel, n: int, time_limit_steps: int | None = None):
        self.task, self.n, self.dt = task, n, task.dt
        robot = task.robot
        self.obs_names = observation_names(task)
        self._c_friction = len(OBS_NAMES)
        self._c_ahead = len(OBS_NAMES) + int(task.observe_friction)
        self.reward_reference = task.reward_speed == "reference"
        joint = lambda name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)  # noqa: E731
        self.qd, self.qt = (int(model.jnt_qposadr[joint(j)]) for j in (mdl.DRIVE, mdl.TILT))
        self.vd, self.vt = (int(model.jnt_dofadr[joint(j)]) for j in (mdl.DRIVE, mdl.TILT))
        self.mocap = int(model.body_mocapid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, mdl.TARGET)])
        self.sensor = int(model.sensor_adr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, mdl.CONTACT_SENSOR)])
        self.radius = float(model.geom_size[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, mdl.SHELL), 0])
        self.time_limit_steps = time_limit_steps
        # Path memory: max_episode_seconds fixes the path's length; otherwise the path starts
        # START_PATH_LENGTH long (or as long as 600 steps at top speed need, if less) and doubles
        # as the robot nears its end, up to MAX_PATH_LENGTH (a path's samples do not depend on
        # its length, so when it grows is invisible to the robot; a short start makes resets cheap).
        if task.max_episode_seconds is not None:
            self.path_length, self.path_grows_by_default = path_length_for(task.max_episode_seconds, robot), False
        else:
            need = path_length_for(DEFAULT_EPISODE_STEPS * self.dt, robot)
            self.path_length = min(need, START_PATH_LENGTH, MAX_PATH_LENGTH)
            self.path_grows_by_default = self.path_length < MAX_PATH_LENGTH
        # the closest-point search covers twice a step at top speed (40 samples at the default dt)
        self.locate_ahead = max(40, int(math.ceil(2 * robot.top_speed * self.dt / SAMPLE_SPACING)))
        self.extend_margin = self.locate_ahead + _PREVIEW_OFFSETS[-1] + 3
        zones = task.friction_zones
        mu_low = min((task.friction_range or (task.friction,))[0],
                     min(z[3] for z in zones) if isinstance(zones, tuple) else
                     RANDOM_ZONES["friction"][0] if zones == "random" else math.inf)  # fmt: skip
        horizon = math.ceil(2.0 * braking_distance(task.target_speed, mu_low, robot) / SAMPLE_SPACING)
        self.grow_margin = self.extend_margin + max(MIN_PROFILE_HORIZON, horizon)  # samples before a path's end
        self.draws = task.friction_range is not None or len(task.contact_model) > 1
        lo, hi = task.friction_range or (task.friction, task.friction)
        first = ContactParams(task.contact_model[0], math.sqrt(lo * hi), task.patch_diameter)
        w = task.weights
        self._w = [w[t] for t in REWARD_TERMS]
        # per robot
        self._all = list(range(n))
        self.contacts = [first] * n
        self.models = np.array([first.model] * n, dtype=object)  # info["contact_model"]
        self.friction = np.full(n, first.friction)  # the episode's floor
        # friction zones: discs (x, y, radius, mu) per robot (radius 0: no zone), and each robot's
        # pair-friction rows, [the episode's floor, zone 0, zone 1, ...] (model.pair_friction)
        fixed = task.friction_zones if isinstance(task.friction_zones, tuple) else ()
        self.zoned = task.friction_zones is not None
        nz = len(fixed) if fixed else (RANDOM_ZONES["count"][1] if self.zoned else 0)
        self.zones = np.zeros((n, nz, 4))
        if fixed:
            self.zones[:] = fixed
        self.pair_rows = np.tile(np.array(mdl.pair_friction(first)), (n, nz + 1, 1))
        self.zone_now = np.full(n, -1, dtype=np.int64)  # the zone under each contact point, -1: none
        self.mu_now = self.friction.copy()  # the friction under each contact point
        self.torsion_now = np.full(n, _torsion(first))
        self.substeps = task.zone_update_substeps if self.zoned else task.frame_skip
        self.paths = [None] * n
        self.grows = [False] * n
        # the feasible speed profile of each robot's path and floor (gimball_env.reference), the
        # floor's mu under each sample (a list, for the observation's floor ahead) and the last
        # profile sample reached in the episode's time (SpeedProfile.advance)
        self.profiles = [None] * n
        self.floor_mu = [None] * n
        self.ref_cursor = [0] * n
        self.hint = [0] * n
        self.progress = np.zeros(n)
        self.prev_action = np.zeros((n, 2))
        self.steps = np.zeros(n, dtype=np.int64)
        self.last_obs = np.zeros((n, len(self.obs_names)))
        self.targets = np.zeros((n, 2))  # the closest path point of each robot (the target marker)

    # -- reset ---------------------------------------------------------------
    def deal(self, i: int, rng: np.random.Generator, init_qpos: np.ndarray, init_qvel: np.ndarray):
        """Start robot ``i``'s episode: draw its floor (when the kwargs ask for ranges), its
        path and its start state from ``rng``.  Returns ``(contact, qpos, qvel)``, contact
        the :class:`ContactParams` the owner must apply, or None when it is unchanged."""
        task = self.task
        contact = None
        if self.draws:
            mu = self.contacts[i].friction
            if task.friction_range is not None:
                lo, hi = task.friction_range
                mu = float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
            cm = task.contact_model[int(rng.integers(len(task.contact_model)))]
            contact = self.contacts[i].replace(model=cm, friction=mu)
            self.set_contact(i, contact)
        self.paths[i] = make_path(task.path, rng=rng, length=self.path_length, radius=task.path_radius,
                                  max_curvature=task.max_curvature)  # fmt: skip
        self.grows[i] = self.path_grows_by_default
        noise = task.reset_noise_scale
        qpos = init_qpos.copy()
        qvel = init_qvel + rng.uniform(-noise, noise, len(init_qvel))
        qpos[0:2] += rng.uniform(-noise, noise, 2)
        yaw = rng.uniform(-noise, noise)
        qpos[3:7] = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
        qpos[self.qd] += rng.uniform(-noise, noise)
        qpos[self.qt] += rng.uniform(-noise, noise)
        if self.zoned:
            self._deal_zones(i, rng)
        self._profile(i)
        self.hint[i] = 0
        self.prev_action[i] = 0.0
        self.steps[i] = 0
        return contact, qpos, qvel

    def set_contact(self, i: int, contact: ContactParams) -> None:
        self.contacts[i] = contact
        self.models[i] = contact.model
        self.friction[i] = contact.friction
        self.mu_now[i], self.torsion_now[i], self.zone_now[i] = contact.friction, _torsion(contact), -1
        self.pair_rows[i, 0] = mdl.pair_friction(contact)

    def _deal_zones(self, i: int, rng: np.random.Generator) -> None:
        """Robot i's friction zones: the fixed list, or "random" ones drawn near its path
        (RANDOM_ZONES), drawn after everything else so that the other draws stay as they were."""
        c = self.contacts[i]
        if self.task.friction_zones == "random":
            spec = RANDOM_ZONES
            count = int(rng.integers(spec["count"][0], spec["count"][1] + 1))
            self.zones[i] = 0.0
            far = spec["arc_length"][1]
            if self.paths[i].length < far + 1.0 and self.grows[i]:  # (its samples stay as they were)
                self.paths[i] = self.paths[i].extended(far + 1.0)
            path = self.paths[i]
            # a fixed path shorter than the range (max_episode_seconds): zones along the path there is
            s_hi = min(far, path.length)
            s_lo = min(spec["arc_length"][0], s_hi)
            for z in range(count):
                s_c = rng.uniform(s_lo, s_hi)
                radius = rng.uniform(*spec["radius"])
                side = rng.uniform(-spec["offset"], spec["offset"]) * radius
                mu = float(np.exp(rng.uniform(*np.log(spec["friction"]))))
                j = min(int(np.searchsorted(path.s, s_c)), len(path.s) - 1)
                (x, y), (tx, ty) = path.points[j], path.tangent[j]
                self.zones[i, z] = (x - ty * side, y + tx * side, radius, mu)
        for z, mu in enumerate(self.zones[i, :, 3].tolist()):
            self.pair_rows[i, z + 1] = mdl.pair_friction(c.replace(friction=mu)) if mu > 0 else self.pair_rows[i, 0]

    def _profile(self, i: int) -> None:
        """Robot i's feasible speed profile over its whole path, on its floor (zones included)
        and contact: the one definition, gimball_env.reference.path_profile."""
        c, path = self.contacts[i], self.paths[i]
        mu = self.friction_at(i, path.points) if self.zoned else np.full(len(path.s), c.friction)
        self.profiles[i] = path_profile(path, mu, c.model, self.task.robot, self.task.target_speed, c.patch_diameter)
        self.floor_mu[i] = mu.tolist()
        self.ref_cursor[i] = 0

    def locate_floor(self, sel, x, y) -> None:
        """The zone and friction under the contact points (x, y) of robots ``sel`` (the ball
        touches the flat floor below its centre): the lowest-mu zone that contains it, else
        the episode's floor.  Sets zone_now, mu_now and torsion_now."""
        zone = zone_under(self.zones[sel], x, y)
        self.zone_now[sel] = zone
        rows = self.pair_rows[sel][np.arange(len(zone)), zone + 1]
        self.mu_now[sel] = rows[:, 0]
        self.torsion_now[sel] = np.where(self.models[sel] == "patch", rows[:, 2], 0.0)

    def friction_at(self, i: int, points) -> np.ndarray:
        """The floor's friction at ``points`` (m, 2) for robot ``i``, by locate_floor's rule: the
        lowest-mu zone that contains a point, else the episode's floor (a map of the floor, for
        controllers that are given one)."""
        pts = np.asarray(points, float).reshape(-1, 2)
        z = self.zones[i]
        if not len(z):
            return np.full(len(pts), self.friction[i])
        zone = zone_under(np.broadcast_to(z, (len(pts), *z.shape)), pts[:, 0], pts[:, 1])
        return np.where(zone >= 0, z[zone, 3], self.friction[i])

    def floor_rows(self, sel) -> np.ndarray:
        """The pair-friction rows (m, 5) robots ``sel`` step on now (their zone_now)."""
        zone = self.zone_now[sel]
        return self.pair_rows[sel][np.arange(len(zone)), zone + 1]

    def chunks(self) -> list[int]:
        """Substeps of one env step between friction updates: the whole step without zones."""
        fs, k = self.task.frame_skip, self.substeps
        return [k] * (fs // k) + ([fs % k] if fs % k else [])

    def begin(self, ids, qpos, qvel) -> np.ndarray:
        """Observations (len(ids), obs) of robots ``ids`` at the start states the owner set."""
        k = self._kinematics(qpos, qvel)
        if self.zoned:
            self.locate_floor(ids, k["x"], k["y"])
        xs, ys = k["x"].tolist(), k["y"].tolist()
        pps = [self.paths[i].locate((x, y), 0) for i, x, y in zip(ids, xs, ys)]
        for i, pp in zip(ids, pps):
            self.hint[i] = pp.index
            self.progress[i] = pp.progress
            self.targets[i] = self.paths[i].points[pp.index]
        obs = self._observe(ids, ids, k, pps, np.array(pps, dtype=np.float64))
        self.last_obs[ids] = obs
        return obs

    # -- step ----------------------------------------------------------------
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
            ids, sel = self._all, slice(None)
        else:
            sel = ids
        self.steps[sel] += 1
        k = self._kinematics(qpos, qvel)
        # the floor the contact had in the step's last substeps (the slip measures'), then the one under it now
        mu_c, torsion_c, zone_c = self.mu_now[sel], self.torsion_now[sel], self.zone_now[sel]
        if self.zoned:
            mu_c, torsion_c, zone_c = mu_c.copy(), torsion_c.copy(), zone_c.copy()
            self.locate_floor(sel, k["x"], k["y"])
        xs, ys = k["x"].tolist(), k["y"].tolist()
        badl = bad.tolist()
        any_bad = True in badl
        pps, ends = [], []  # closest points; where each path ends the episode (inf while it grows)
        ref_v, ref_d = [], []  # the profile's speed at the closest point, its distance since the reset
        steps, dt, margin = self.steps[sel].tolist(), self.dt, self.grow_margin
        for j, i in enumerate(ids):
            if badl[j]:  # unstable: a placeholder, overwritten below
                pps.append(_NOWHERE)
                ends.append(math.inf)
                ref_v.append(0.0)
                ref_d.append(0.0)
                continue
            path = self.paths[i]
            t = steps[j] * dt
            if self.grows[i]:
                ahead = max(self.hint[i], self.ref_cursor[i])
                while self.grows[i] and ahead + margin >= len(path.xs):
                    path = self._extend_path(i, t)
            pp = path.locate((xs[j], ys[j]), self.hint[i], ahead=self.locate_ahead)
            pps.append(pp)
            ends.append(math.inf if self.grows[i] else path.length - PREVIEW_DISTANCES[-1])
            prof = self.profiles[i]
            self.ref_cursor[i], d_r = prof.advance(self.ref_cursor[i], t)
            ref_v.append(prof.speeds[pp.index])
            ref_d.append(d_r)
        table = np.array(pps, dtype=np.float64)  # (n, 5): index, progress, cross-track, heading, curvature
        ref_v, ref_d = np.array(ref_v), np.array(ref_d)
        progress = table[:, 1]
        kept = self.prev_action[sel].copy() if any_bad else None
        self.prev_action[sel] = actions
        obs = self._observe(ids, sel, k, pps, table)
        task = self.task
        w_ct, w_hd, w_pr, w_sl, w_sp, w_ctl = self._w
        cross, cos_h = obs[:, 0], obs[:, 2]
        v_s = (progress - self.progress[sel]) / self.dt
        slip_speed, spin = contact_slip(qvel[:, 0], qvel[:, 1], *k["w"], self.radius)
        terms = (
            w_ct * cross_track_reward(cross, task.tracking_scale),
            w_hd * cos_h,
            w_pr * progress_reward(v_s, task.target_speed, ref_v if self.reward_reference else None),
            -w_sl * slip_speed,
            -w_sp * np.abs(spin),
            -w_ctl * (actions * actions).sum(axis=1),
        )
        reward = terms[0] + terms[1] + terms[2] + terms[3] + terms[4] + terms[5]
        f = sensordata[:, self.sensor : self.sensor + 7]  # found, force, torque (world)
        fn = f[:, 3]
        mu = self.friction[sel]  # the episode's; the contact's own (a zone's) is mu_c
        cone, tors, usage = friction_usage(fn, np.hypot(f[:, 1], f[:, 2]), np.abs(f[:, 6]), mu_c, torsion_c)
        terminated = (np.abs(cross) > task.max_path_error) | (np.abs(k["lean"]) > task.max_lean)
        terminated |= np.abs(k["swing"]) > task.max_swing
        terminated |= progress >= np.array(ends)
        if self.time_limit_steps is None:
            truncated = np.zeros(len(ids), dtype=bool)
        else:
            truncated = self.steps[sel] >= self.time_limit_steps
        info = dict(zip(INFO_FIELDS[:6], terms))
        info.update({
            "slip_speed": slip_speed, "spin_slip": spin, "cone_usage": cone, "torsion_usage": tors,
            "friction_usage": usage, "normal_force": fn, "airborne": fn <= 0.0,
            "slipping": slip_speed > SLIP_SPEED_THRESHOLD, "cross_track_error": cross, "path_curvature": obs[:, 15],
            "heading_error": np.arctan2(obs[:, 1], cos_h), "progress": progress, "path_speed": v_s,
            "speed": np.hypot(qvel[:, 0], qvel[:, 1]), "lean": k["lean"], "x_position": k["x"],
            "y_position": k["y"], "friction": mu, "floor_friction": mu_c, "friction_zone": zone_c,
            "contact_model": self.models[sel], "reference_speed": ref_v, "reference_distance": ref_d,
            "sim_unstable": bad,
        })  # fmt: skip
        for j, i in enumerate(ids):
            if not badl[j]:
                pp = pps[j]
                self.hint[i] = pp.index
                self.targets[i] = self.paths[i].points[pp.index]
        if not any_bad:
            self.progress[sel] = progress
            self.last_obs[sel] = obs
        else:  # the unstable robots keep their task state; their rows are the last finite ones
            rows = np.flatnonzero(bad)
            good = np.flatnonzero(~bad)
            ids_a = np.asarray(ids)
            self.progress[ids_a[good]] = progress[good]
            self.last_obs[ids_a[good]] = obs[good]
            self.prev_action[ids_a[rows]] = kept[rows]
            obs[rows] = self.last_obs[ids_a[rows]]
            reward[rows] = 0.0
            terminated[rows] = False
            truncated[rows] = True
        return obs, reward, terminated, truncated, info

    # -- internals -------------------------------------------------------------
    def _kinematics(self, qpos, qvel):
        """Heading-frame quantities of the shells, arrays (n,), from qpos (n, nq) and qvel (n, nv).

        The formulas of :func:`gimball_env.contact.shell_frame` and
        :func:`~gimball_env.contact.axle_kinematics`, evaluated with as few numpy calls as
        possible (each costs about 0.3 us whatever n is, which is what a batch of one pays),
        and to the same bits (``tests/test_vector.py``)."""
        n = len(qpos)
        q4 = qpos[:, 3:7]  # the free joint comes first in qpos/qvel
        qq = (q4[:, :, None] * q4[:, None, :]).reshape(n, 16)
        g = qq.take(_QUAT_PAIRS, axis=1) * _QUAT_SIGNS
        rot = 2.0 * (g[:, 0::2] + g[:, 1::2])
        rot += _EYE9  # (n, 9): rot[:, 3 i + j] = R_ij, column j the shell's axis j in world
        t = rot.reshape(n, 3, 3) * qvel[:, None, 3:6]  # the free joint's qvel holds w in the body frame
        w = t[:, :, 0] + t[:, :, 1] + t[:, :, 2]
        a0, a1, a2 = rot[:, 1], rot[:, 4], rot[:, 7]  # the axle (shell y)
        w0, w1, w2 = w[:, 0], w[:, 1], w[:, 2]
        adot0, adot1, adot2 = w1 * a2 - w2 * a1, w2 * a0 - w0 * a2, w0 * a1 - w1 * a0
        h2 = a0 * a0 + a1 * a1
        heading = np.arctan2(-a0, a1)
        c, s = np.cos(heading), np.sin(heading)
        qd = qpos[:, self.qd]
        pend = np.sin(qd)[:, None] * rot[:, 0::3] - np.cos(qd)[:, None] * rot[:, 2::3]  # pendulum (yoke -z), world
        roll = w0 * a0 + w1 * a1 + w2 * a2
        v0, v1 = qvel[:, 0], qvel[:, 1]
        return {
            "w": (w0, w1, w2), "x": qpos[:, 0], "y": qpos[:, 1], "heading": heading, "cos": c, "sin": s,
            "forward_speed": c * v0 + s * v1, "lateral_speed": -s * v0 + c * v1,
            "lean": -np.arcsin(np.minimum(1.0, np.maximum(-1.0, a2))),
            "lean_rate": -adot2 / np.maximum(np.sqrt(h2), 1e-9),
            "swing": np.arctan2(c * pend[:, 0] + s * pend[:, 1], -pend[:, 2]),
            "swing_rate": qvel[:, self.vd] - roll, "rolling_rate": roll, "spin": w2,
            "yaw_rate": (a0 * adot1 - a1 * adot0) / np.maximum(h2, 1e-18),
            "tilt": qpos[:, self.qt], "tilt_rate": qvel[:, self.vt],
        }  # fmt: skip

    def _observe(self, ids, sel, k, pps, table):
        """Observations of robots ``ids`` from their kinematics and closest points ``pps``
        (``table``: the same as an (n, 5) array, PathPoint's fields)."""
        n = len(ids)
        o0, o1, o2, o3 = _PREVIEW_OFFSETS
        ahead = []  # the preview points, world: x at 4 distances, then y
        floor = [] if self.task.observe_floor_ahead else None  # the floor's mu there
        for i, pp in zip(ids, pps):
            path = self.paths[i]
            xs, ys, b, last = path.xs, path.ys, pp.index, len(path.xs) - 1
            m0, m1, m2, m3 = min(b + o0, last), min(b + o1, last), min(b + o2, last), min(b + o3, last)
            ahead += (xs[m0], xs[m1], xs[m2], xs[m3], ys[m0], ys[m1], ys[m2], ys[m3])
            if floor is not None:
                mu = self.floor_mu[i]
                floor += (mu[m0], mu[m1], mu[m2], mu[m3])
        ahead = np.array(ahead).reshape(n, 2, 4)
        obs = np.empty((n, len(self.obs_names)))
        c, s = k["cos"][:, None], k["sin"][:, None]
        dx, dy = ahead[:, 0] - k["x"][:, None], ahead[:, 1] - k["y"][:, None]
        obs[:, 16:24:2] = c * dx + s * dy
        obs[:, 17:24:2] = -s * dx + c * dy
        herr = table[:, 3] - k["heading"]
        obs[:, 0] = table[:, 2]
        obs[:, 1] = np.sin(herr)
        obs[:, 2] = np.cos(herr)
        obs[:, 15] = table[:, 4]
        for col, key in _OBS_COLUMNS:
            obs[:, col] = k[key]
        obs[:, 5] = self.task.target_speed
        obs[:, 24:26] = self.prev_action[sel]
        if self.task.observe_friction:
            obs[:, self._c_friction] = self.mu_now[sel]
        if floor is not None:
            obs[:, self._c_ahead : self._c_ahead + 4] = np.array(floor).reshape(n, 4)
        return obs

    def _extend_path(self, i: int, t: float = 0.0):
        """Double robot i's path (its samples so far unchanged, paths.Path.extended), up to
        MAX_PATH_LENGTH; at the cap it stops growing and the episode ends where it runs out.
        Its speed profile is recomputed over the longer path (the same numbers where the robot
        and its reference are: grow_margin), the cursor moved to time ``t``."""
        new = min(2.0 * self.paths[i].length, MAX_PATH_LENGTH)
        self.paths[i] = self.paths[i].extended(new)
        if new >= MAX_PATH_LENGTH:
            self.grows[i] = False
        self._profile(i)
        self.ref_cursor[i] = self.profiles[i].cursor_at(t)
        return self.paths[i]


def _torsion(contact: ContactParams) -> float:
    """The torsion coefficient the slip measure divides by: 0 for the point contact (condim 3, no torsion)."""
    return contact.torsion_coefficient if contact.model == "patch" else 0.0
