"""The ideal lean rig: MuJoCo checked against the analytic precession models.

The shell is held at a fixed lean theta by a carriage that transmits
horizontal torques but no vertical torque and no force::

    world -- slide x, y, z --> carriage (near massless, cannot rotate)
          -- hinge "yaw" about the vertical through the ball centre --> yaw frame
             (optional extra inertia Ipz about the vertical)
          -- fixed lean: the shell frame rotated by -theta about the heading x
          -- hinge "spin" about the tilted axle (shell local y) --> shell
             (mass m, diaginertia I, I0, I with I0 on the axle)

The drive acts on the spin hinge, between yaw frame and shell, so it adds no
external vertical torque.  It imposes omega(t) with a PD torque on the
reference angle plus feed-forward.  Floor contact: the same
:class:`~gimball_env.params.ContactParams` and the same ``<pair>`` as the
robot (:func:`gimball_env.model.pair_xml`).  Positive lean turns left.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np
from mujoco import rollout

from gimball_env import analytic as an
from gimball_env.model import FLOOR, SHELL, option_xml, pair_xml, xml_float
from gimball_env.params import ContactParams, RobotParams, SimParams

# Rig numerics: Euler with solref = 2h; the point contact creeps (docs/physics.md)
# ~ v h: 0.056 mm over the 22 m run at h = 0.25 ms (docs/validation/results.md).
RIG_SIM = SimParams(timestep=2.5e-4, integrator="Euler")
CARRIAGE_MASS = 1e-6  # kg: the holding structure should carry (almost) nothing
YAW_FRAME_INERTIA = 1e-9  # kg m^2 about the vertical when Ipz = 0 (counted in J)


@dataclass(frozen=True)
class RigConfig:
    theta: float = 0.2
    inertia_ratio: float | None = None  # I / I0; None: the robot's
    Ipz: float = 0.0
    profile: an.AccelerationProfile = field(default_factory=an.AccelerationProfile)
    drive_kp: float = 400.0  # N m / rad
    drive_kv: float = 20.0  # N m s / rad


def rig_mjcf(
    cfg: RigConfig,
    robot: RobotParams = RobotParams(),
    contact: ContactParams = ContactParams(),
    sim: SimParams = RIG_SIM,
) -> str:
    R, I0 = robot.radius, robot.shell_axial_inertia
    I = I0 * (cfg.inertia_ratio if cfg.inertia_ratio is not None else robot.shell_inertia_ratio)
    izz = cfg.Ipz + YAW_FRAME_INERTIA  # the frame only turns about the vertical: only izz acts
    return f"""
<mujoco model="gimball_lean_rig">
  <compiler angle="radian" autolimits="true"/>
  {option_xml(contact, sim)}
  <worldbody>
    <geom name="{FLOOR}" type="plane" size="0 0 0.05" contype="0" conaffinity="0"/>
    <body name="carriage" pos="0 0 {xml_float(R)}">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{xml_float(CARRIAGE_MASS)}" diaginertia="1e-9 1e-9 1e-9"/>
      <body name="yaw_frame">
        <joint name="yaw" type="hinge" axis="0 0 1"/>
        <inertial pos="0 0 0" mass="{xml_float(CARRIAGE_MASS)}" diaginertia="{xml_float(izz / 2)} {xml_float(izz / 2)} {xml_float(izz)}"/>
        <body name="{SHELL}" euler="{xml_float(-cfg.theta)} 0 0">
          <joint name="spin" type="hinge" axis="0 1 0"/>
          <inertial pos="0 0 0" mass="{xml_float(robot.total_mass)}" diaginertia="{xml_float(I)} {xml_float(I0)} {xml_float(I)}"/>
          <geom name="{SHELL}" type="sphere" size="{xml_float(R)}" contype="0" conaffinity="0"/>
        </body>
      </body>
    </body>
  </worldbody>
  <contact>
    {pair_xml(contact, sim)}
  </contact>
  <sensor>
    <!-- net contact force and moment in the world frame, for batched (rollout) runs -->
    <contact name="floor_contact" geom1="{FLOOR}" geom2="{SHELL}" data="found force torque" reduce="netforce"/>
  </sensor>
  <actuator>
    <general name="drive_pd" joint="spin" gainprm="{xml_float(cfg.drive_kp)}" biastype="affine"
             biasprm="0 {xml_float(-cfg.drive_kp)} {xml_float(-cfg.drive_kv)}"/>
    <motor name="drive_ff" joint="spin"/>
  </actuator>
