"""Robot randomisation: which of the robot's numbers are drawn per episode, from which ranges.

``GimBall-v0``'s ``robot_randomization`` takes a preset name (:data:`PRESETS`) or a dict
of ranges keyed by :data:`PARAMETERS`.  :func:`check` normalises it once, at the edge
(``TaskParams``), to a tuple of ``(name, lo, hi)`` in :data:`PARAMETERS`' order, and
refuses ranges that make an impossible robot; :func:`draw` turns a generator's draws
into the episode's :class:`~gimball_env.params.RobotParams`; the owner of the MuJoCo
model writes that robot into it (:class:`gimball_env.model.RobotFields`).  The single
env, both batched envs and the evaluators share these three functions, so the same
seed draws the same robot everywhere (``tests/test_randomization.py``).

A range is

- for a *relative* parameter, the factor on its nominal value: a number ``r`` means
  ``(1 - r, 1 + r)``, a pair ``(lo, hi)`` the factors themselves (``0 < lo <= hi <=
  MAX_FACTOR``);
- for ``pendulum_offset``, the centre-of-mass offset off the rod, forward and along the
  axle, each drawn in ``(lo, hi) * pendulum_length`` (a number ``r``: ``(-r, r)``);
- for ``joint_friction``, the dry friction of the drive and tilt hinges, each drawn in
  ``(lo, hi)`` times that joint's torque limit (a number ``r``: ``(0, r)``).

Each drawn value is uniform in its range (as MuJoCo Playground's and Isaac Lab's
randomisers draw), one draw per parameter (two for the offset and the friction) from
the episode's generator, in :data:`PARAMETERS`' order.  The ranges of the presets and
their reasons are in docs/environment.md ("Randomised robots").
"""

from __future__ import annotations

import numpy as np

from gimball_env.checks import did_you_mean, real
from gimball_env.params import RobotParams

RELATIVE, OFFSET, FRICTION = "relative", "offset", "friction"
# name -> (kind, what it scales); the order is the draw order
PARAMETERS = {
    "radius": (RELATIVE, "shell radius R"),
    "shell_mass": (RELATIVE, "shell mass (total - pendulum - yoke)"),
    "shell_axial_inertia": (RELATIVE, "shell inertia about the axle, I0"),
    "shell_inertia_ratio": (RELATIVE, "I / I0, I the shell's inertia about the two other axes (its geometry)"),
    "pendulum_mass": (RELATIVE, "pendulum mass m_p"),
    "pendulum_length": (RELATIVE, "axle to pendulum centre of mass, l"),
    "pendulum_inertia": (RELATIVE, "pendulum inertia about its centre of mass, I_p"),
    "pendulum_offset": (OFFSET, "pendulum centre of mass off its rod, x and y, in units of l"),
    "yoke_mass": (RELATIVE, "yoke mass"),
    "drive_stall_torque": (RELATIVE, "drive gain: stall torque at full command"),
    "drive_no_load_speed": (RELATIVE, "drive no-load speed (back-EMF)"),
    "tilt_kp": (RELATIVE, "tilt servo gain"),
    "tilt_kv": (RELATIVE, "tilt servo damping"),
    "joint_friction": (FRICTION, "dry friction of the drive and tilt hinges, in units of each one's torque limit"),
}
MAX_FACTOR = 5.0  # a relative range's largest factor: beyond it the robot is another robot, not a perturbed one

