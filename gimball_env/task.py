"""The task's parameters: every ``GimBall-v0`` constructor argument, validated once.

:class:`TaskParams` is the one place where an env argument is checked. The
env builds one before it touches MuJoCo and then trusts its fields; the CLIs
build one from ``--env-kwargs`` before they create a run folder or start a
pool (:func:`check_env_kwargs`). A wrong kind of value raises ``TypeError``,
a value out of range ``ValueError``; both name the parameter and what it takes
(:mod:`gimball_env.checks`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from gimball_env import model as mdl
from gimball_env import randomization
from gimball_env.checks import choice, flag, integer, optional, real
from gimball_env.checks import did_you_mean
from gimball_env.params import CONTACT_MODELS, MAX_FRICTION, ContactParams, RobotParams, SimParams
from gimball_env.paths import PATHS

RENDER_MODES = ("human", "rgb_array", "depth_array")
CAMERAS = (mdl.CAMERA,)  # the model's cameras, by id
MAX_RENDER_SIZE = 4096  # pixels a side: MuJoCo's offscreen buffer is allocated at this size
MAX_DT = 1.0  # s per env step (frame_skip * timestep)
MAX_FRAME_SKIP = 100_000
# The path is sampled every 1 cm, about 28 MB per km (paths.SAMPLE_SPACING). A
# path grows as the robot nears its end (GimBallEnv._extend_path) up to this cap,
# where it ends; max_episode_seconds asking for more is refused.
MAX_PATH_LENGTH = 1000.0  # m
DEFAULT_EPISODE_STEPS = 600  # the registered TimeLimit (gimball_env.MAX_EPISODE_STEPS)
CAMERA_CONFIG_KEYS = ("type", "fixedcamid", "trackbodyid", "lookat", "distance", "azimuth", "elevation", "orthographic")
# what the progress reward pays speed against: the fixed target speed (v0), or the feasible
# speed profile under the robot (gimball_env.reference; the v1 tasks)
# speed profile under the robot (gimball_env.reference; the v1 tasks), or the speed of the profile's
# reference point at the episode's time (the schedule it sets; the v2 tasks: under the robot, a
# robot that never leaves the start matches the from-rest profile there, speed 0, and is paid in full)
REWARD_SPEEDS = ("target", "reference", "schedule")
# how the reward's terms combine (gimball_env.scoring.reward_terms): "additive" (v0-v2: tracking,
# heading and progress each an income, summed) or "progress" (v3: the only income is distance
# gained along the path at the speed asked for, tracking and heading factors on it)
REWARD_FORMS = ("additive", "progress")
# how the lag term charges the shortfall b behind REFERENCE_SHARE of the reference distance, d_due
# (gimball_env.lag.lag_charge, lag_potential): per step, "capped", min(b, 2 m) (v3 as first
# registered), "share", 2 m x b / d_due, or "blend", half of each; "final", each step the rise of a
# potential whose value at the horizon is the cost of the final shortfall share, so that an
# episode's lag is what the success rule's distance share counts; "share+final" (the v3 tasks),
# both. Capped, every robot more than 2 m behind paid what one standing still paid, and PPO from
# scratch stood still; as a share alone, creeping at 0.8 x the profile, which fails the rule,
# out-earned driving the target speed everywhere, which mostly passes it; the final shortfall
# alone left PPO's blind MLP standing still in a pilot, where the share alone moved it
# (benchmarks/lag_forms.py)
LAG_FORMS = ("capped", "share", "blend", "final", "share+final")
# The share of the reference distance a robot must keep up with: protocol v2's success rule
# (agents.protocol.SUCCESS_REFERENCE is this number) and the v3 reward's lag term, which costs
# the distance by which the robot is behind this share of the reference.
REFERENCE_SHARE = 0.9
WEIGHT_LIMIT = 1e6  # reward weights: above this a per-step reward can overflow a float32 buffer's range of use


MAX_NOISE_SCALE = 10.0  # observation_noise: at most 10x the sensor model (gimball_env.observables.OBS_NOISE)
MAX_LATENCY = 20  # env steps (1 s at the default dt): an action older than that drives nothing real


def _latency(value):
    """``action_latency``: k env steps (a whole number), or a pair (lo, hi) drawn per episode."""
    if isinstance(value, (list, tuple)):
        if len(value) != 2:
            raise ValueError(f"action_latency must be k or a pair (lo, hi) of env steps, got {value!r}")
        lo, hi = (integer("action_latency", v, lo=0, hi=MAX_LATENCY) for v in value)
        if lo > hi:
            raise ValueError(f"action_latency (lo, hi) needs lo <= hi, got {value!r}")
        return (lo, hi) if lo < hi else lo
    return integer("action_latency", value, lo=0, hi=MAX_LATENCY)


PUSH_IMPULSE = (0.5, 2.0)  # N s: a push's horizontal impulse, uniform in this range by default
MAX_LAG = 1.0  # s: actuator_lag's time constant at most (a motor slower than that is another robot)


def _lag(value):
    """``actuator_lag``: a time constant tau in s (0: none), or a pair (lo, hi) drawn per episode."""
    if isinstance(value, (tuple, list)):
        if len(value) != 2:
            raise ValueError(f"actuator_lag must be tau or a pair (lo, hi) of seconds, got {value!r}")
        lo, hi = (real("actuator_lag", v, lo=0.0, hi=MAX_LAG, lo_open=False) for v in value)
        if lo > hi:
            raise ValueError(f"actuator_lag (lo, hi) needs lo <= hi, got {value!r}")
        return (lo, hi)
    return real("actuator_lag", value, lo=0.0, hi=MAX_LAG, lo_open=False)


MAX_PUSH_RATE = 10.0  # pushes per second
MAX_PUSH_IMPULSE = 20.0  # N s (4 m/s of the 5.1 kg robot's centre of mass)


def _pushes(value):
    """``pushes``: None, a rate (pushes per second, impulses uniform in PUSH_IMPULSE), or a dict
    ``{"rate": r, "impulse": (lo, hi)}``; normalised to (rate, lo, hi)."""
    if value is None:
        return None
    if isinstance(value, dict):
        unknown = sorted(set(value) - {"rate", "impulse"})
        if unknown or "rate" not in value:
            raise ValueError(f"pushes as a dict takes 'rate' and optionally 'impulse', got {sorted(value)}")
        rate, impulse = value["rate"], value.get("impulse", PUSH_IMPULSE)
    else:
        rate, impulse = value, PUSH_IMPULSE
    rate = real("pushes rate", rate, lo=0.0, hi=MAX_PUSH_RATE, lo_open=False)
    if not isinstance(impulse, (list, tuple)) or len(impulse) != 2:
        raise ValueError(f"pushes impulse must be a pair (lo, hi) in N s, got {impulse!r}")
    lo, hi = (real("pushes impulse", v, lo=0.0, hi=MAX_PUSH_IMPULSE, lo_open=False) for v in impulse)
    if lo > hi:
        raise ValueError(f"pushes impulse (lo, hi) needs lo <= hi, got {impulse!r}")
    return (rate, lo, hi)


def path_length_for(seconds: float, robot: RobotParams) -> float:
    """Length (m) of the path an episode of ``seconds`` needs: the robot at top
    speed for the whole episode, with 20 % and 5 m to spare."""
    return robot.top_speed * seconds * 1.2 + 5.0


@dataclass(frozen=True)
class TaskParams:
    """Every argument of ``GimBallEnv`` (see its docstring for the meaning of each).

    Normalised on construction: ``contact_model`` becomes a tuple of names,
    ``friction`` a float or a ``(low, high)`` tuple of floats, ``robot`` a
    :class:`RobotParams`.
    """

    contact_model: Any = "point"
    friction: Any = 0.2
    patch_diameter: float = 0.01
    path: str = "random"
    path_radius: float = 2.0
    max_curvature: float = 0.5
    target_speed: float = 0.5
    cross_track_weight: float = 1.0
    heading_weight: float = 0.5
    progress_weight: float = 1.0
    slip_weight: float = 10.0
    spin_weight: float = 0.05
    ctrl_cost_weight: float = 0.02
    tracking_scale: float = 0.1
    max_path_error: float = 1.0
    max_lean: float = 0.9
    max_swing: float = 2.2
    reset_noise_scale: float = 0.01
    frame_skip: int = 25
    timestep: float = SimParams.timestep
    integrator: str = SimParams.integrator
    robot: Any = None
    render_mode: str | None = None
    width: int = 480
    height: int = 480
    camera_name: str | None = None
    camera_id: int | None = None
    default_camera_config: dict | None = field(default=None, hash=False)
    max_episode_seconds: float | None = None
    observe_friction: bool = False
    friction_zones: Any = None
    zone_update_substeps: int = 1
    reward_speed: str = "target"
    reward_form: str = "additive"
    lag_weight: float = 0.0
    lag_form: str = "capped"
    slipping_weight: float = 0.0
    termination_weight: float = 0.0
    observe_floor_ahead: bool = False
    action_latency: Any = 0
    observation_noise: float = 0.0
    pushes: Any = None
    robot_randomization: Any = None
    domain_randomization: Any = None
    actuator_lag: Any = 0.0

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731  (frozen dataclass)
        # in this order: a later group's checks may read an earlier group's validated values
        self._check_robot_and_floor(set_)
        self._check_path_and_weights(set_)
        self._check_simulation_and_rendering(set_)
        self._check_observation_and_disturbances(set_)
        self._check_reward_forms_and_zones(set_)

    def _check_robot_and_floor(self, set_) -> None:
        """Validate the robot, its randomisation, the floor's friction and contact."""
        set_("robot", _robot(self.robot))
        set_("domain_randomization", self._domain_preset(set_))
        set_("robot_randomization", randomization.check(self.robot_randomization, self.robot))
        set_("friction", _friction(self.friction))
        set_("contact_model", _contact_models(self.contact_model))
        set_("patch_diameter", real("patch_diameter", self.patch_diameter, lo=0.0, hi=self.robot.radius))
        lo = self.friction[0] if isinstance(self.friction, tuple) else self.friction
        for cm in self.contact_model:  # the torsion floor binds at the lowest friction
            ContactParams(cm, lo, self.patch_diameter)

    def _check_path_and_weights(self, set_) -> None:
        """Validate the path, the target speed, the reward's weights and the episode's limits."""
        set_("path", choice("path", self.path, PATHS))
        set_("path_radius", real("path_radius", self.path_radius, lo=0.1, hi=1e4, lo_open=False))
        set_("max_curvature", real("max_curvature", self.max_curvature, lo=0.0, hi=10.0))
        top = self.robot.top_speed
        try:
            set_("target_speed", real("target_speed", self.target_speed, lo=0.0, hi=top))
        except ValueError:
            raise ValueError(
                f"target_speed must be in (0, {top:.3g}] m/s (R * drive_no_load_speed), got {self.target_speed!r}"
            ) from None
        for name in (
            "cross_track_weight",
            "heading_weight",
            "progress_weight",
            "slip_weight",
            "spin_weight",
            "ctrl_cost_weight",
            "lag_weight",
            "slipping_weight",
            "termination_weight",
        ):
            set_(name, real(name, getattr(self, name), lo=0.0, hi=WEIGHT_LIMIT, lo_open=False))
        set_("tracking_scale", real("tracking_scale", self.tracking_scale, lo=1e-3, hi=100.0, lo_open=False))
        set_("max_path_error", real("max_path_error", self.max_path_error, lo=0.0, hi=1e3))
        set_("max_lean", real("max_lean", self.max_lean, lo=0.0, hi=math.pi / 2))
        set_("max_swing", real("max_swing", self.max_swing, lo=0.0, hi=math.pi))
        set_("reset_noise_scale", real("reset_noise_scale", self.reset_noise_scale, lo=0.0, hi=1.0, lo_open=False))

    def _check_simulation_and_rendering(self, set_) -> None:
        """Validate the step, the integrator, rendering and the episode's length."""
        set_("frame_skip", integer("frame_skip", self.frame_skip, lo=1, hi=MAX_FRAME_SKIP))
        SimParams(timestep=self.timestep, integrator=self.integrator)  # validates both
        set_("timestep", float(self.timestep))
        if self.dt > MAX_DT:
            raise ValueError(
                f"frame_skip * timestep (the env's dt) must be <= {MAX_DT} s, got "
                f"{self.frame_skip} * {self.timestep} = {self.dt:g} s"
            )
        if self.render_mode is not None:
            choice("render_mode", self.render_mode, RENDER_MODES)
        set_("width", integer("width", self.width, lo=1, hi=MAX_RENDER_SIZE))
        set_("height", integer("height", self.height, lo=1, hi=MAX_RENDER_SIZE))
        if self.camera_name is not None and self.camera_id is not None:
            raise ValueError("camera_name and camera_id cannot both be given: name one camera")
        if self.camera_name is not None:
            choice("camera_name", self.camera_name, CAMERAS)
        set_("camera_id", optional(integer, "camera_id", self.camera_id, lo=-1, hi=len(CAMERAS) - 1))
        set_("default_camera_config", _camera_config(self.default_camera_config))
        set_("max_episode_seconds", optional(real, "max_episode_seconds", self.max_episode_seconds, lo=0.0))
        if self.max_episode_seconds is not None:
            self.check_path_length(self.max_episode_seconds, "max_episode_seconds")

    def _check_observation_and_disturbances(self, set_) -> None:
        """Validate what the policy observes, latency, noise, pushes and actuator lag."""
        set_("observe_friction", flag("observe_friction", self.observe_friction))
        set_("observe_floor_ahead", flag("observe_floor_ahead", self.observe_floor_ahead))
        set_("action_latency", _latency(self.action_latency))
        set_(
            "observation_noise",
            real("observation_noise", self.observation_noise, lo=0.0, hi=MAX_NOISE_SCALE, lo_open=False),
        )
        set_("pushes", _pushes(self.pushes))
        set_("actuator_lag", _lag(self.actuator_lag))
        slowest = randomization.extremes(self.robot, self.robot_randomization)[2]
        if self.target_speed > slowest.top_speed:
            raise ValueError(
                f"target_speed {self.target_speed:g} m/s is above the top speed of the slowest robot "
                f"robot_randomization draws ({slowest.top_speed:.3g} m/s, R * drive_no_load_speed): "
                f"narrow its radius or drive_no_load_speed range, or lower target_speed"
            )

    def _check_reward_forms_and_zones(self, set_) -> None:
        """Validate the reward's forms and the friction zones."""
        set_("reward_speed", choice("reward_speed", self.reward_speed, REWARD_SPEEDS))
        set_("reward_form", choice("reward_form", self.reward_form, REWARD_FORMS))
        set_("lag_form", choice("lag_form", self.lag_form, LAG_FORMS))
        set_("friction_zones", _friction_zones(self.friction_zones))
        set_(
            "zone_update_substeps", integer("zone_update_substeps", self.zone_update_substeps, lo=1, hi=self.frame_skip)
        )
        if isinstance(self.friction_zones, tuple):
            for cm in self.contact_model:  # the torsion floor binds at the lowest zone friction too
                ContactParams(cm, min(z[3] for z in self.friction_zones), self.patch_diameter)

    def _domain_preset(self, set_) -> str:
        """``domain_randomization`` (None: "none"): a preset of randomization.DOMAIN_PRESETS sets
        robot_randomization, observation_noise, action_latency and pushes at once. One of them
        given as well is refused unless it is its default or the preset's own value: the preset
        never overrides a choice silently (one given at its default value is the preset's)."""
        name = "none" if self.domain_randomization is None else self.domain_randomization
        if isinstance(name, str) and name not in randomization.DOMAIN_PRESETS:
            raise ValueError(
                f"domain_randomization must be one of {tuple(randomization.DOMAIN_PRESETS)}, got "
                f"{name!r}{did_you_mean(name, randomization.DOMAIN_PRESETS)}"
            )
        name = choice("domain_randomization", name, randomization.DOMAIN_PRESETS)
        preset = randomization.DOMAIN_PRESETS[name]
        norm = {
            "robot_randomization": lambda v: randomization.check(v, self.robot),
            "observation_noise": lambda v: real("observation_noise", v, lo=0.0, hi=MAX_NOISE_SCALE, lo_open=False),
            "action_latency": _latency,
            "pushes": _pushes,
        }
        defaults = {f.name: f.default for f in dataclasses.fields(self)}
        for key, value in preset.items():
            given = norm[key](getattr(self, key))
            if given not in (norm[key](defaults[key]), norm[key](value)):
                raise ValueError(
                    f"domain_randomization={name!r} sets {', '.join(preset)}; give either it or them, "
                    f"not both (got {key}={getattr(self, key)!r})"
                )
            set_(key, value)
        return name

    # -- derived -------------------------------------------------------------
    @property
    def latency_range(self) -> tuple[int, int]:
        """(fewest, most) env steps an action waits before it reaches the motors."""
        k = self.action_latency
        return k if isinstance(k, tuple) else (k, k)

    @property
    def lag_range(self) -> tuple[float, float]:
        """(shortest, longest) time constant (s) of the actuators' first-order lag; (0, 0): none."""
        tau = self.actuator_lag
        return tau if isinstance(tau, tuple) else (tau, tau)

    @property
    def dt(self) -> float:
        return self.frame_skip * self.timestep

    @property
    def horizon_steps(self) -> int:
        """The episode's length in env steps as the task knows it: ``max_episode_seconds``, else
        the registered TimeLimit's DEFAULT_EPISODE_STEPS (what the termination term charges up to)."""
        if self.max_episode_seconds is None:
            return DEFAULT_EPISODE_STEPS
        return episode_steps_for(self.max_episode_seconds, self.dt)

    @property
    def friction_range(self) -> tuple[float, float] | None:
        return self.friction if isinstance(self.friction, tuple) else None

    @property
    def weights(self) -> dict[str, float]:
        """Reward-term weights, keyed by term name (env.REWARD_TERMS), and "slipping" (the slip
        term's cost per step spent slipping)."""
        return {
            "cross_track": self.cross_track_weight,
            "heading": self.heading_weight,
            "progress": self.progress_weight,
            "slip": self.slip_weight,
            "spin": self.spin_weight,
            "ctrl": self.ctrl_cost_weight,
            "lag": self.lag_weight,
            "termination": self.termination_weight,
            "slipping": self.slipping_weight,
        }

    @property
    def fastest_robot(self) -> RobotParams:
        """The robot the episode's path is sized for: the nominal one, or the fastest that
        ``robot_randomization`` draws."""
        return randomization.extremes(self.robot, self.robot_randomization)[0]

    def check_path_length(self, seconds: float, name: str) -> float:
        length = path_length_for(seconds, self.fastest_robot)
        if length > MAX_PATH_LENGTH:
            most = (MAX_PATH_LENGTH - 5.0) / (1.2 * self.fastest_robot.top_speed)
            raise ValueError(
                f"{name}: an episode of {seconds:g} s needs a {length:.0f} m path at the robot's top speed, above "
                f"the {MAX_PATH_LENGTH:g} m cap (about {MAX_PATH_LENGTH * 0.028:.0f} MB); episodes may last at "
                f"most {most:.0f} s"
            )
        return length


