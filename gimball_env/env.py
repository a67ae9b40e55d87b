"""GimBall-v0: path tracking with a pendulum-driven spherical robot."""

from __future__ import annotations

import dataclasses
import inspect
import math
import numbers
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces, utils
from gymnasium.envs.mujoco import MujocoEnv

from gimball_env import model as mdl
from gimball_env.checks import describe, did_you_mean
from gimball_env.simulators import DataSim
from gimball_env.core import SENTINEL, Tasks, unstable_one
from gimball_env.observables import OBS_NAMES, observation_names
from gimball_env.scoring import REWARD_TERMS, cross_track_reward, progress_reward
from gimball_env.tracking import PREVIEW_DISTANCES
from gimball_env.params import ContactParams, RobotParams, SimParams
from gimball_env.paths import SAMPLE_SPACING, Path
from gimball_env.reference import SpeedProfile
from gimball_env.task import FIELDS, TaskParams, episode_steps_for

# GimBallEnv's signature: TaskParams' fields (keyword or positional) with their defaults
_SIGNATURE = inspect.Signature(
    [inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD)]
    + [
        inspect.Parameter(f.name, inspect.Parameter.POSITIONAL_OR_KEYWORD, default=f.default, annotation=f.type)
        for f in dataclasses.fields(TaskParams)
    ]
)


# The task's definitions live in gimball_env.core, over a batch axis; re-exported here.
__all__ = ["GimBallEnv", "OBS_NAMES", "PREVIEW_DISTANCES", "REWARD_TERMS", "cross_track_reward", "progress_reward"]

_FLOAT_DTYPES = (np.dtype(np.float32), np.dtype(np.float64))
_ROW = [0]  # the single env is robot 0 of its Tasks


def _check_action(action) -> tuple[float, float]:
    """Two real numbers from a list, tuple or real-valued array of shape (2,); else TypeError/ValueError."""
    if isinstance(action, np.ma.MaskedArray):
        raise TypeError("action must be a plain array of 2 real numbers, got a masked array")
    if isinstance(action, (str, bytes)):
        raise TypeError(f"action must be 2 real numbers, got {type(action).__name__}")
    if isinstance(action, (list, tuple)) and any(isinstance(v, (bool, np.bool_)) for v in action):
        raise TypeError(
            f"action must be 2 real numbers, not booleans, got {describe(action)}"
        )  # numpy would take True as 1.0
    try:
        a = np.asarray(action)
    except (OverflowError, ValueError) as e:
        raise ValueError(f"action must be 2 finite real numbers, got {describe(action)} ({e})") from None
    if a.dtype == object:  # e.g. Python ints beyond float range, or mixed objects
        if not all(isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_)) for v in a.ravel()):
            raise TypeError(f"action must be 2 real numbers, got {describe(action)}")
        try:
            a = np.array([float(v) for v in a.ravel()]).reshape(a.shape)
        except OverflowError:
            raise ValueError(f"action must be finite, got {describe(action)}") from None
    if a.dtype.kind not in "iuf":
        raise TypeError(f"action must be 2 real numbers, got dtype {a.dtype} ({describe(action)})")
    if a.shape != (2,):
        raise ValueError(f"action must have shape (2,), got {a.shape}")
    a0, a1 = float(a[0]), float(a[1])
    return a0, a1


ZONE_HALF_HEIGHT = 0.0005  # m: a friction zone is drawn as a disc 1 mm thick on the floor


def draw_path(viewer, path: Path, hint: int, zones=None) -> None:
    """Mark ``path`` in a Gymnasium MuJoCo viewer: a dot every 10 cm, green 4 m ahead of
    sample ``hint`` (the closest point), grey 2 m behind it; and the friction ``zones``
    ((k, 4): x, y, radius, mu; radius 0 for none) as blue discs on the floor."""
    for x, y, r, _ in () if zones is None else zones.tolist():
        if r > 0:
            # mjv_initGeom reads a cylinder's size as (radius, half-height, unused)
            viewer.add_marker(
                pos=np.array([x, y, ZONE_HALF_HEIGHT]),
                size=np.array([r, ZONE_HALF_HEIGHT, 0.0]),
                rgba=np.array([0.25, 0.55, 0.95, 0.45]),
                type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                label="",
            )
    last = len(path.xs) - 1
    dots = [(j, (0.1, 0.6, 0.2, 0.9)) for j in range(hint, min(hint + 400, last), 10)]
    dots += [(j, (0.45, 0.45, 0.45, 0.8)) for j in range(max(hint - 200, 0), hint, 10)]
    for j, rgba in dots:
        viewer.add_marker(
            pos=np.array([path.xs[j], path.ys[j], 0.002]),
            size=np.full(3, 0.012),
            rgba=np.array(rgba),
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            label="",
        )