# The presets (docs/environment.md, "Randomised robots", gives each range's reason).
# "mild": what weighing, CAD and a datasheet leave uncertain (of the order of +-10 %);
# "hard": a robot built from another batch of parts, with a different battery and wear
# (of the order of +-30 %; no parameter beyond +-50 % of nominal).
PRESETS = {
    "none": None,
    "mild": {
        "radius": 0.005,
        "shell_mass": 0.05,
        "shell_axial_inertia": 0.1,
        "shell_inertia_ratio": 0.05,
        "pendulum_mass": 0.05,
        "pendulum_length": 0.05,
        "pendulum_inertia": 0.1,
        "pendulum_offset": 0.05,
        "yoke_mass": 0.2,
        "drive_stall_torque": 0.1,
        "drive_no_load_speed": 0.1,
        "tilt_kp": 0.1,
        "tilt_kv": 0.1,
        "joint_friction": 0.01,
    },
    "hard": {
        "radius": 0.02,
        "shell_mass": 0.15,
        "shell_axial_inertia": 0.3,
        "shell_inertia_ratio": 0.15,
        "pendulum_mass": 0.15,
        "pendulum_length": 0.15,
        "pendulum_inertia": 0.3,
        "pendulum_offset": 0.15,
        "yoke_mass": 0.5,
        "drive_stall_torque": 0.3,
        "drive_no_load_speed": 0.25,
        "tilt_kp": 0.3,
        "tilt_kv": 0.5,
        "joint_friction": 0.03,
    },
}


# ``domain_randomization``: the four hardware kwargs at once, as a preset (docs/environment.md,
# "Randomised robots"). "hard" is the robust baseline's training set (agents/baselines.yml,
# fast_v2_floor_ahead_hard); "mild" halves its noise, latency and pushes.
DOMAIN_PRESETS = {
    "none": {},
    "mild": {"robot_randomization": "mild", "observation_noise": 0.5, "action_latency": (0, 1), "pushes": 0.1},
    "hard": {"robot_randomization": "hard", "observation_noise": 1.0, "action_latency": (0, 2), "pushes": 0.2},
}


def _range(name: str, kind: str, value) -> tuple[float, float]:
    at = f"robot_randomization[{name!r}]"
    if isinstance(value, (list, tuple)):
        if len(value) != 2:
            raise ValueError(f"{at} must be a number or a pair (lo, hi), got {value!r}")
        if kind == RELATIVE:
            lo, hi = (real(at, v, lo=0.0, hi=MAX_FACTOR) for v in value)
        elif kind == OFFSET:
            lo, hi = (real(at, v, lo=-1.0, hi=1.0, lo_open=True, hi_open=True) for v in value)
        else:
            lo, hi = (real(at, v, lo=0.0, hi=1.0, lo_open=False, hi_open=True) for v in value)
        if lo > hi:
            raise ValueError(f"{at} (lo, hi) needs lo <= hi, got {value!r}")
        return lo, hi
    if kind == RELATIVE:  # a half-width: factors (1 - r, 1 + r), both positive
        r = real(at, value, lo=0.0, hi=1.0, lo_open=False, hi_open=True)
        return 1.0 - r, 1.0 + r
    r = real(at, value, lo=0.0, hi=1.0, lo_open=False, hi_open=True)
    return (-r, r) if kind == OFFSET else (0.0, r)


def check(value, nominal: RobotParams) -> tuple | None:
    """``robot_randomization`` normalised: None (the nominal robot) or a tuple of
    ``(name, lo, hi)`` in PARAMETERS' order, every range possible for ``nominal``;
    else TypeError/ValueError naming the parameter and what is allowed."""
    if value is None:
        return None
    if isinstance(value, str):
        if value not in PRESETS:
            raise ValueError(
                f"robot_randomization must be one of {tuple(PRESETS)} or a dict of ranges keyed "
                f"by {tuple(PARAMETERS)}, got {value!r}{did_you_mean(value, PRESETS)}"
            )
        value = PRESETS[value]
        if value is None:
            return None
    if not isinstance(value, dict):
        raise TypeError(
            f"robot_randomization must be a preset name {tuple(PRESETS)}, a dict of ranges or None, "
            f"got {type(value).__name__}"
        )
    for key in value:
        if key not in PARAMETERS:
            raise ValueError(
                f"robot_randomization: unknown parameter {key!r}{did_you_mean(key, PARAMETERS)}; "
                f"parameters: {tuple(PARAMETERS)}"
            )
    spec = tuple((name, *_range(name, PARAMETERS[name][0], value[name])) for name in PARAMETERS if name in value)
    if not spec:
        return None
    for corner in _corners(spec):
        try:
            robot(nominal, corner)
        except ValueError as e:
            raise ValueError(f"robot_randomization: these ranges make an impossible robot: {e}") from None
    return spec