FIELDS = tuple(f.name for f in dataclasses.fields(TaskParams))
# keyword arguments gym.make takes besides the env's own
MAKE_KWARGS = ("max_episode_steps", "disable_env_checker", "autoreset", "apply_api_compatibility")


def _robot(robot) -> RobotParams:
    if robot is None:
        return RobotParams()
    if isinstance(robot, RobotParams):
        return robot
    if not isinstance(robot, dict):
        raise TypeError(f"robot must be a RobotParams, a dict of its fields or None, got {type(robot).__name__}")
    names = [f.name for f in dataclasses.fields(RobotParams)]
    for key in robot:
        if key not in names:
            raise TypeError(f"robot: unknown field {key!r}{did_you_mean(key, names)}; fields: {names}")
    try:
        return RobotParams(**robot)
    except (TypeError, ValueError) as e:
        raise type(e)(f"robot: {e}") from None


def _friction(friction):
    if isinstance(friction, (tuple, list)):
        if len(friction) != 2:
            raise ValueError(f"friction range must be (low, high), got {friction!r}")
        lo = real("friction", friction[0], lo=0.0, hi=MAX_FRICTION)
        hi = real("friction", friction[1], lo=0.0, hi=MAX_FRICTION)
        if lo > hi:
            raise ValueError(f"friction range must have low <= high, got {friction!r}")
        return (lo, hi)
    return real("friction", friction, lo=0.0, hi=MAX_FRICTION)


