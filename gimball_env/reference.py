"""The feasible speed profile: the fastest the robot can follow a path on a floor, one definition.

Along a path (its samples' arc length and curvature), a floor (the friction
coefficient under each sample, friction zones included) and a contact model,
:func:`speed_profile` gives the largest speed at each sample that

- asks the contact for no more friction than the floor gives: the lateral share
  of eqs (29-31), v^2 |kappa| / g (the centripetal term v Omega = v^2 kappa
  whatever the path gain), within ``FRICTION_MARGIN`` of mu; while the speed
  changes, the forward term joins it on MuJoCo's elliptic cone, and on a patch
  the vertical torque (27) that the turn's precession then needs,
  Tz = (J - I0) omega_dot sin(theta), takes its share of the same ellipse,
  (mu_a / mu)^2 + (Tz / Tz_max)^2 <= 1 with Tz_max = mu m g d / 3 (33), as the
  slip sweep's ``usable_lateral_mu`` computes it;
- needs no more lean than the pendulum can hold at that speed: the lean that
  turns on kappa (the kinematic relation (6) on a patch, the dynamic one (17) on
  a point contact) at most ``LEAN_MARGIN`` of the steady lean at full tilt,
  sin(beta_max) / (1 + v^2 / V0^2), where ``V0_SQ`` is the one constant fitted
  on MuJoCo (``python -m agents.model_based --calibrate``);
- stays under the task's target speed;

and then bounds acceleration and braking between samples, by the friction
left over from the turn and by the pendulum's limit m_p g l / (R (m + I0/R^2))
(the forward acceleration that needs the pendulum held horizontal), in a
forward pass from rest at the path's start and a backward pass from its end
(the method of Kapania, Subosits and Gerdes 2016 for racing lines). The
profile's ``time`` is when a robot driving it from rest reaches each sample, so
``distance_at(t)`` is the distance it would have covered ``t`` seconds after
the reset: the benchmark's ``reference_distance``.

The env (``info["reference_speed"]``, ``info["reference_distance"]``, the v1
reward), the model-based controller (the oracle) and the protocol's success
rule all use this one profile; docs/physics.md states it and
``python -m agents.reference_check`` shows on MuJoCo that it is the limit,
from both sides (docs/validation/reference.md).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from gimball_env import analytic as an
from gimball_env.params import GRAVITY, RobotParams

V0_SQ = 0.2346  # m^2/s^2: steady lean = sin(beta) / (1 + v^2 / V0^2), fitted on MuJoCo by
#                 python -m agents.model_based --calibrate (RobotParams(), mu = 1, 10 steady turns)
SIN_BETA_MAX = 0.985  # the largest side tilt planned with, sin(beta) (the servo's range is 1.4 rad)
# share of the steady lean at full tilt planned with: none held back (python -m agents.reference_check:
# at 1.10-1.15 x the profile the oracle already leaves the path where the lean binds)
LEAN_MARGIN = 1.0
# share of the friction ellipse planned with (the oracle slides from 1.10-1.15 x the profile: its
# tracking and lean transients use the rest)
FRICTION_MARGIN = 0.8
ACCEL_MARGIN = 0.5  # plan accelerations for at most this share of the pendulum's limit


def lean_for_curvature(kappa, contact_model: str, robot: RobotParams):
    """The lean (rad, signed as kappa) that turns on curvature ``kappa`` (1/m, array or scalar):
    the kinematic relation (6) tan(lean) = R kappa on a patch; on a point contact the dynamic
    one (17), 1/r = I0 sin / (R cos J(lean)), solved by a fixed point on
    tan(lean) = R kappa J / I0 with the pendulum's own inertia as Ipz."""
    k = np.abs(np.asarray(kappa, float))
    R, I0, I = robot.radius, robot.shell_axial_inertia, robot.shell_transverse_inertia
    lean = np.arctan(R * k)
    if contact_model != "patch":
        for _ in range(8):
            lean = np.arctan(R * k * an.vertical_inertia(lean, I, I0, robot.pendulum_inertia) / I0)
    out = np.copysign(lean, kappa)
    return float(out) if out.ndim == 0 else out


def pendulum_acceleration_limit(robot: RobotParams) -> float:
    """m_p g l / (R (m + I0 / R^2)): the forward acceleration that needs the pendulum held
    horizontal (beyond it the pendulum swings over)."""
    R = robot.radius
    return robot.pendulum_gravity_torque / (R * (robot.total_mass + robot.shell_axial_inertia / R**2))