def _corners(spec) -> list[dict]:
    """Corners of the ranges, as draws for :func:`robot`: every parameter at its low end (where
    I / I0 is lowest: a body's principal moments obey I0 <= 2 I), at its high end, and the corner
    where l and R bound each other: l high with R low and the largest offset (the pendulum's
    centre of mass inside the shell)."""
    lo = {name: (a, a) for name, a, _ in spec}
    hi = {name: (b, b) for name, _, b in spec}
    worst = {
        **{k: lo[k] for k in ("radius",) if k in lo},
        **{k: hi[k] for k in ("pendulum_length", "joint_friction") if k in hi},
    }
    if "pendulum_offset" in lo:
        big = max(abs(lo["pendulum_offset"][0]), abs(hi["pendulum_offset"][0]))
        worst["pendulum_offset"] = (big, big)
    return [lo, hi, worst]


def draw(nominal: RobotParams, spec, rng: np.random.Generator) -> RobotParams:
    """The episode's robot: one uniform draw per relative parameter, two (x, y; drive,
    tilt) for the offset and the friction, from ``rng`` in ``spec``'s order."""
    values = {}
    for name, lo, hi in spec:
        n = 1 if PARAMETERS[name][0] == RELATIVE else 2
        values[name] = tuple(float(v) for v in rng.uniform(lo, hi, n))
    return robot(nominal, values)


def robot(nominal: RobotParams, values: dict) -> RobotParams:
    """``nominal`` with the drawn ``values`` (name -> tuple of draws) applied; a parameter not
    in ``values`` keeps its nominal number exactly."""
    changes = {}
    f = {name: v[0] for name, v in values.items() if PARAMETERS[name][0] == RELATIVE}
    if "radius" in f:
        changes["radius"] = nominal.radius * f["radius"]
    if {"shell_mass", "pendulum_mass", "yoke_mass"} & f.keys():
        shell = nominal.shell_mass * f.get("shell_mass", 1.0)
        mp = nominal.pendulum_mass * f.get("pendulum_mass", 1.0)
        my = nominal.yoke_mass * f.get("yoke_mass", 1.0)
        changes.update(total_mass=shell + mp + my, pendulum_mass=mp, yoke_mass=my)
    for name in (
        "shell_axial_inertia",
        "shell_inertia_ratio",
        "pendulum_length",
        "pendulum_inertia",
        "drive_stall_torque",
        "drive_no_load_speed",
        "tilt_kp",
        "tilt_kv",
    ):
        if name in f:
            changes[name] = getattr(nominal, name) * f[name]
    if "pendulum_offset" in values:
        ox, oy = values["pendulum_offset"]
        length = changes.get("pendulum_length", nominal.pendulum_length)
        changes.update(pendulum_offset_x=ox * length, pendulum_offset_y=oy * length)
    if "joint_friction" in values:
        fd, ft = values["joint_friction"]
        changes.update(drive_friction=fd * nominal.drive_torque_limit, tilt_friction=ft * nominal.tilt_torque_limit)
    return nominal.replace(**changes) if changes else nominal


def extremes(nominal: RobotParams, spec) -> tuple[RobotParams, RobotParams, RobotParams]:
    """(fastest, weakest, slowest): the robots with the highest top speed the ranges allow, the
    lowest pendulum acceleration limit and the lowest top speed; what the task sizes its paths
    and horizons by, and checks its target speed against."""
    if spec is None:
        return nominal, nominal, nominal
    lo = {name: (a, a) for name, a, _ in spec if PARAMETERS[name][0] == RELATIVE}
    hi = {name: (b, b) for name, _, b in spec if PARAMETERS[name][0] == RELATIVE}
    fast = robot(nominal, {k: hi[k] for k in ("radius", "drive_no_load_speed") if k in hi})
    weak = {k: lo[k] for k in ("pendulum_mass", "pendulum_length") if k in lo}
    weak.update({k: hi[k] for k in ("radius", "shell_mass", "yoke_mass", "shell_axial_inertia") if k in hi})
    slow = robot(nominal, {k: lo[k] for k in ("radius", "drive_no_load_speed") if k in lo})
    return fast, robot(nominal, weak), slow
