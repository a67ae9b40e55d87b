"""The parts of a task that own per-robot state, each with its arrays, its draws at a reset and
its work in a step (as dm_control's composer gives each physical thing an entity):

- :class:`Floor`: the episode's contact and friction, its friction zones and the zone under
  each robot's contact point;
- :class:`Actuation`: the action latency and the actuator lag between policy and motors;
- :class:`Disturbances`: observation noise and pushes, from each robot's generator;
- :class:`Robots`: the robot each episode draws (``robot_randomization``) or the nominal one.

:class:`gimball_env.core.Tasks` composes them with the path tracking, the observation and the
reward; the single env and the batched one reach them through it. Every method works on one
robot's index or on a batch's rows alike. A part's draws at a reset come from the generator it
is handed, in the order ``Tasks.deal`` calls them (which keeps every seed's episode as it was).
"""

from __future__ import annotations

import math

import numpy as np

from gimball_env import model as mdl
from gimball_env import randomization
from gimball_env.params import ContactParams, RobotParams
from gimball_env.paths import Path
from gimball_env.task import RANDOM_ZONES, TaskParams


def torsion(contact: ContactParams) -> float:
    """The torsion coefficient the slip measure divides by: 0 for the point contact (condim 3, no torsion)."""
    return contact.torsion_coefficient if contact.model == "patch" else 0.0


def zone_under(zones: np.ndarray, x, y) -> np.ndarray:
    """The friction zone under each floor point (x[j], y[j]) among its discs ``zones[j]``
    ((m, k, 4): x, y, radius, mu; radius 0 for none): the lowest-mu disc that contains the
    point, -1 where none does. The one rule of which zone a contact meets."""
    inside = (x[:, None] - zones[:, :, 0]) ** 2 + (y[:, None] - zones[:, :, 1]) ** 2 < zones[:, :, 2] ** 2
    k = np.where(inside, zones[:, :, 3], np.inf).argmin(axis=1)
    return np.where(inside.any(axis=1), k, -1)