# "random" friction zones: per episode, this many discs of low friction centred near the path
RANDOM_ZONES = {
    "count": (1, 3),  # zones per episode, uniform
    "arc_length": (3.0, 25.0),  # m along the path of each centre, uniform
    "radius": (0.3, 1.0),  # m, uniform
    "offset": 0.5,  # centre off the path by up to this share of the radius, either side
    "friction": (0.02, 0.08),  # log-uniform: below the 0.06-0.08 g a fast turn needs
}
MAX_ZONES = 64


def _friction_zones(zones):
    """None, "random", or a sequence of discs (x, y, radius, mu): a tuple of float 4-tuples."""
    if zones is None or (isinstance(zones, str) and choice("friction_zones", zones, ("random",))):
        return zones
    if not isinstance(zones, (tuple, list)) or not zones:
        raise TypeError(
            f"friction_zones must be None, 'random' or a non-empty list of (x, y, radius, mu) discs, got {zones!r}"
        )
    if len(zones) > MAX_ZONES:
        raise ValueError(f"friction_zones: at most {MAX_ZONES} zones, got {len(zones)}")
    out = []
    for k, z in enumerate(zones):
        name = f"friction_zones[{k}]"
        if not isinstance(z, (tuple, list)) or len(z) != 4:
            raise TypeError(f"{name} must be (x, y, radius, mu), got {z!r}")
        out.append(
            (
                real(f"{name} x", z[0], lo=-1e4, hi=1e4, lo_open=False),
                real(f"{name} y", z[1], lo=-1e4, hi=1e4, lo_open=False),
                real(f"{name} radius", z[2], lo=0.0, hi=1e3),
                real(f"{name} mu", z[3], lo=0.0, hi=MAX_FRICTION),
            )
        )
    return tuple(out)