def braking_distance(speed: float, mu: float, robot: RobotParams) -> float:
    """The distance (m) the profile takes to brake to rest from ``speed`` on a straight at friction
    ``mu``: at its planned deceleration, the smaller of the friction's and the pendulum's share."""
    a = min(ACCEL_MARGIN * pendulum_acceleration_limit(robot), FRICTION_MARGIN * mu * GRAVITY)
    return speed * speed / (2.0 * a)


@dataclass(frozen=True)
class SpeedProfile:
    """A feasible speed profile over a path's samples (see the module doc). ``speeds`` and the
    cursor methods work on Python-list copies, for the env's per-step scalar lookups (as
    paths.Path keeps ``xs`` and ``ys``)."""

    s: np.ndarray  # arc length of each sample (m)
    speed: np.ndarray  # the profile (m/s): from rest at s[0]
    cap: np.ndarray  # the pointwise bound (m/s) before the acceleration passes
    time: np.ndarray  # when a robot driving the profile from rest reaches each sample (s; inf past a stop)

    def __post_init__(self):
        object.__setattr__(self, "speeds", self.speed.tolist())
        object.__setattr__(self, "_t", self.time.tolist())
        object.__setattr__(self, "_s", self.s.tolist())

    def cursor_at(self, t: float) -> int:
        """The last sample the profile has reached by time ``t``."""
        return max(0, bisect.bisect_right(self._t, t) - 1)

    def advance(self, cursor: int, t: float) -> tuple[int, float]:
        """(cursor, distance at ``t``), the cursor searched forward from ``cursor`` (a time that
        only grows within an episode walks each sample once)."""
        time, last = self._t, len(self._t) - 1
        while cursor < last and time[cursor + 1] <= t:
            cursor += 1
        return cursor, self._distance(cursor, t)

    def _distance(self, c: int, t: float) -> float:
        """Distance covered at time ``t`` with sample ``c`` the last reached: linear in time between
        samples, the path's end once its samples run out, standing at ``c`` past a stop."""
        s, time, last = self._s, self._t, len(self._t) - 1
        if c >= last:
            return s[last] - s[0]
        t0, t1 = time[c], time[c + 1]
        f = (t - t0) / (t1 - t0) if t0 < t1 < math.inf else 0.0
        return s[c] + min(1.0, max(0.0, f)) * (s[c + 1] - s[c]) - s[0]

    def distance_at(self, t):
        """Distance (m) along the path the profile covers in ``t`` seconds (a number or an array)
        from rest at s[0]."""
        if np.ndim(t) == 0:
            return self._distance(self.cursor_at(float(t)), float(t))
        return np.array([self._distance(self.cursor_at(x), x) for x in np.asarray(t, float).tolist()])