</mujoco>
"""


@dataclass
class RigRun:
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    spin: np.ndarray
    yaw_rate: np.ndarray
    spin_rate: np.ndarray
    J: float  # vertical inertia of the model (shell + yaw frame), kg m^2
    I0: float
    theta: float
    radius: float

    @property
    def spin_slip(self):
        """Vertical angular velocity of the shell: Omega - omega sin(theta) (0 for the kinematic model)."""
        return self.yaw_rate - self.spin_rate * math.sin(self.theta)


def settle(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    """Let the shell settle on the floor at rest (the soft contact's transient),
    then restart the clock at the origin.  Returns the spin hinge's angle."""
    mujoco.mj_step(model, data, nstep=int(round(0.05 / model.opt.timestep)))
    data.qpos[[model.joint("x").qposadr[0], model.joint("y").qposadr[0]]] = 0.0
    data.qvel[:] = 0.0
    data.time = 0.0
    mujoco.mj_forward(model, data)
    return float(data.qpos[model.joint("spin").qposadr[0]])


def drive_commands(
    model: mujoco.MjModel, theta: float, kv: float, angle, omega, omega_dot, robot: RobotParams = RobotParams()
) -> np.ndarray:
    """Open-loop controls (n, 2) imposing omega(t) on the spin hinge: step i acts
    over [i h, (i+1) h] from the state at i h, with the PD target angle[i],
    velocity feed-forward kv omega[i] and inertial feed-forward i_eff omega_dot[i],
    i_eff = I0 + m (R cos theta)^2 (the spin plus the rolling mass)."""
    i_eff = (
        float(model.body_inertia[model.body(SHELL).id, 1]) + robot.total_mass * (robot.radius * math.cos(theta)) ** 2
    )
    return np.stack(
        [np.asarray(angle, float), kv * np.asarray(omega, float) + i_eff * np.asarray(omega_dot, float)], axis=1
    )


def run_rig(
    cfg: RigConfig = RigConfig(),
    duration: float = 100.0,
    *,
    robot: RobotParams = RobotParams(),
    contact: ContactParams = ContactParams(),
    sim: SimParams = RIG_SIM,
    record_every: float = 0.05,
) -> RigRun:
    """Run the rig from rest under ``cfg.profile`` and record every ``record_every`` s."""
    model = mujoco.MjModel.from_xml_string(rig_mjcf(cfg, robot, contact, sim))
    data = mujoco.MjData(model)
    h = model.opt.timestep
    n = int(round(duration / h))
    every = max(int(round(record_every / h)), 1)
    jx, jy, jyaw, jspin = (int(model.jnt_qposadr[model.joint(nm).id]) for nm in ("x", "y", "yaw", "spin"))
    vyaw, vspin = int(model.jnt_dofadr[model.joint("yaw").id]), int(model.jnt_dofadr[model.joint("spin").id])
    shell = model.body(SHELL).id
    I0 = float(model.body_inertia[shell, 1])
    J = float(an.vertical_inertia(cfg.theta, model.body_inertia[shell, 0], I0) + model.body_inertia[shell - 1, 2])
    prof = cfg.profile
    q0 = settle(model, data)
    t = np.arange(n) * h
    control = drive_commands(
        model, cfg.theta, cfg.drive_kv, q0 + prof.angle(t), prof.omega(t), prof.omega_dot(t + 0.5 * h), robot
    )
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state, spec)
    # state layout (FULLPHYSICS): time, qpos, qvel, act, ...
    nq = model.nq
    rec = [state[[0, 1 + jx, 1 + jy, 1 + jyaw, 1 + jspin, 1 + nq + vyaw, 1 + nq + vspin]]]
    for i in range(0, n, every):
        out, _ = rollout.rollout(
            model, data, state, control[None, i : i + every], initial_warmstart=data.qacc_warmstart
        )
        state = out[0, -1]
        rec.append(state[[0, 1 + jx, 1 + jy, 1 + jyaw, 1 + jspin, 1 + nq + vyaw, 1 + nq + vspin]])
    arr = np.array(rec)
    return RigRun(*arr.T, J=J, I0=I0, theta=cfg.theta, radius=robot.radius)


