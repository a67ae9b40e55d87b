"""A step's outcome: the task's reward, termination and ``info`` (dm_control composer's
``get_reward`` and ``should_terminate_episode``), from what the step observed and where it left
the robot on its path.

:func:`reward_terms` is the one definition of the reward (its docstring: every form and why);
:func:`terminated` of the episode's end; :func:`step_info` of the info fields (``INFO_FIELDS``);
:class:`Scoring` puts them together for :class:`gimball_env.core.Tasks`, with the slip measure of
:mod:`gimball_env.contact` and the lag term of :mod:`gimball_env.lag`. Numbers for one robot or
arrays for a batch alike.
"""

from __future__ import annotations

from typing import NamedTuple

from gimball_env.contact import (
    SLIP_FIELDS,
    SLIP_SPEED_THRESHOLD,
    arctan2,
    clip,
    contact_slip,
    exp,
    friction_usage,
    hypot,
    maximum,
    minimum,
    where,
)
from gimball_env.lag import Lag
from gimball_env.task import TaskParams

REWARD_TERMS = ("cross_track", "heading", "progress", "slip", "spin", "ctrl", "lag", "termination")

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


class Where(NamedTuple):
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


class Contact(NamedTuple):
    """The floor under a step: ``mu_c``, ``torsion_c``, ``zone_c`` of its last substeps (the slip
    measures'), the episode's base friction ``mu``, the contact ``models`` and the ball's ``radius``."""

    mu_c: object
    torsion_c: object
    zone_c: object
    mu: object
    models: object
    radius: object


def step_info(k, obs, terms, measured, where, path_speed, contact, bad) -> dict:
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


class Scoring:
    """The outcome of a step for robots on ``task`` (:meth:`outcome`): its reward terms, termination
    and info, and the lag term's potential after it (``lag``, the :class:`~gimball_env.lag.Lag`
    that owns the potentials). ``sensor``: the contact sensor's address in ``sensordata``."""

    def __init__(self, task: TaskParams, lag: Lag, sensor: int):
        self.task, self.dt, self.lag, self.sensor = task, task.dt, lag, sensor

    def outcome(self, k, obs, where, contact, drive, tilt, sensors, bad, rows, phi_before):
        """(reward, terminated, info, lag potential) of a step from its kinematics ``k``, observation terms
        ``obs``, its place on the path ``where`` (:class:`Where`) and the floor under it ``contact``
        (:class:`Contact`): the task's reward, termination and info, one robot's numbers or a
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
        return reward, term, step_info(k, obs, terms, measured, where, path_speed, contact, bad), phi
