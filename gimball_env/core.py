"""The GimBall task over a batch of robots: the one definition of the episode.

:class:`Tasks` holds, for N robots on one compiled model, everything of the task that is not
MuJoCo's state, in components that each own their arrays and their reset and step, as
dm_control's composer splits a task into entities:

- :class:`gimball_env.tracking.Tracking`: paths, their profiles, growth and each robot's place
  on its path (:class:`~gimball_env.tracking.PathTable` for a batch);
- :class:`gimball_env.components.Floor`: the friction and its zones;
  :class:`~gimball_env.components.Actuation`: latency and lag;
  :class:`~gimball_env.components.Disturbances`: pushes and sensor noise;
  :class:`~gimball_env.components.Robots`: the robots drawn per episode;
- :mod:`gimball_env.observables`: the observation's entries by name (composer's observables);
- :mod:`gimball_env.scoring`: the reward, termination and info of a step (composer's
  ``get_reward`` and ``should_terminate_episode``), with :class:`gimball_env.lag.Lag`.

From MuJoCo's state arrays (``qpos`` (n, nq), ``qvel`` (n, nv), ``sensordata`` (n, nsensordata),
rows of one :class:`mujoco.MjData` or of a :class:`mujoco.batch.Batch`) a step computes the
observation, the reward terms, the termination and the ``info`` fields, over a leading batch
axis with numpy. ``GimBall-v0`` (:class:`gimball_env.env.GimBallEnv`) is a batch of one; the
batched envs (:mod:`gimball_env.vector`) step N robots in ``mujoco.batch`` and call the same
code, so for the same seeds and actions they give the same numbers (``tests/test_vector.py``).
Both run the one physics sequence :meth:`Tasks.physics` over a backend of
:mod:`gimball_env.simulators`.

The physics owner (the env) steps MuJoCo and resets it; this module never touches MuJoCo's
data. A reset of robot i is two calls: :meth:`Tasks.deal` draws its floor, its path and its
noisy start state from robot i's RNG (in the order the single env always drew them), the owner
writes that state and runs ``mj_forward``, then :meth:`Tasks.begin` observes it.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from gimball_env import model as mdl
from gimball_env.components import Actuation, Disturbances, Floor, Robots
from gimball_env.lag import Lag
from gimball_env.observables import assemble, kinematics, noise_scales, observation_names, observation_terms
from gimball_env.scoring import Contact, Scoring, Where
from gimball_env.task import TaskParams
from gimball_env.tracking import Place, Tracking

_ONE = slice(0, 1)  # the single robot's row
# MuJoCo's bound on a sane state value (mjMAXVAL): mj_step resets the data above it
_MAXVAL = 1e10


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
        self.scoring = Scoring(task, self.lag, self.sensor)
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
        """The observation (gimball_env.observables.assemble) and its terms by name."""
        task = self.task
        terms = observation_terms(
            k, cross, heading, kappa, ax, ay, task.target_speed, previous, mu_now if task.observe_friction else None, fa
        )
        return assemble(self.obs_names, terms), terms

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
                x, y = sim.contact_points(sel)
                if floor.unchanged(sel, x, y):  # (no zone's edge within reach: the floor as it was)
                    sim.advance(ids, n)
                    continue
                floor.locate(sel, x, y)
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
        place, ahead, fa = self.tracking.place(sel, rows, k, t)
        any_bad = not good.all()
        kept = self.prev_action[sel].copy() if any_bad else None
        self.prev_action[sel] = actions
        obs, terms = self._observation(
            k, place.cross, place.heading, place.kappa, ahead[0].T, ahead[1].T, fa, actions.T, floor.mu_now[sel]
        )
        tracking = self.tracking
        where = Where(
            place.progress,
            place.ref_v,
            place.asked,
            place.ref_d,
            tracking.progress[sel],
            tracking.end[sel],
            tracking.start[sel],
            self.steps[sel],
        )
        contact = Contact(mu_c, torsion_c, zone_c, floor.friction[sel], floor.models[sel], self.robots.radius_of(sel))
        reward, term, info, phi = self.scoring.outcome(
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
            self._keep(rows[good_rows], Place(*(a[good_rows] for a in place)), phi, obs[good_rows])
            bad_rows = np.flatnonzero(bad)
            b = rows[bad_rows]
            self.prev_action[b] = kept[bad_rows]
            obs[bad_rows] = self.last_obs[b]
            reward[bad_rows], term[bad_rows], truncated[bad_rows] = 0.0, False, True
        return obs, reward, term, truncated, info

    def _keep(self, where, place, phi, obs) -> None:
        """Store the task state of the robots ``where`` (a slice or indices) after a good step."""
        self.tracking.keep(where, place)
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
        where = Where(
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
        contact = Contact(mu_c, torsion_c, zone_c, float(floor.friction[0]), floor.models[0], radius)
        reward, term, info, phi = self.scoring.outcome(
            k, terms, where, contact, action[0], action[1], sensordata.tolist(), False, (0,), float(self.lag.phi[0])
        )
        if self.disturbances.noise is not None:
            obs = self.disturbances.noisy([0], obs[None])[0]
        self.prev_action[0] = action
        tracking.keep_one(pp.index, cursor, pp.progress, path.points[pp.index])
        self.lag.phi[0] = phi
        self.last_obs[0] = obs
        truncated = self.time_limit_steps is not None and steps >= self.time_limit_steps
        return obs, reward, term, truncated, info  # Python numbers throughout (tests/test_env.py)