def _contact_models(contact_model) -> tuple[str, ...]:
    if isinstance(contact_model, str):
        return (choice("contact_model", contact_model, CONTACT_MODELS),)
    if not isinstance(contact_model, (tuple, list)) or not contact_model:
        raise TypeError(
            f"contact_model must be 'point', 'patch' or a non-empty sequence of them, got {contact_model!r}"
        )
    return tuple(choice("contact_model", cm, CONTACT_MODELS) for cm in contact_model)


def _camera_config(cfg):
    if cfg is None:
        return None
    if not isinstance(cfg, dict):
        raise TypeError(f"default_camera_config must be a dict or None, got {type(cfg).__name__}")
    out = {}
    for key, value in cfg.items():
        if key not in CAMERA_CONFIG_KEYS:
            raise ValueError(f"default_camera_config: unknown key {key!r}; keys: {CAMERA_CONFIG_KEYS}")
        name = f"default_camera_config[{key!r}]"
        if key == "lookat":
            if not isinstance(value, (tuple, list)) or len(value) != 3:
                raise TypeError(f"{name} must be 3 numbers, got {value!r}")
            out[key] = [real(name, v) for v in value]
        elif key in ("type", "fixedcamid", "trackbodyid"):
            out[key] = integer(name, value, lo=-1)
        elif key == "orthographic":
            out[key] = integer(name, int(flag(name, value)) if isinstance(value, bool) else value, lo=0, hi=1)
        else:
            out[key] = real(name, value, lo=0.0 if key == "distance" else None)
    return out