class Floor:
    """The floor of ``n`` robots: each episode's contact (drawn when the task gives a friction
    range or several contact models), its friction zones (discs x, y, radius, mu; radius 0: no
    zone) and each robot's pair-friction rows [the episode's floor, zone 0, zone 1, ...] (what
    model.pair_friction is set to), and the zone, mu and torsion under each contact point now."""

    def __init__(self, task: TaskParams, n: int):
        self.task = task
        self.draws = task.friction_range is not None or len(task.contact_model) > 1
        lo, hi = task.friction_range or (task.friction, task.friction)
        first = ContactParams(task.contact_model[0], math.sqrt(lo * hi), task.patch_diameter)
        self.contacts = [first] * n
        self.models = np.array([first.model] * n, dtype=object)  # info["contact_model"]
        self.friction = np.full(n, first.friction)  # the episode's floor
        fixed = task.friction_zones if isinstance(task.friction_zones, tuple) else ()
        self.zoned = task.friction_zones is not None
        nz = len(fixed) if fixed else (RANDOM_ZONES["count"][1] if self.zoned else 0)
        self.zones = np.zeros((n, nz, 4))
        if fixed:
            self.zones[:] = fixed
        self.pair_rows = np.tile(np.array(mdl.pair_friction(first)), (n, nz + 1, 1))
        self.zone_now = np.full(n, -1, dtype=np.int64)  # the zone under each contact point, -1: none
        self.mu_now = self.friction.copy()  # the friction under each contact point
        self.torsion_now = np.full(n, torsion(first))
        self.substeps = task.zone_update_substeps if self.zoned else task.frame_skip
        # where each robot's contact point was at its last locate, and how far it may move from
        # there without crossing a zone's edge (-inf: locate again; see :meth:`unchanged`)
        self.anchor = np.zeros((2, n))
        self.clear = np.full(n, -np.inf)

    def draw_contact(self, i: int, rng: np.random.Generator) -> ContactParams | None:
        """Robot i's contact for the episode, drawn from ``rng`` and set, when the task draws one
        (else None: unchanged)."""
        if not self.draws:
            return None
        task = self.task
        mu = self.contacts[i].friction
        if task.friction_range is not None:
            lo, hi = task.friction_range
            mu = float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
        cm = task.contact_model[int(rng.integers(len(task.contact_model)))]
        contact = self.contacts[i].replace(model=cm, friction=mu)
        self.set_contact(i, contact)
        return contact

    def set_contact(self, i: int, contact: ContactParams) -> None:
        self.contacts[i] = contact
        self.models[i] = contact.model
        self.friction[i] = contact.friction
        self.mu_now[i], self.torsion_now[i], self.zone_now[i] = contact.friction, torsion(contact), -1
        self.pair_rows[i, 0] = mdl.pair_friction(contact)
        self.clear[i] = -np.inf

    def deal_zones(self, i: int, rng: np.random.Generator, path: Path, grows: bool) -> Path:
        """Robot i's friction zones: the fixed list, or "random" ones drawn near ``path``
        (RANDOM_ZONES). Returns the path, extended (its samples as they were) where a growing
        path is shorter than the zones' range."""
        c = self.contacts[i]
        if self.task.friction_zones == "random":
            spec = RANDOM_ZONES
            count = int(rng.integers(spec["count"][0], spec["count"][1] + 1))
            self.zones[i] = 0.0
            far = spec["arc_length"][1]
            if path.length < far + 1.0 and grows:
                path = path.extended(far + 1.0)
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
        self.clear[i] = -np.inf
        return path

    def locate(self, sel, x, y) -> None:
        """The zone and friction under the contact points (x, y) of robots ``sel`` (the ball
        touches the flat floor below its centre): the lowest-mu zone that contains it, else
        the episode's floor.  Sets zone_now, mu_now and torsion_now."""
        zones = self.zones[sel]
        zone = zone_under(zones, x, y)
        self.zone_now[sel] = zone
        rows = self.pair_rows[sel][np.arange(len(zone)), zone + 1]
        self.mu_now[sel] = rows[:, 0]
        self.torsion_now[sel] = np.where(self.models[sel] == "patch", rows[:, 2], 0.0)
        self.anchor[0, sel], self.anchor[1, sel] = x, y
        edge = np.abs(np.hypot(x[:, None] - zones[:, :, 0], y[:, None] - zones[:, :, 1]) - zones[:, :, 2])
        self.clear[sel] = np.where(zones[:, :, 2] > 0, edge, np.inf).min(axis=1, initial=np.inf)

    def unchanged(self, sel, x, y) -> bool:
        """Whether the contact points (x, y) of robots ``sel`` are each nearer to where
        :meth:`locate` last put them than to any zone's edge was from there: then no disc's
        containment can have changed (the triangle inequality), so their zone, friction and
        pair rows are locate's of now, to the bit, and the substeps may skip it. (A margin of
        1 nm stands for the rounding of the squared distances zone_under compares.)"""
        if len(x) == 1:  # (one robot, the single env's every substep: floats, a tenth of the arrays' cost)
            i = 0 if isinstance(sel, slice) else int(sel[0])
            return math.hypot(x[0] - self.anchor[0, i], y[0] - self.anchor[1, i]) < self.clear[i] - 1e-9
        moved = np.hypot(x - self.anchor[0, sel], y - self.anchor[1, sel])
        return bool((moved < self.clear[sel] - 1e-9).all())

    def moved(self, sel, x, y):
        """The floor robots ``sel`` had in their step's last substeps, (mu, torsion, zone) arrays (what
        the slip measures read); then :meth:`locate` the one under them now, at (x, y)."""
        passed = self.mu_now[sel], self.torsion_now[sel], self.zone_now[sel]
        if not self.zoned:  # (the floor does not change under them)
            return passed
        passed = tuple(a.copy() for a in passed)
        self.locate(sel, x, y)
        return passed

    def friction_at(self, i: int, points) -> np.ndarray:
        """The floor's friction at ``points`` (m, 2) for robot ``i``, by :meth:`locate`'s rule: the
        lowest-mu zone that contains a point, else the episode's floor (a map of the floor, for
        controllers that are given one)."""
        pts = np.asarray(points, float).reshape(-1, 2)
        z = self.zones[i]
        if not len(z):
            return np.full(len(pts), self.friction[i])
        zone = zone_under(np.broadcast_to(z, (len(pts), *z.shape)), pts[:, 0], pts[:, 1])
        return np.where(zone >= 0, z[zone, 3], self.friction[i])

    def rows(self, sel) -> np.ndarray:
        """The pair-friction rows (m, 5) robots ``sel`` step on now (their zone_now)."""
        zone = self.zone_now[sel]
        return self.pair_rows[sel][np.arange(len(zone)), zone + 1]

    def chunks(self) -> list[int]:
        """Substeps of one env step between friction updates: the whole step without zones."""
        fs, k = self.task.frame_skip, self.substeps
        return [k] * (fs // k) + ([fs % k] if fs % k else [])


class Actuation:
    """What stands between the policy's action and the motors of ``n`` robots: each robot's
    latency (env steps; its last actions in a ring of most + 1 slots written at slot
    steps % (most + 1); None without latency) and its actuator lag (the command follows the
    delayed action through a first-order lag, u += alpha (a - u) once per env step,
    alpha = 1 - exp(-dt / tau), 1: no lag; held over the step's substeps; None without it).
    ``steps``: the owner's step counter of each robot (read, not written)."""

    def __init__(self, task: TaskParams, n: int, steps: np.ndarray):
        self.task, self.steps = task, steps
        lo, most = task.latency_range
        self.latency = np.full(n, lo, dtype=np.int64)
        self.sent = np.zeros((n, most + 1, 2)) if most > 0 else None
        self.lag_alpha = np.ones(n)
        self.lagged = np.zeros((n, 2)) if task.lag_range[1] > 0 else None
        self.acts_later = self.sent is not None or self.lagged is not None  # (else actions go straight through)

    def deal_latency(self, i: int, rng: np.random.Generator) -> None:
        """Robot i's latency for the episode, the motors idle."""
        if self.sent is not None:
            lo, hi = self.task.latency_range
            self.latency[i] = lo if lo == hi else int(rng.integers(lo, hi + 1))
            self.sent[i] = 0.0

    def deal_lag(self, i: int, rng: np.random.Generator) -> None:
        """Robot i's actuator lag for the episode, the motors idle."""
        if self.lagged is not None:
            lo, hi = self.task.lag_range
            tau = lo if lo == hi else float(rng.uniform(lo, hi))
            self.lag_alpha[i] = 1.0 if tau == 0.0 else -math.expm1(-self.task.dt / tau)
            self.lagged[i] = 0.0

    def delayed(self, rows, actions: np.ndarray) -> np.ndarray:
        """The actions that reach robots ``rows``' motors this step (rows of (len, 2), or one
        robot's (2,) for ``rows`` an int): each its own, ``latency`` env steps late (zeros
        before its episode has that many), then through its actuator lag; ``actions`` the
        policy's, now. Call it once per step, before the physics."""
        if self.sent is not None:
            ring = self.sent.shape[1]
            now = self.steps[rows] % ring
            self.sent[rows, now] = actions
            actions = self.sent[rows, (self.steps[rows] - self.latency[rows]) % ring]
        if self.lagged is not None:
            alpha = self.lag_alpha[rows]
            u = self.lagged[rows]
            u = u + (alpha if np.ndim(alpha) == 0 else alpha[:, None]) * (np.asarray(actions, float) - u)
            self.lagged[rows] = u
            return u
        return actions


class Disturbances:
    """Observation noise and pushes of ``n`` robots: each observation entry's std (``scales``,
    None: no noise), each robot's bias for the episode, and the generator its noise and pushes
    come from (the owner's: the single env's np_random, the batch's per env)."""

    def __init__(self, task: TaskParams, n: int, scales: np.ndarray | None, dt: float):
        self.task, self.dt = task, dt
        self.noise = scales
        self.bias = np.zeros((n, 0 if scales is None else len(scales)))
        self.rngs = [None] * n

    def deal(self, i: int, rng: np.random.Generator) -> None:
        """Robot i's noise bias for the episode, and its generator for the episode's noise and pushes."""
        if self.noise is not None:
            self.bias[i] = self.noise * rng.uniform(-0.5, 0.5, len(self.noise))
        if self.noise is not None or self.task.pushes is not None:
            self.rngs[i] = rng

    def noisy(self, rows, obs: np.ndarray) -> np.ndarray:
        """``obs`` (len(rows), obs) as the robots' sensors give it: plus each robot's bias and a
        draw of white noise from its generator (one draw per robot and step, in row order)."""
        white = np.array([self.rngs[i].standard_normal(len(self.noise)) for i in rows])
        return obs + self.bias[rows] + self.noise * white

    def push_forces(self, rows) -> np.ndarray | None:
        """The forces (len(rows), 3) to apply to each robot's shell through this step (world,
        horizontal), or None when no robot of ``rows`` is pushed: each robot is pushed with
        probability rate * dt per step (a Poisson process of the ``pushes`` rate), its impulse
        uniform in the range and its direction uniform, spread over the step (force = impulse /
        dt). One draw per robot and step from its generator, in row order, before the physics."""
        rate, lo, hi = self.task.pushes
        out = None
        for j, i in enumerate(rows):
            rng = self.rngs[i]
            if rng.random() < rate * self.dt:
                impulse, angle = rng.uniform(lo, hi), rng.uniform(-math.pi, math.pi)
                if out is None:
                    out = np.zeros((len(rows), 3))
                out[j, 0], out[j, 1] = impulse / self.dt * math.cos(angle), impulse / self.dt * math.sin(angle)
        return out


class Robots:
    """The robot of each of ``n`` episodes: drawn from ``robot_randomization`` at each reset
    (gimball_env.randomization), which the owner writes into its model (model.RobotFields), or
    the nominal one; their shell radii for the slip measure (``radii``, None without
    randomisation: the nominal ``radius``)."""

    def __init__(self, task: TaskParams, n: int, radius: float):
        self.task, self.radius = task, radius
        self.randomized = task.robot_randomization is not None
        self.params = [task.robot] * n
        self.radii = np.full(n, radius) if self.randomized else None

    def deal(self, i: int, rng: np.random.Generator) -> RobotParams | None:
        """Robot i's robot for the episode, drawn from ``rng`` (None without randomisation)."""
        if not self.randomized:
            return None
        self.params[i] = robot = randomization.draw(self.task.robot, self.task.robot_randomization, rng)
        self.radii[i] = robot.radius
        return robot

    def radius_of(self, sel):
        """The shell radius of robots ``sel`` (an index or rows): the nominal one without randomisation."""
        return self.radius if self.radii is None else self.radii[sel]