def max_friction_usage(
    cfg: RigConfig,
    contact: ContactParams,
    *,
    robot: RobotParams = RobotParams(),
    sim: SimParams = RIG_SIM,
    until: float | None = None,
    stop_at: float | None = None,
) -> tuple[float, float]:
    """Run the acceleration phase stepping in Python and return the largest
    elliptic friction usage of the contact (the slip measure of
    :class:`gimball_env.contact.SlipMeter`, 1 = on the cone: sliding) and the
    largest |spin slip| (rad/s) over it. ``stop_at``: stop as soon as the usage
    reaches it (the maxima so far: enough to say that the contact got there)."""
    from gimball_env.contact import SlipMeter

    model = mujoco.MjModel.from_xml_string(rig_mjcf(cfg, robot, contact, sim))
    data = mujoco.MjData(model)
    h = model.opt.timestep
    meter = SlipMeter(model)
    prof = cfg.profile
    q0 = settle(model, data)
    vyaw, vspin = int(model.joint("yaw").dofadr[0]), int(model.joint("spin").dofadr[0])
    n = int(round((until if until is not None else prof.accel_time) / h))
    ts = np.arange(n) * h
    control = drive_commands(
        model, cfg.theta, cfg.drive_kv, q0 + prof.angle(ts), prof.omega(ts), prof.omega_dot(ts + 0.5 * h), robot
    )
    usage = slip = 0.0
    sin_t = math.sin(cfg.theta)
    for i in range(n):
        t = i * h
        data.ctrl[:] = control[i]
        mujoco.mj_step(model, data)
        if t > 0.02:  # past the start-up transient of the drive
            usage = max(usage, meter(data).friction_usage)
            slip = max(slip, abs(data.qvel[vyaw] - data.qvel[vspin] * sin_t))
            if stop_at is not None and usage >= stop_at:
                break
    return usage, slip


def slip_onset_diameter(
    mu: float,
    cfg: RigConfig = RigConfig(),
    *,
    robot: RobotParams = RobotParams(),
    sim: SimParams = RIG_SIM,
    lo: float = 5e-5,
    hi: float = 0.02,
    rtol: float = 1e-3,
    usage_limit: float = 1.0 - 1e-3,
    guess: float | None = None,
    bracket: float = 0.02,
) -> float:
    """Smallest patch diameter (m) at which the spin does not slip during the acceleration.

    "Slips" means the contact reaches MuJoCo's elliptic friction cone
    (usage >= ``usage_limit``: the solver's 1e-3 tolerance below 1).  Bisection
    on log d to relative width ``rtol``; lo is raised to MuJoCo's torsion floor.

    ``guess`` (a prediction, e.g. the elliptic boundary) only saves runs: the bisection
    starts from ``guess / (1 + bracket)`` and ``guess (1 + bracket)`` where those two runs
    bracket the onset, and otherwise goes on from the side of them the onset lies on, out to
    ``lo`` or ``hi``. Either way the answer is the onset within ``rtol``, whatever the guess
    (``tests/test_validation.py`` gives it a wrong one): about half the runs of the full
    range when the guess is within the bracket.
    """
    from gimball_env.params import MIN_TORSION_COEFFICIENT

    lo = max(lo, 3 * MIN_TORSION_COEFFICIENT / mu * 1.0001)

    def slips(d):
        contact = ContactParams("patch", mu, d)
        return max_friction_usage(cfg, contact, robot=robot, sim=sim, stop_at=usage_limit)[0] >= usage_limit

    slips_lo = slips_hi = None  # slips(lo), slips(hi) where already run
    if guess is not None and lo < guess / (1 + bracket) and guess * (1 + bracket) < hi:
        g_lo, g_hi = guess / (1 + bracket), guess * (1 + bracket)
        if not slips(g_lo):
            hi, slips_hi = g_lo, False  # the onset is below the bracket
        elif slips(g_hi):
            lo, slips_lo = g_hi, True  # ... above it
        else:
            lo, hi, slips_lo, slips_hi = g_lo, g_hi, True, False
    if not (slips_lo if slips_lo is not None else slips(lo)):
        return lo
    if slips_hi if slips_hi is not None else slips(hi):
        return math.inf
    while hi / lo - 1 > rtol:
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if slips(mid) else (lo, mid)
    return hi