def check_env_kwargs(kwargs: dict) -> TaskParams:
    """Validate ``--env-kwargs`` (and ``gym.make`` extras) as the env would, without building it.

    Unknown names raise ``TypeError`` with the closest known one."""
    for key, value in kwargs.items():
        if key in MAKE_KWARGS:
            if key == "max_episode_steps":
                optional(integer, key, value, lo=1)
            continue
        if key not in FIELDS:
            raise TypeError(f"unknown env kwarg {key!r}{did_you_mean(key, FIELDS + MAKE_KWARGS)}")
    task = TaskParams(**{k: v for k, v in kwargs.items() if k in FIELDS})
    steps = kwargs.get("max_episode_steps") or DEFAULT_EPISODE_STEPS  # gym.make's None: the registered limit
    need = episode_steps_for(task.max_episode_seconds, task.dt) if task.max_episode_seconds is not None else 0
    if steps < need:
        raise ValueError(
            f"max_episode_seconds={task.max_episode_seconds} needs {need} steps of {task.dt:g} s, but the "
            f"TimeLimit ends episodes after max_episode_steps={steps}: pass max_episode_steps={need} "
            "(or more) too"
        )
    return task


def episode_steps_for(seconds: float, dt: float) -> int:
    """Steps of ``dt`` until the episode reaches ``seconds``: the first step at or past it."""
    return max(1, math.ceil(seconds / dt - 1e-9))