def speed_profile(
    s,
    curvature,
    mu,
    contact_model: str,
    robot: RobotParams,
    target_speed: float,
    patch_diameter: float,
    start_speed: float = 0.0,
    previous: SpeedProfile | None = None,
) -> SpeedProfile:
    """The feasible speed profile along samples at arc lengths ``s`` (n,) with ``curvature`` (n,)
    and the floor's friction ``mu`` (n,) under each (see the module doc). ``start_speed``: the
    speed at s[0] (0: from rest).

    ``previous``: the profile of the same samples but for the last one or more (a path before
    it grew, on the same floor and robot), whose work is reused: its caps and forward pass up to
    its last two samples (what the later samples cannot change), and its result wherever the new
    backward pass meets it (the recurrence then gives the same numbers further back). The
    result is the same to the bit as without it (``tests/test_reference.py``)."""
    s = np.asarray(s, float)
    kappa_all = np.abs(np.asarray(curvature, float))
    mu_all = np.broadcast_to(np.asarray(mu, float), s.shape)
    keep = 0 if previous is None else max(0, len(previous.s) - 2)  # samples whose cap and forward value stand
    kappa, mu = kappa_all[keep:], mu_all[keep:]
    g = GRAVITY
    # pointwise: the lateral share, the lean, the target
    lean = np.abs(lean_for_curvature(kappa, contact_model, robot))
    with np.errstate(divide="ignore", invalid="ignore"):
        v_fric = np.sqrt(FRICTION_MARGIN * mu * g / kappa)
        share = LEAN_MARGIN * SIN_BETA_MAX / lean
        v_lean = np.sqrt(V0_SQ * np.clip(share - 1.0, 0.0, None))
    cap = np.minimum(np.minimum(v_fric, v_lean), target_speed)
    cap = np.where(np.isfinite(cap), cap, target_speed)
    # along: the friction ellipse's forward share, and on a patch the torque (27)
    fmax = FRICTION_MARGIN * mu * g  # the friction force per unit mass the profile plans with
    if contact_model == "patch":
        J = an.vertical_inertia(lean, robot.shell_transverse_inertia, robot.shell_axial_inertia, robot.pendulum_inertia)
        tz_per_a = (J - robot.shell_axial_inertia) * np.tan(lean) / robot.radius  # Tz = this * a (27)
        tz_max = FRICTION_MARGIN * an.patch_torque_capacity(mu, robot.total_mass, patch_diameter)
        # (a / fmax)^2 + (tz_per_a a / tz_max)^2 <= 1 - (v^2 kappa / fmax)^2
        inv = np.sqrt(1.0 / fmax**2 + (tz_per_a / tz_max) ** 2)
    else:
        inv = 1.0 / fmax
    a_pend = ACCEL_MARGIN * pendulum_acceleration_limit(robot)
    ds = np.diff(s)
    share, most = kappa / fmax, 1.0 / inv  # v^2 times share: the turn's share of the ellipse; most: a on a straight
    if previous is not None:
        cap = np.concatenate([previous.cap[:keep], cap])
        share, most = np.concatenate([previous._share[:keep], share]), np.concatenate([previous._most[:keep], most])
    two_ds = (2.0 * ds).tolist()
    u = (cap * cap).tolist()
    u[0] = min(u[0], start_speed * start_speed)
    if keep:  # the forward pass up to sample keep - 1 stands; it goes on from there
        u[:keep] = previous._forward[:keep].tolist()
    share_l, most_l = share.tolist(), most.tolist()
    forward = _forward(u, share_l, most_l, two_ds, a_pend, max(keep - 1, 0))
    final = _backward(
        forward.copy(), share_l, most_l, two_ds, a_pend, None if previous is None else previous._final, keep
    )
    v = np.sqrt(final)  # (correctly rounded, as math.sqrt)
    with np.errstate(divide="ignore"):
        dt = np.where(v[:-1] + v[1:] > 0, 2.0 * ds / (v[:-1] + v[1:]), np.inf)
    time = np.concatenate([[0.0], np.cumsum(dt)])
    out = SpeedProfile(s=s, speed=v, cap=cap, time=time)
    # what a longer path's profile reuses (previous=)
    for name, value in (("_forward", forward), ("_final", final), ("_share", share), ("_most", most)):
        object.__setattr__(out, name, np.asarray(value))
    return out


def _forward(u, share, most, two_ds, a_pend, start: int = 0):
    """The forward pass on v^2 (``u``, in place, from sample ``start`` on): accelerate from rest,
    v_{i+1}^2 <= v_i^2 + 2 a_i ds_i with a_i the acceleration the friction left over from the
    turn at (v_i, sample i) and the pendulum allow (a sequential recurrence, on Python floats:
    a_i = min(a_pend, most_i sqrt(1 - (v_i^2 share_i)^2)))."""
    sqrt = math.sqrt
    for i in range(start, len(u) - 1):
        ui = u[i]
        lat = ui * share[i]
        if lat < 1.0:
            a = most[i] * sqrt(1.0 - lat * lat)
            nxt = ui + two_ds[i] * (a if a < a_pend else a_pend)
        else:
            nxt = ui
        if nxt < u[i + 1]:
            u[i + 1] = nxt
    return u


def _backward(u, share, most, two_ds, a_pend, old: np.ndarray | None = None, below: int = 0):
    """The backward pass on v^2 (``u``, the forward pass's, in place): brake into what comes, from
    the end's cap.  With ``old``, a previous profile's result whose forward values below
    ``below`` are these: once a sample under ``below`` comes out as it did there, every earlier
    one would too, and they are copied."""
    sqrt = math.sqrt
    for i in range(len(u) - 1, 0, -1):
        ui = u[i]
        if i < below and ui == old[i]:
            u[:i] = old[:i].tolist()
            break
        lat = ui * share[i]
        if lat < 1.0:
            a = most[i] * sqrt(1.0 - lat * lat)
            prv = ui + two_ds[i - 1] * (a if a < a_pend else a_pend)
        else:
            prv = ui
        if prv < u[i - 1]:
            u[i - 1] = prv
    return u


def path_profile(
    path,
    floor_mu,
    contact_model: str,
    robot: RobotParams,
    target_speed: float,
    patch_diameter: float,
    previous: SpeedProfile | None = None,
) -> SpeedProfile:
    """:func:`speed_profile` over a :class:`gimball_env.paths.Path`, from rest at its start,
    ``floor_mu`` the friction under each of its samples (an array, or one number); ``previous``:
    the profile of the path before it grew (its work reused, the numbers the same)."""
    return speed_profile(
        path.s, path.curvature, floor_mu, contact_model, robot, target_speed, patch_diameter, previous=previous
    )
