"""The path tracking of a task: each robot's path, its feasible speed profile, its place on both,
and their growth (a component of :class:`gimball_env.core.Tasks`, beside
:mod:`gimball_env.components`' floor, actuation, disturbances and robots).

:class:`Tracking` holds, per robot, its :class:`~gimball_env.paths.Path`, its
:class:`~gimball_env.reference.SpeedProfile` over it (on its floor, for its robot), the closest
sample (``hint``), the profile's cursor in the episode's time and the progress; a batch's
lookups go through a :class:`PathTable` of every robot's samples in one array.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from gimball_env import randomization
from gimball_env.components import Floor, Robots
from gimball_env.paths import SAMPLE_SPACING, Path, make_path, project
from gimball_env.reference import braking_distance, path_profile
from gimball_env.task import DEFAULT_EPISODE_STEPS, MAX_PATH_LENGTH, RANDOM_ZONES, TaskParams, path_length_for

PREVIEW_DISTANCES = np.array([0.5, 1.0, 1.5, 2.0])  # m of path ahead shown in the observation
PREVIEW_OFFSETS = [int(round(d / SAMPLE_SPACING)) for d in PREVIEW_DISTANCES]  # samples ahead
PREVIEW_OFFSETS_ARRAY = np.array(PREVIEW_OFFSETS)

START_PATH_LENGTH = 3.0
PATH_GROWTH = 1.5  # a growing path grows by this factor

# samples: a growing path is extended while the robot or the reference point (the profile's
# distance since the reset) is within this many samples of its end, besides the search's own
# margin, so that the profile's backward pass never sees the path's end where the robot or its
# reference is: twice the profile's braking distance from the target speed at the task's lowest
# mu (a bend brakes less hard than a straight), and at least this (5 m)
MIN_PROFILE_HORIZON = 500


class PathTable:
    """Every robot's path samples and speed profile as rows of one flat array, a ragged layout
    (robot i's samples at ``offset[i] .. offset[i] + length[i]``), so that the per-step lookups
    of a batch (:meth:`locate`, :meth:`ahead`, :meth:`advance`) are a few numpy calls whatever
    N is.  The numbers are the paths' and profiles' own, copied; the lookups give the bits of
    :meth:`gimball_env.paths.Path.locate` and
    :meth:`gimball_env.reference.SpeedProfile.advance` (``tests/test_vector.py``)."""

    ROWS = ("x", "y", "tx", "ty", "s", "heading", "curvature", "mu", "speed", "time")
    _X, _Y, _S, _MU, _SPEED, _TIME = 0, 1, 4, 7, 8, 9
    ADVANCE_WINDOW = 16  # profile samples looked at per pass of advance (a step passes a few)

    def __init__(self, n: int):
        self.data = np.zeros((len(self.ROWS), 0))
        self.offset = np.zeros(n, dtype=np.int64)
        self.length = np.zeros(n, dtype=np.int64)
        self.capacity = np.zeros(n, dtype=np.int64)
        self.used = 0
        self._advance = np.arange(1, self.ADVANCE_WINDOW + 1)

    def put(self, i: int, path: Path, mu: np.ndarray, profile) -> None:
        """Robot i's rows: its path's samples, the floor's mu under each, its profile."""
        n = len(path.s)
        if n > self.capacity[i]:
            self._allocate(i, n)
        o = int(self.offset[i])
        block = self.data[:, o : o + n]
        block[:7] = path._table.T
        block[self._MU], block[self._SPEED], block[self._TIME] = mu, profile.speed, profile.time
        self.length[i] = n

    def _allocate(self, i: int, n: int) -> None:
        """A slot of n samples for robot i at the end of the data (its old one freed), the
        live slots compacted into a data array twice their size when the end is reached."""
        self.capacity[i] = 0
        if self.used + n > self.data.shape[1]:
            size = 2 * (int(self.capacity.sum()) + n)
            data, at = np.empty((len(self.ROWS), size)), 0
            for j in np.flatnonzero(self.capacity).tolist():
                o, m = int(self.offset[j]), int(self.length[j])
                data[:, at : at + m] = self.data[:, o : o + m]
                self.offset[j] = at
                at += int(self.capacity[j])
            self.data, self.used = data, at
        self.offset[i], self.capacity[i] = self.used, n
        self.used += n

    def locate(self, rows, x, y, hint, back: int, ahead: int):
        """:meth:`gimball_env.paths.Path.locate` for robots ``rows`` (arrays): the closest sample
        to (x, y) among ``hint - back .. hint + ahead - 1`` of each one's path.  Returns
        ``(index, progress, cross_track, heading, curvature, flat)``, flat the sample's column
        in :attr:`data` (for :meth:`row`)."""
        off, n = self.offset[rows], self.length[rows]
        lo = np.maximum(hint - back, 0)
        last = np.minimum(hint + ahead, n) - 1
        # the window, its end repeated where the path ends sooner (argmin keeps the first)
        win = np.minimum(lo[:, None] + np.arange(back + ahead), last[:, None]) + off[:, None]
        dx = self.data[self._X][win] - x[:, None]
        dy = self.data[self._Y][win] - y[:, None]
        flat = win[np.arange(len(win)), (dx * dx + dy * dy).argmin(axis=1)]
        px, py, tx, ty, s, heading, kappa = self.data[:7, flat]
        progress, cross = project(x, y, px, py, tx, ty, s)
        return flat - off, progress, cross, heading, kappa, flat

    def row(self, names, flat):
        """Rows ``names`` (a name, or a tuple of them) at the flat columns ``flat`` (any shape):
        one gather, shape ``flat.shape`` for a name, ``(len(names), *flat.shape)`` for a tuple."""
        if isinstance(names, str):
            return self.data[self.ROWS.index(names), flat]
        which = np.array([self.ROWS.index(n) for n in names]).reshape(-1, *(1,) * np.ndim(flat))
        return self.data[which, flat]

    def ahead(self, rows, index, offsets):
        """The flat columns (len(rows), len(offsets)) ``offsets`` samples past ``index`` on each
        path of ``rows`` (its last sample where the path ends sooner), for :meth:`row`."""
        last = self.length[rows] - 1
        return np.minimum(index[:, None] + offsets, last[:, None]) + self.offset[rows][:, None]

    def advance(self, rows, cursor, t):
        """:meth:`gimball_env.reference.SpeedProfile.advance` for robots ``rows``: ``(cursor,
        distance)`` at times ``t``, the cursors (the last profile sample reached) searched forward
        from ``cursor`` (the profile's times do not decrease)."""
        off, last = self.offset[rows], self.length[rows] - 1
        time, s = self.data[self._TIME], self.data[self._S]
        while True:
            nxt = cursor[:, None] + self._advance
            ok = (nxt <= last[:, None]) & (time[np.minimum(nxt, last[:, None]) + off[:, None]] <= t[:, None])
            passed = ok.sum(axis=1)
            cursor = cursor + passed
            if not (passed == self.ADVANCE_WINDOW).any():
                break
        c, c1 = cursor + off, np.minimum(cursor + 1, last) + off
        t0, t1 = time[c], time[c1]
        with np.errstate(divide="ignore", invalid="ignore"):
            f = np.where((t0 < t1) & (t1 < math.inf), (t - t0) / (t1 - t0), 0.0)
        d = s[c] + np.minimum(1.0, np.maximum(0.0, f)) * (s[c1] - s[c]) - s[off]
        return cursor, np.where(cursor >= last, s[last + off] - s[off], d)


class Place(NamedTuple):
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


class Tracking:
    """The paths of ``n`` robots and their profiles, on the ``floor`` and for the ``robots`` of
    the task (their contacts, zones and drawn robots shape each profile); ``single``: one robot
    whose lookups are its path's own (no :class:`PathTable`)."""

    def __init__(self, task: TaskParams, n: int, floor: Floor, robots: Robots, single: bool):
        self.task, self.dt, self.floor, self.robots = task, task.dt, floor, robots
        # the path and its horizons are sized for the fastest robot and the weakest brakes that
        # robot_randomization draws (the nominal robot without it)
        robot, weak, _ = randomization.extremes(task.robot, task.robot_randomization)
        # Path memory: max_episode_seconds fixes the path's length; otherwise the path starts
        # START_PATH_LENGTH long (or as long as 600 steps at top speed need, if less) and grows by PATH_GROWTH
        # as the robot nears its end, up to MAX_PATH_LENGTH (a path's samples do not depend on
        # its length, so when it grows is invisible to the robot; a short start makes resets cheap).
        # the closest-point search covers twice a step at top speed (40 samples at the default dt)
        self.locate_ahead = max(40, int(math.ceil(2 * robot.top_speed * self.dt / SAMPLE_SPACING)))
        self.extend_margin = self.locate_ahead + PREVIEW_OFFSETS[-1] + 3
        zones = task.friction_zones
        mu_low = min(
            (task.friction_range or (task.friction,))[0],
            min(z[3] for z in zones)
            if isinstance(zones, tuple)
            else RANDOM_ZONES["friction"][0]
            if zones == "random"
            else math.inf,
        )
        horizon = math.ceil(2.0 * braking_distance(task.target_speed, mu_low, weak) / SAMPLE_SPACING)
        self.grow_margin = self.extend_margin + max(MIN_PROFILE_HORIZON, horizon)  # samples before a path's end
        if task.max_episode_seconds is not None:
            self.path_length, self.path_grows_by_default = path_length_for(task.max_episode_seconds, robot), False
        else:
            need = path_length_for(DEFAULT_EPISODE_STEPS * self.dt, robot)
            # START_PATH_LENGTH beyond the growth margin: short, so that a reset is cheap (a growth
            # computes only what it adds)
            start = START_PATH_LENGTH + (self.grow_margin + 1) * SAMPLE_SPACING
            self.path_length = min(need, start, MAX_PATH_LENGTH)
            self.path_grows_by_default = self.path_length < MAX_PATH_LENGTH
        self.paths = [None] * n
        self.grows = np.zeros(n, dtype=bool)
        self.end = np.full(n, math.inf)  # the progress at which each path ends the episode (inf while it grows)
        # the feasible speed profile of each robot's path and floor (gimball_env.reference), the
        # floor's mu under each sample (a list, for the observation's floor ahead) and the last
        # profile sample reached in the episode's time (SpeedProfile.advance)
        self.profiles = [None] * n
        self.floor_mu = [None] * n
        self.ref_cursor = np.zeros(n, dtype=np.int64)
        self.hint = np.zeros(n, dtype=np.int64)  # each robot's closest path sample
        self.table = None if single else PathTable(n)  # the batch's path lookups
        self.progress = np.zeros(n)
        self.start = np.zeros(n)  # each robot's progress at its reset (the distance covered is from there)
        self.targets = np.zeros((n, 2))  # the closest path point of each robot (the target marker)

    def deal(self, i: int, rng: np.random.Generator) -> None:
        """Robot i's path for the episode, drawn from ``rng`` (its profile follows with :meth:`profile`,
        once the floor and the robot are drawn)."""
        task = self.task
        self.paths[i] = make_path(
            task.path, rng=rng, length=self.path_length, radius=task.path_radius, max_curvature=task.max_curvature
        )
        self.grows[i] = self.path_grows_by_default

    def keep(self, where, place: Place) -> None:
        """Store the place of the robots ``where`` (a slice or indices) after a good step: the
        closest sample (the next search's hint), the reference's cursor, the target point there
        and the progress."""
        self.hint[where], self.ref_cursor[where] = place.index, place.cursor
        self.targets[where] = self.table.row(("x", "y"), place.flat).T
        self.progress[where] = place.progress

    def keep_one(self, index: int, cursor: int, progress: float, target) -> None:
        """:meth:`keep` for the single robot on Python numbers (``Tasks.step_one``)."""
        self.hint[0], self.ref_cursor[0], self.progress[0] = index, cursor, progress
        self.targets[0] = target

    def place(self, sel, rows, k, t):
        """Robots ``rows``' place on their paths after a step (a :class:`Place` of arrays), from their
        kinematics ``k`` (:func:`gimball_env.observables.kinematics`) at time ``t``, with the preview
        points ahead (x, y rows) and, with ``observe_floor_ahead``, the friction there."""
        table = self.table
        index, progress, cross, heading, kappa, flat = table.locate(
            rows, k["x"], k["y"], self.hint[sel], 15, self.locate_ahead
        )
        cursor, ref_d = table.advance(rows, self.ref_cursor[sel], t)
        ref_v = table.row("speed", flat)
        # reward_speed="schedule": the speed of the reference itself at this time (its last sample reached)
        asked = table.row("speed", table.offset[rows] + cursor) if self.task.reward_speed == "schedule" else ref_v
        floor_ahead = self.task.observe_floor_ahead
        at = table.ahead(rows, index, PREVIEW_OFFSETS_ARRAY)  # the preview points' columns, once
        look = table.row(("x", "y", "mu") if floor_ahead else ("x", "y"), at)
        place = Place(index, progress, cross, heading, kappa, flat, cursor, ref_d, ref_v, asked)
        return place, look[:2], look[2].T if floor_ahead else None

    def grow_near(self, sel, rows, t, good) -> None:
        """Grow the paths of robots ``sel`` (rows ``rows``, times ``t``) that are not ``good``-less
        and whose robot or reference is within grow_margin of the end: before the step's lookups."""
        if self.grows[sel].any():
            near = self.grows[sel] & good
            near &= np.maximum(self.hint[sel], self.ref_cursor[sel]) + self.grow_margin >= self.table.length[sel]
            for j in np.flatnonzero(near).tolist():
                self.grow(int(rows[j]), float(t[j]))

    def profile(self, i: int, previous=None) -> None:
        """Robot i's feasible speed profile over its whole path (``_floor_profile``), set with
        what follows from it: the floor's mu list, the cursor, the path's end, the PathTable."""
        path = self.paths[i]
        mu, prof = self.floor_profile(i, path, previous)
        self.profiles[i] = prof
        self.floor_mu[i] = mu.tolist()
        self.ref_cursor[i] = 0
        self.end[i] = math.inf if self.grows[i] else path.length - PREVIEW_DISTANCES[-1]
        if self.table is not None:
            self.table.put(i, path, mu, prof)

    def floor_profile(self, i: int, path: Path, previous=None):
        """(the floor's mu under each of ``path``'s samples, its feasible profile) for robot i's
        floor (zones included) and contact: the one definition, gimball_env.reference.path_profile."""
        c = self.floor.contacts[i]
        mu = self.floor.friction_at(i, path.points) if self.floor.zoned else np.full(len(path.s), c.friction)
        return mu, path_profile(
            path, mu, c.model, self.robots.params[i], self.task.target_speed, c.patch_diameter, previous
        )

    def set_path(self, i: int, path: Path) -> None:
        """Give robot i another path (it does not grow), its profile recomputed on it."""
        self.paths[i] = path
        self.grows[i] = False
        self.profile(i)

    def look_ahead(self, i: int, index: int):
        """Robot i's preview points (x at PREVIEW_DISTANCES, then y) and the floor's mu there
        (None without observe_floor_ahead), read from its path's lists."""
        path = self.paths[i]
        xs, ys, last = path.xs, path.ys, len(path.xs) - 1
        m0, m1, m2, m3 = (min(index + o, last) for o in PREVIEW_OFFSETS)
        fa = None
        if self.task.observe_floor_ahead:
            mu = self.floor_mu[i]
            fa = (mu[m0], mu[m1], mu[m2], mu[m3])
        return (xs[m0], xs[m1], xs[m2], xs[m3]), (ys[m0], ys[m1], ys[m2], ys[m3]), fa

    def grow(self, i: int, t: float) -> None:
        """Extend robot i's path while it or its reference is within grow_margin of its end."""
        path, ahead = self.paths[i], max(int(self.hint[i]), int(self.ref_cursor[i]))
        while self.grows[i] and ahead + self.grow_margin >= len(path.xs):
            path = self.extend_path(i, t)

    def horizon_distances(self, i: int, steps: int) -> np.ndarray:
        """Robot i's reference distance at each step after ``steps`` to the horizon, from its
        profile over its path grown as far as the horizon needs."""
        dt, last = self.dt, self.task.horizon_steps
        # the path grown as far as the horizon needs, as a copy: robot i's own path, profile and
        # the batch's PathTable stay as they are (a growth here could move the table's rows that
        # the step still reads for the other robots)
        spare = self.grow_margin * SAMPLE_SPACING
        path, prof, grows = self.paths[i], self.profiles[i], bool(self.grows[i])
        while grows and prof.distance_at(last * dt) + spare >= path.length:
            new = grown_length(path.length)
            path, grows = path.extended(new), new < MAX_PATH_LENGTH
            prof = self.floor_profile(i, path, prof)[1]
        return prof.distance_at(np.arange(steps + 1, last + 1) * dt)

    def extend_path(self, i: int, t: float = 0.0):
        """Grow robot i's path by half (its samples so far unchanged, paths.Path.extended), up to
        MAX_PATH_LENGTH; at the cap it stops growing and the episode ends where it runs out.
        Its speed profile is extended over the longer path (reference.speed_profile's
        ``previous``: the numbers of a whole recomputation, and unchanged where the robot and
        its reference are, by grow_margin), the cursor moved to time ``t``."""
        new = grown_length(self.paths[i].length)
        self.paths[i] = self.paths[i].extended(new)
        if new >= MAX_PATH_LENGTH:  # (the length asked for: the path's own may fall short of it by a sample)
            self.grows[i] = False
        self.profile(i, previous=self.profiles[i])
        self.ref_cursor[i] = self.profiles[i].cursor_at(t)
        return self.paths[i]


def grown_length(length: float) -> float:
    """The length (m) a growing path of ``length`` grows to: PATH_GROWTH times it, up to MAX_PATH_LENGTH."""
    return min(PATH_GROWTH * length, MAX_PATH_LENGTH)