class GimBallEnv(MujocoEnv, utils.EzPickle):
    r"""
    ## Description
    GimBall (Aalto University) is a spherical robot: a shell of radius R rolls on
    the floor, driven by an internal two-axis pendulum. The *drive* motor swings
    the pendulum forward about the axle, which rolls the ball; the *tilt* servo
    swings it sideways, which leans the rolling axis and makes the ball turn.
    The task is to follow a reference path on the floor at a target speed
    without slipping. The floor contact is either an ideal point contact (the
    ball turns on a wider circle than its lean suggests and spins about the
    vertical: the paper's *dynamic* model) or a finite contact patch (it rolls
    like a cone, on radius R / tan(lean): the *kinematic* model), each with the
    friction coefficient `friction`.

    The robot's numbers (`gimball_env.params.RobotParams`) default to the
    paper's GimBall: R = 0.226 m, 5.1 kg, I0 = 0.0633 kg m^2, I = 1.18 I0,
    pendulum 1.795 kg at 0.065 m.

    ## Action Space
    `Box(-1, 1, (2,), float32)`. Out-of-range actions are clipped to [-1, 1];
    a NaN or infinite action raises `ValueError` and the simulation is not
    touched.

    | Num | Action | Min | Max | Actuator | Unit |
    |-----|--------|-----|-----|----------|------|
    | 0 | drive command u: the motor applies the torque k (u - q_drive'/omega0), capped at the torque limit; u sets the rolling speed u * R * omega0 | -1 | 1 | `drive` (hinge `drive`) | normalised command (-) |
    | 1 | tilt command u: servo set-point u * tilt_range for the pendulum's sideways angle; positive leans left and turns left | -1 | 1 | `tilt` (hinge `tilt`) | normalised command (-) |

    ## Observation Space
    `Box(-inf, inf, (26,), float64)` (+1 with `observe_friction=True`, +4 with
    `observe_floor_ahead=True`),
    egocentric: positions and headings are in the robot's heading frame (x
    forward, y left, the frame precessing with the ball, not rolling with it).

    | Num | Observation | Unit |
    |-----|-------------|------|
    | 0 | cross-track error: signed distance of the ball's contact from the closest path point, + = robot left of path | m |
    | 1-2 | sin, cos of heading error (path heading - robot heading) | - |
    | 3 | forward speed of the ball centre | m/s |
    | 4 | lateral speed of the ball centre | m/s |
    | 5 | target speed | m/s |
    | 6 | lean of the axle, + = leaning left | rad |
    | 7 | lean rate | rad/s |
    | 8 | pendulum swing: the pendulum's angle from the vertical in the rolling plane, + = forward | rad |
    | 9 | pendulum swing rate: the pendulum's rotation rate about the axle, + = swinging forward (the swing angle's rate when the axle is level) | rad/s |
    | 10 | tilt angle: pendulum's sideways angle, + = left | rad |
    | 11 | tilt rate | rad/s |
    | 12 | rolling rate: shell angular velocity about its axle | rad/s |
    | 13 | shell spin: shell angular velocity about the ground vertical | rad/s |
    | 14 | yaw rate of the heading | rad/s |
    | 15 | path curvature at the closest point, + = left | 1/m |
    | 16-23 | path preview: (x, y) of the path 0.5, 1, 1.5, 2 m ahead of the closest point, robot frame | m |
    | 24-25 | previous action (drive, tilt) | - |
    | 26 | only with `observe_friction=True`: the floor's friction coefficient mu this episode | - |
    | next 4 | only with `observe_floor_ahead=True`: the floor's mu at the four preview points (0.5, 1, 1.5, 2 m ahead on the path), zones included, as a floor camera would see it | - |

    The names are `env.obs_names` (`gimball_env.env.OBS_NAMES` without the optional ones,
    `gimball_env.observables.FLOOR_AHEAD_NAMES` for the floor ahead).

    ## Rewards
    reward = cross_track + heading + progress + slip + spin + ctrl + lag + termination,
    each term also in `info["reward_<term>"]`. `reward_form` sets how they combine:
    `"additive"` (the default, v0-v2), the table below; `"progress"` (the v3 tasks), the
    table after it. `lag` and `termination` are 0 at their default weights.

    | Term | Value | Weight kwarg |
    |------|-------|--------------|
    | `cross_track` | w exp(-(e / tracking_scale)^2), e the cross-track error | `cross_track_weight` |
    | `heading` | w cos(heading error) | `heading_weight` |
    | `progress` | w clip(1 - abs(v_s - v_r) / v_t, -1, 1), v_s the speed along the path, v_t the target, v_r the speed asked for: v_t itself (`reward_speed="target"`, v0), the feasible speed profile under the robot (`reward_speed="reference"`, the v1 tasks), or the speed of the profile's reference point at the episode's time (`reward_speed="schedule"`, the v2 tasks): going faster than v_r pays less, never more | `progress_weight` |
    | `slip` | -w * slip speed of the shell's contact point (m/s) | `slip_weight` |
    | `spin` | -w * abs(shell spin about the vertical) (rad/s) | `spin_weight` |
    | `ctrl` | -w * sum(action^2) | `ctrl_cost_weight` |

    With `reward_form="progress"` (v3) the one income is progress, u = (min(v_s, v_r) -
    2 max(v_s - v_r, 0)) / v_t, the distance gained along the path paid up to the speed
    asked for (v_r: the profile at the robot's own sample with `reward_speed="reference"`)
    and overspeed charged twice; a step spent slipping loses it. Tracking and heading are
    costs, 0 for a robot on the path heading along it:

    | Term | Value | Weight kwarg |
    |------|-------|--------------|
    | `progress` | w_p u | `progress_weight` |
    | `cross_track` | -w (1 - exp(-(e / tracking_scale)^2)) | `cross_track_weight` |
    | `heading` | -w (1 - cos(heading error)) | `heading_weight` |
    | `slip` | -w_p max(u, 0) slipping - w * slip speed - w_slipping * slipping | `slip_weight`, `slipping_weight` |
    | `spin`, `ctrl` | as above | |

    In both forms:

    | Term | Value | Weight kwarg |
    |------|-------|--------------|
    | `lag` | `lag_form="capped"` (the default): -w * min(max(0, b), 2 m) a step, b = d_due - the distance covered since the reset, d_due = 0.9 `reference_distance` (the success rule's share; `gimball_env.lag.LAG_CAP`); `"share"`: -w * 2 m * s, s = max(0, b) / max(d_due, 2 m) the share of the due distance short; `"blend"`: half of each; at an early end also the lag a robot standing still from there would accrue to the horizon (`max_episode_seconds`, else 600 steps), from the profile's distances. `"final"`: -w times the rise over the step of the potential 2 m * min(k, K) * f(s), k the step, K the horizon, f(s) = ((s + e)^(1/4) - e^(1/4)) / ((1 + e)^(1/4) - e^(1/4)), e = 0.001, so that an episode's lag sums to -w * 2 m * K * f(s) of its last step (of standing still to the horizon, after an early end): the cost of the final shortfall, which the success rule counts, paid as it happens; `"share+final"` (the v3 tasks): both `"share"` and `"final"` | `lag_weight` |
    | `termination` | -w at an early end (off the path, fallen; not the path's end) | `termination_weight` |

    With `reward_form="progress"` an early end also charges the cross-track and heading
    costs of where it ended for the rest of the horizon: every cost of standing still there.
    A robot standing still earns no income on v3 and pays the lag; ending the episode early
    never pays more than standing still for the rest (`benchmarks/reward_order.py`).

    ## The feasible speed profile
    Each episode's path gets a feasible speed profile (`gimball_env.reference`,
    `env.reference`): at each path sample the largest speed whose lateral
    friction (29-31) stays within 0.8 of the floor's mu under it (zones
    included; on a patch with the turn's torque (27) on the same elliptic cone),
    whose lean the pendulum can hold at that speed, and under the target speed,
    with acceleration and braking bounded in forward and backward passes from
    rest. Every step's `info["reference_speed"]` is the profile at the closest
    path sample and `info["reference_distance"]` the distance it covers from
    rest in the time since the reset: the benchmark's success rule (protocol
    v2) asks for 90 % of it.

    ## Starting State
    The ball rests on the floor at the origin, pendulum hanging, heading along
    +x where every path starts. Uniform noise of scale `reset_noise_scale` is
    added to the position (m), heading (rad), pendulum angles (rad) and all
    velocities. A `"random"` path is drawn anew each episode from the env's RNG.

    ## Episode End
    - Termination: the ball is farther than `max_path_error` from the path, or
      the robot is in a state it cannot recover from (|lean| > `max_lean`, or the
      pendulum swung over the top, |pendulum swing| > `max_swing`), or the
      path has run out.
    - Truncation: the time limit (`max_episode_steps = 600`, 30 s at the
      default dt = 0.05 s; with `max_episode_seconds`, the first step at or past
      that many seconds), or a MuJoCo instability (MuJoCo reset the data for a
      bad state, seen as the sentinel `data.userdata[0]` zeroed, or a
      non-finite state), which sets `info["sim_unstable"] = True` and returns
      the last finite observation.

    ## Arguments
    | Parameter | Default | Description |
    |-----------|---------|-------------|
    | `contact_model` | `"point"` | `"point"` (ideal point contact, condim 3) or `"patch"` (finite patch, condim 4); a sequence such as `("point", "patch")` draws one per episode |
    | `friction` | `0.2` | floor-shell Coulomb coefficient mu > 0 (acrylic, as in the paper); a pair `(low, high)` draws mu log-uniformly per episode |
    | `patch_diameter` | `0.01` | patch diameter d (m) for `"patch"`; torsion coefficient mu d / 3 must be >= 1e-5 m |
    | `path` | `"random"` | `"random"`, `"circle"` or `"figure8"`. Random is the default: a new curvature-limited path each episode, so a policy cannot memorise one shape and must learn to follow whatever is ahead |
    | `path_radius` | `2.0` | radius of `"circle"` and of each `"figure8"` lobe (m) |
    | `max_curvature` | `0.5` | curvature bound of `"random"` paths (1/m): radius >= 2 m, which the robot turns at 0.5 m/s with a lean of about 0.12 rad |
    | `target_speed` | `0.5` | speed the task asks for (m/s), in (0, R * omega0] |
    | `cross_track_weight`, `heading_weight`, `progress_weight` | `1.0`, `0.5`, `1.0` | tracking and progress weights |
    | `slip_weight`, `spin_weight`, `ctrl_cost_weight` | `10.0`, `0.05`, `0.02` | penalty weights |
    | `tracking_scale` | `0.1` | cross-track error (m) at which the tracking reward falls to 1/e |
    | `max_path_error` | `1.0` | termination distance from the path (m) |
    | `max_lean`, `max_swing` | `0.9`, `2.2` | unrecoverable-state limits (rad) |
    | `reset_noise_scale` | `0.01` | scale of the uniform reset noise |
    | `frame_skip` | `25` | MuJoCo steps per env step (dt = frame_skip * timestep) |
    | `timestep`, `integrator` | `0.002`, `"RK4"` | MuJoCo step and integrator; defaults from `benchmarks/convergence_study.py` |
    | `robot` | `None` | `RobotParams`, or a dict of overrides of its fields (e.g. `{"radius": 0.2}`) |
    | `render_mode`, `width`, `height`, `camera_name`, `camera_id`, `default_camera_config` | `None`, 480, 480, `"track"`, `None`, `None` | as Gymnasium's MuJoCo envs; frames show the path ahead as green dots, the path behind as grey ones |
    | `friction_zones` | `None` | floor patches of another friction: `"random"` (1-3 discs per episode near the path, 3-25 m along it, radius 0.3-1 m, mu 0.02-0.08 log-uniform: `gimball_env.task.RANDOM_ZONES`) or a list of discs `(x, y, radius, mu)`; the floor-shell pair's friction (and the patch's torsion mu d / 3) follows the zone under the contact point (the lowest mu where zones overlap), and `info["floor_friction"]`, `info["friction_zone"]` (-1: none) report it |
    | `zone_update_substeps` | `1` | with zones, the pair's friction is updated every this many MuJoCo substeps (1: every substep) |
    | `observe_floor_ahead` | `False` | append the floor's mu at the four preview points (the friction a floor camera would see ahead; zones included) |
    | `reward_speed` | `"target"` | what the progress term pays speed against: `"target"` (the fixed target speed), `"reference"` (the feasible speed profile under the robot; the v1 tasks' default: it is 0 at the start, where the profile starts from rest, so a robot that never moves is paid in full) or `"schedule"` (the speed of the profile's reference point at the episode's time; the v2 tasks' default) |
    | `reward_form` | `"additive"` | how the reward's terms combine: `"additive"` (tracking, heading and progress each an income, v0-v2) or `"progress"` (the v3 tasks: progress the one income, tracking and heading costs) |
    | `lag_weight`, `slipping_weight`, `termination_weight` | `0.0`, `0.0`, `0.0` | the lag behind 0.9 of the reference distance (per m, up to 2 m, and step), each step spent slipping, an early end (the v3 tasks: 1.0, 1.0, 10.0) |
    | `lag_form` | `"capped"` | how the lag is charged: each step, `"capped"` (the shortfall, up to 2 m), `"share"` (the shortfall's share of the due distance, times 2 m) or `"blend"` (half of each); `"final"` (as the rise of a potential, so that an episode pays the cost of its final shortfall); or `"share+final"` (the v3 tasks: both) |
    | `observe_friction` | `False` | append mu to the observation (the friction under the ball: the episode's floor, or the zone it is on), as for a robot told which floor it is on (a privileged observation); off, a policy can only infer mu from how the ball slides |
    | `action_latency` | `0` | env steps an action waits before it reaches the motors: `k`, or `(lo, hi)` drawn per episode from the env's RNG (at most 20); the motors idle until the first action arrives; `previous_drive`/`previous_tilt` and the control cost are the commanded action |
    | `observation_noise` | `0.0` | scale of the sensor model `gimball_env.observables.OBS_NOISE` (1: it; at most 10): each IMU rate, angle, speed and path entry gets white Gaussian noise every step and a bias drawn per episode (uniform in plus or minus half its std), from the env's seeded RNG; reward and `info` stay the true values |
    | `pushes` | `None` | random horizontal pushes on the shell: a rate (per second; impulses uniform in 0.5-2 N s) or `{"rate": r, "impulse": (lo, hi)}`; each env step a push comes with probability rate * dt, its direction uniform, spread over that step through `xfrc_applied`, from the env's seeded RNG |
    | `robot_randomization` | `None` | a robot drawn per episode about `robot` from the env's seeded RNG: `"none"` (the nominal robot, bit for bit), `"mild"` (of the order of +-10 %), `"hard"` (of the order of +-30 %, nothing beyond +-50 %) or a dict of ranges keyed by `gimball_env.randomization.PARAMETERS` (a number r: factors 1 +- r; a pair: the factors); masses, inertias, pendulum length and offset, radius, actuator gains, no-load speed, servo damping and joint friction (docs/environment.md, "Randomised robots"); `env.robot` and the reset `info["robot"]` give the drawn robot, and the reference speed profile is the drawn robot's |
    | `domain_randomization` | `None` | the four kwargs above at once, as a preset: `"none"` (sets nothing), `"mild"` (robot `"mild"`, observation_noise 0.5, action_latency (0, 1), pushes 0.1) or `"hard"` (robot `"hard"`, 1.0, (0, 2), 0.2); a kwarg given beside it with another value than its default or the preset's is refused (`gimball_env.randomization.DOMAIN_PRESETS`) |
    | `actuator_lag` | `0.0` | a first-order lag of the motors' command behind the (delayed) action: a time constant tau in s (0: none; at most 1 s) or a pair (lo, hi) drawn per episode; once per env step u += (1 - exp(-dt / tau)) (a - u), held over the step's substeps, from 0 at the episode's start; the observation and the control cost see the commanded action |
    | `max_episode_seconds` | `None` | episode length (s): the episode is truncated at the first step at or past it, and the path is sized for it (default: 600 steps, with a path that grows); the registered `TimeLimit` of `max_episode_steps` (600) still applies, so above 30 s pass a long enough `max_episode_steps` too (the CLIs refuse one that is too short) |

    ## Variants
    Registered with other defaults (any kwarg still overrides them):

    - `GimBallFast-v0`: the fast, tight task where friction binds (what the
      friction-robust baselines train on): `target_speed=1.0`, `max_curvature=1.0`,
      `contact_model=("point", "patch")` and `friction=(0.05, 1.0)` drawn per episode.
    - `GimBallIce-v0`: `GimBallFast-v0` with `friction_zones="random"`: one to three
      low-friction discs (mu 0.02-0.08) near the path each episode, mu not observed,
      so a policy must tell the floor from how the ball responds.
    - `GimBallFast-v1`, `GimBallIce-v1`: the same tasks with `reward_speed="reference"`.
    - `GimBallFast-v2`, `GimBallIce-v2`: the same tasks with `reward_speed="schedule"`.
    - `GimBallFast-v3`, `GimBallIce-v3`: the same tasks with the v3 reward,
      `gimball_env.V3_REWARD`: `reward_form="progress"`, `reward_speed="reference"`,
      `slip_weight=5`, `slipping_weight=1`, `lag_weight=1`, `termination_weight=10`,
      stepped with RK4 at 50/12 ms, 12 substeps an env step (`gimball_env.V3_STEP`;
      dt stays 50 ms).

    ## Notes
    With the additive form (v0-v2) and no lag or termination weight, raising the
    penalty weights until the per-step reward turns negative makes ending an
    episode early the best policy (termination carries no penalty, as in
    Gymnasium's MuJoCo envs); a PPO run with `slip_weight=100` learnt to end its
    episodes by termination within 2 s (mean length 35 steps at 250k steps). The
    v3 reward charges an early end every cost of standing still there to the horizon.

    ## Version History
    - v0: initial release.  Since 0.1.0, `max_episode_seconds` truncates the episode
      at that time (before, it only sized the path and the TimeLimit ended the
      episode); episodes without it are unchanged.  Since 0.1.0 the task is computed by
      `gimball_env.core.Tasks` (shared with the batched envs, `gym.make_vec(...,
      vectorization_mode="vector_entry_point")`): observations and rewards are the
      same formulas (rounding aside); the `info` contact forces are the model's
      contact sensor at the start of the step's last substep.  Added in 0.1.0: the
      `friction_zones` and `zone_update_substeps` arguments (default: none, the env
      as before), `info["floor_friction"]` and `info["friction_zone"]`, and the
      variants `GimBallFast-v0` and `GimBallIce-v0`.  Added after 0.1.0 (unreleased): `info["reference_speed"]`
      and `info["reference_distance"]` (the feasible speed profile), the arguments
      `reward_speed` (default `"target"`: the reward as before) and `observe_floor_ahead`
      (default off), and the accessors `env.reference`, `env.path_index`, `env.path_progress`.
    - v1 (`GimBallFast-v1`, `GimBallIce-v1`, after 0.1.0): the progress term pays speed against the
      feasible speed profile under the robot instead of the fixed target speed, so slowing
      where the floor or the bend asks costs nothing, and creeping and sliding each cost. The
      dynamics, observation, termination and the other terms are v0's.
    - v2 (`GimBallFast-v2`, `GimBallIce-v2`): the progress term pays speed against the speed of the
      profile's reference point at the episode's time. Under the robot (v1) the from-rest profile is
      0 at the path's start, so a v1 robot that never moves earns 1499 of the 1500 an episode can
      pay, more than the oracle, and PPO trained on v1 learnt to stand still. Everything else is v1's.
    - v3 (`GimBallFast-v3`, `GimBallIce-v3`): a reward whose return orders behaviours as protocol
      v2's success rule does. v2 paid cross-track and heading to a robot standing on the path (two
      thirds of the oracle's return: a quarter of the v2 ladder's PPO runs learnt to stand still),
      and asked a robot behind its reference for the reference's speed on the floor ahead. v3's one
      income is distance gained at up to the profile's speed at the robot's own position, lost on a
      step spent slipping; tracking and heading are costs; the lag behind 0.9 of the reference
      distance costs each step (its share of that distance) and at the episode's end (charged as a
      potential's rise); an early end costs what standing still there would to the horizon. The physics steps with RK4 at
      50/12 ms instead of 2 ms (12 substeps of the same 50 ms env step; `gimball_env.params.V3_SIM`,
      chosen from `benchmarks/convergence_study.py` and checked by `benchmarks/v3_step.py`): 0.60x
      the wall time of an oracle's env step, within 0.07 % of the converged turning radius. The
      model, observation, termination, floors and test sets are v2's; `info` gains `reward_lag` and
      `reward_termination` on every version (0 before v3). Changed before release: the lag was
      first capped flat at 2 m (`lag_form="capped"`), which charged every robot more than 2 m
      behind what it charged one standing still; PPO from scratch stood still in 5 of the first 10
      fast-task runs, so v3 charges the share short each step and the final shortfall
      (`lag_form="share+final"`, `benchmarks/lag_forms.py`) and its ladder was trained again.
    """

    metadata = {"render_modes": ["human", "rgb_array", "depth_array"]}

    def __init__(self, *args, **kwargs):
        """GimBall-v0; every argument is described in the class docstring (``help(GimBallEnv)``).
        The arguments are :class:`gimball_env.task.TaskParams`' fields, in its order and with
        its defaults (the one place they are written: this signature is made from it), and
        are validated by it before MuJoCo is touched."""
        try:
            bound = _SIGNATURE.bind(None, *args, **kwargs)
        except TypeError as e:  # a wrong name or count, as Python would say it, with the closest name
            unknown = [k for k in kwargs if k not in FIELDS]
            raise TypeError(f"GimBallEnv() {e}{did_you_mean(unknown[0], FIELDS) if unknown else ''}") from None
        arguments = dict(list(bound.arguments.items())[1:])
        utils.EzPickle.__init__(self, **arguments)
        task = TaskParams(**arguments)  # every argument is checked here, once, before MuJoCo is touched
        camera_name = task.camera_name
        self.task = task
        lo, hi = task.friction_range or (task.friction, task.friction)
        self._first_contact = ContactParams(task.contact_model[0], math.sqrt(lo * hi), task.patch_diameter)
        self.sim = SimParams(timestep=task.timestep, integrator=task.integrator)
        self.path_kind = task.path
        self.path_radius = task.path_radius
        self.max_curvature = task.max_curvature
        self.target_speed = task.target_speed
        self._weights = task.weights
        self.tracking_scale = task.tracking_scale
        self.max_path_error = task.max_path_error
        self.max_lean = task.max_lean
        self.max_swing = task.max_swing
        self.reset_noise_scale = task.reset_noise_scale
        self.observe_friction = task.observe_friction
        frame_skip, timestep, width, height = task.frame_skip, task.timestep, task.width, task.height
        camera_id, default_camera_config = task.camera_id, task.default_camera_config
        if camera_name is None and camera_id is None:
            camera_name = mdl.CAMERA

        self.metadata = dict(self.metadata, render_fps=int(round(1.0 / (timestep * frame_skip))))
        MujocoEnv.__init__(
            self,
            __file__,  # unused: _initialize_simulation builds the model from params
            frame_skip,
            observation_space=spaces.Box(-np.inf, np.inf, (len(observation_names(task)),), np.float64),
            render_mode=task.render_mode,
            width=width,
            height=height,
            camera_name=camera_name,
            camera_id=camera_id,
            default_camera_config=default_camera_config,
        )
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)

        # The task (observation, reward, termination, reset draws) is gimball_env.core's, for one
        # robot on Python floats (Tasks.step_one: the batch's functions); max_episode_seconds ends the episode (truncated) at the first step
        # at or past it, the registered TimeLimit wrapper at its max_episode_steps.
        limit = None if task.max_episode_seconds is None else episode_steps_for(task.max_episode_seconds, self.dt)
        self._tasks = Tasks(task, self.model, 1, time_limit_steps=limit, single=True)
        self.obs_names = self._tasks.obs_names
        self._mocap = self._tasks.mocap
        self._pair = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_PAIR, mdl.PAIR)
        self._sim = DataSim(self.model, self.data, self._pair, self._tasks.shell)
        self._qd, self._qt = self._tasks.qd, self._tasks.qt
        # robot randomisation: where the drawn robot goes in the model, and a scratch MjData for
        # mj_setConst (which must not touch the episode's data: its warm start is the batch's too)
        self._robot_fields = mdl.RobotFields(self.model) if self._tasks.robots.randomized else None
        self._const_data = mujoco.MjData(self.model) if self._tasks.robots.randomized else None

    @property
    def robot(self) -> RobotParams:
        """This episode's robot: the nominal one (``task.robot``), or the one ``robot_randomization``
        drew at the last reset."""
        return self._tasks.robots.params[0]

    # -- the task state of the one robot (gimball_env.core.Tasks, row 0) -----------
    @property
    def contact(self) -> ContactParams:
        """This episode's floor contact (model and friction)."""
        return self._tasks.floor.contacts[0]

    def friction_at(self, points) -> np.ndarray:
        """The floor's friction at floor points (m, 2): the episode's floor, or the friction
        zone's where one covers the point (the lowest mu where zones overlap), as the contact
        would meet it there. A map of the floor: the model-based controller reads it; the
        observation carries only the friction under the ball, and only with observe_friction."""
        return self._tasks.floor.friction_at(0, points)

    @property
    def reference(self) -> SpeedProfile | None:
        """This episode's feasible speed profile over its path (gimball_env.reference): what
        info["reference_speed"] and info["reference_distance"] read, and the oracle plans with."""
        return self._tasks.tracking.profiles[0]

    def reference_distance_at(self, seconds: float) -> float:
        """The distance the profile covers in ``seconds`` from this episode's reset (what
        info["reference_distance"] reports at that time), the path grown as far as it needs
        (its samples, and the profile where the robot has been, unchanged): for scoring an
        episode after the fact, e.g. a stored record."""
        tasks = self._tasks
        spare = tasks.tracking.grow_margin * SAMPLE_SPACING  # as Tasks.step grows it
        while tasks.tracking.grows[0] and tasks.tracking.profiles[0].distance_at(seconds) + spare >= self.path.length:
            tasks.tracking.extend_path(0, 0.0)
        return float(tasks.tracking.profiles[0].distance_at(seconds))

    @property
    def friction_zone_discs(self) -> np.ndarray | None:
        """This episode's friction zones, (k, 4): x, y, radius, mu (radius 0 for none drawn), or
        None on a floor without zones."""
        return self._tasks.floor.zones[0] if self._tasks.floor.zoned else None

    @property
    def path_progress(self) -> float:
        """Arc length (m) of the closest path point at the last reset or step (info["progress"])."""
        return float(self._tasks.tracking.progress[0])

    @property
    def path_index(self) -> int:
        """The path sample closest to the robot at the last reset or step."""
        return int(self._tasks.tracking.hint[0])

    @property
    def path(self) -> Path | None:
        """This episode's reference path."""
        return self._tasks.tracking.paths[0]

    @path.setter
    def path(self, value: Path) -> None:
        """Drive another path from now on (it does not grow; its speed profile is recomputed)."""
        self._tasks.tracking.set_path(0, value)

    @property
    def _hint(self) -> int:
        return int(self._tasks.tracking.hint[0])

    @_hint.setter
    def _hint(self, value: int) -> None:
        self._tasks.tracking.hint[0] = int(value)

    @property
    def _progress(self) -> float:
        return float(self._tasks.tracking.progress[0])

    @_progress.setter
    def _progress(self, value: float) -> None:
        self._tasks.tracking.progress[0] = value

    @property
    def _path_grows(self) -> bool:
        return bool(self._tasks.tracking.grows[0])

    @property
    def _steps(self) -> int:
        return int(self._tasks.steps[0])

    # -- MujocoEnv hooks -------------------------------------------------
    def _step_mujoco_simulation(self, ctrl, n_frames):
        # No mj_rnePostConstraint: nothing here reads cacc/cfrc, and it costs per step.
        self.data.ctrl[:] = ctrl
        self._tasks.substeps(self._sim, _ROW, None, n_frames)

    def _initialize_simulation(self):
        model = mdl.build_model(
            self.task.robot, self._first_contact, self.sim, offwidth=self.width, offheight=self.height
        )
        return model, mujoco.MjData(model)

    # -- Gymnasium API ------------------------------------------------------
    def step(self, action):
        if type(action) is np.ndarray and action.dtype in _FLOAT_DTYPES and action.shape == (2,):
            a0, a1 = action.tolist()  # the common case, checked cheaply
        else:
            a0, a1 = _check_action(action)
        if not (math.isfinite(a0) and math.isfinite(a1)):
            raise ValueError(f"action must be finite, got {describe(action)}")
        a0, a1 = min(1.0, max(-1.0, a0)), min(1.0, max(-1.0, a1))  # clipped, as documented
        d = self.data
        self._tasks.physics(self._sim, _ROW, _ROW, None, (a0, a1), 0)
        bad = unstable_one(self.model, d)
        out = self._tasks.step_one((a0, a1), d.qpos, d.qvel, d.sensordata, bad)
        if not bad:
            d.mocap_pos[self._mocap, :2] = self._tasks.tracking.targets[0]
            if self.render_mode == "human":
                self.render()
        return out

    def reset_model(self):
        contact, qpos, qvel = self._tasks.deal(0, self.np_random, self.init_qpos, self.init_qvel)
        if contact is not None:
            mdl.apply_contact(self.model, contact)
        if self._robot_fields is not None:  # the drawn robot, and MuJoCo's constants derived from it
            self._robot_fields.write(self._robot_fields.of_model(self.model), self.robot)
            mujoco.mj_setConst(self.model, self._const_data)
        self.set_state(qpos, qvel)
        self.data.userdata[0] = SENTINEL
        obs = self._tasks.begin(_ROW, self.data.qpos[None], self.data.qvel[None])[0]
        self.data.mocap_pos[self._mocap, :2] = self._tasks.tracking.targets[0]
        return obs

    def render(self):
        """Render as Gymnasium's MujocoEnv does, with the path drawn as markers: green dots 4 m
        ahead of the closest point, grey ones 2 m behind it."""
        if self.render_mode is not None and self.path is not None:
            draw_path(
                self.mujoco_renderer._get_viewer(self.render_mode),
                self.path,
                self._hint,
                self._tasks.floor.zones[0] if self._tasks.floor.zoned else None,
            )
        return super().render()

    def _get_reset_info(self) -> dict[str, Any]:
        info = {"friction": self.contact.friction, "contact_model": self.contact.model, "path": self.path_kind}
        if self._tasks.robots.randomized:  # the drawn robot's numbers: RobotParams(**info["robot"]) rebuilds it
            info["robot"] = dataclasses.asdict(self.robot)
        return info


GimBallEnv.__init__.__signature__ = _SIGNATURE
