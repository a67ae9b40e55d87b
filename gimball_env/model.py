"""The MuJoCo model of GimBall, built in one place from :mod:`gimball_env.params`.

Body tree (every element named)::

    world
    +- floor            plane; contacts the shell only through the pair below
    +- target           mocap marker showing the path's closest point (visual)
    +- shell            free joint "root"; sphere geom "shell"; explicit inertia
       |                (I, I0, I) with I0 on the local y axis = the axle
       +- yoke          hinge "drive" about the axle (axis -y, so a positive
          |             drive angle swings the pendulum forward, +x, and a
          |             positive drive torque rolls the ball forward)
          +- pendulum   hinge "tilt" about the yoke's x axis (forward);
                        centre of mass pendulum_length below the axle

Actuators: "drive" (DC-motor-like: torque = k (u - qdot/omega0), capped) and
"tilt" (PD servo to u * tilt_range, capped).  Both take ctrl in [-1, 1].

The floor-shell contact is one explicit ``<pair>`` whose condim, friction,
solref come from :class:`~gimball_env.params.ContactParams` and
:class:`~gimball_env.params.SimParams`; geom contacts are switched off
(contype = conaffinity = 0) so nothing else can override mu.
"""

from __future__ import annotations

import math

import mujoco

from gimball_env.params import YOKE_INERTIA, ContactParams, RobotParams, SimParams

# Name constants used by the env, the slip measure and the tests.
FLOOR = "floor"
SHELL = "shell"
YOKE = "yoke"
PENDULUM = "pendulum"
ROOT_JOINT = "root"
DRIVE = "drive"
TILT = "tilt"
PAIR = "floor_shell"
TARGET = "target"
CONTACT_SENSOR = "floor_contact"  # found, force (3), torque (3)
CAMERA = "track"


def xml_float(x: float) -> str:
    """A float as the MJCF text writes it: its shortest repr, exact on reading back."""
    return repr(float(x))


def pair_friction(contact: ContactParams) -> tuple[float, float, float, float, float]:
    """The 5-vector of the floor-shell ``<pair>``: slide, slide, torsion, roll, roll.

    Rolling friction stays tiny and unused (condim <= 4): condim 6 makes a
    rolling ball slide (docs/physics.md).
    """
    mu = contact.friction
    torsion = contact.torsion_coefficient if contact.model == "patch" else 1e-5
    return (mu, mu, torsion, 1e-5, 1e-5)


def option_xml(contact: ContactParams, sim: SimParams) -> str:
    """The ``<option>`` both the robot and the validation rig use."""
    return (
        f'<option timestep="{xml_float(sim.timestep)}" integrator="{sim.integrator}" cone="elliptic" '
        f'solver="Newton" impratio="{xml_float(contact.impratio)}"/>'
    )


def pair_xml(contact: ContactParams, sim: SimParams, geom1: str = FLOOR, geom2: str = SHELL) -> str:
    """The one floor-shell ``<pair>``: condim, friction triple and solref from the contact model."""
    friction = " ".join(xml_float(x) for x in pair_friction(contact))
    return (
        f'<pair name="{PAIR}" geom1="{geom1}" geom2="{geom2}" condim="{contact.condim}" '
        f'friction="{friction}" solref="{xml_float(sim.solref_timeconst)} 1"/>'
    )


def mjcf(
    robot: RobotParams = RobotParams(),
    contact: ContactParams = ContactParams(),
    sim: SimParams = SimParams(),
    *,
    offwidth: int = 640,
    offheight: int = 480,
) -> str:
    """Return the MJCF text of the robot on a floor."""
    R = robot.radius
    l = robot.pendulum_length
    I0 = robot.shell_axial_inertia
    I = robot.shell_transverse_inertia
    Ip = robot.pendulum_inertia
    k = robot.drive_stall_torque
    kp = robot.tilt_kp
    bob = 0.35 * R
    # small dots on the shell's great circle normal to the axle: they show the rolling
    markers = "\n".join(
        f'      <geom name="shell_mark{i}" class="visual" type="sphere" size="0.012" '
        f'pos="{xml_float(R * math.cos(a))} 0 {xml_float(R * math.sin(a))}" rgba="0.15 0.25 0.5 0.9"/>'
        for i, a in enumerate(2 * math.pi * k / 8 for k in range(8))
    )
    return f"""
<mujoco model="gimball">
  <compiler angle="radian" autolimits="true"/>
  {option_xml(contact, sim)}
  <!-- userdata[0]: the envs' sentinel, 1 from their reset; mj_step's reset on a bad state zeroes it -->
  <size nuserdata="1"/>
  <visual>
    <global offwidth="{int(offwidth)}" offheight="{int(offheight)}"/>
    <quality shadowsize="2048"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.84 0.86" rgb2="0.7 0.72 0.75"
             width="512" height="512" mark="edge" markrgb="0.5 0.5 0.5"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/>
    <material name="shell" rgba="0.55 0.75 0.95 0.35"/>
    <material name="pendulum" rgba="0.85 0.35 0.2 1"/>
  </asset>
  <default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" density="0"/>
    </default>
  </default>
  <worldbody>
    <light name="sun" pos="0 0 6" dir="0 0 -1" directional="true"/>
    <geom name="{FLOOR}" type="plane" size="0 0 0.05" material="grid" contype="0" conaffinity="0"/>
    <body name="{TARGET}" mocap="true">
      <geom name="target_marker" class="visual" type="cylinder" size="0.03 0.002" rgba="0.1 0.7 0.2 0.8"/>
    </body>
    <body name="{SHELL}" pos="0 0 {xml_float(R)}">
      <joint name="{ROOT_JOINT}" type="free"/>
      <inertial pos="0 0 0" mass="{xml_float(robot.shell_mass)}" diaginertia="{xml_float(I)} {xml_float(I0)} {xml_float(I)}"/>
      <geom name="{SHELL}" type="sphere" size="{xml_float(R)}" material="shell" contype="0" conaffinity="0"/>
{markers}
      <camera name="{CAMERA}" mode="trackcom" pos="-1.6 -1.6 1.3" xyaxes="0.7071 -0.7071 0 0.35 0.35 0.87"/>
      <body name="{YOKE}">
        <joint name="{DRIVE}" type="hinge" axis="0 -1 0" frictionloss="{xml_float(robot.drive_friction)}"/>
        <inertial pos="0 0 0" mass="{xml_float(robot.yoke_mass)}" diaginertia="{xml_float(YOKE_INERTIA)} {xml_float(YOKE_INERTIA)} {xml_float(YOKE_INERTIA)}"/>
        <geom name="axle" class="visual" type="capsule" size="0.008"
              fromto="0 {xml_float(-0.95 * R)} 0 0 {xml_float(0.95 * R)} 0" rgba="0.3 0.3 0.3 1"/>
        <body name="{PENDULUM}">
          <joint name="{TILT}" type="hinge" axis="1 0 0" range="{xml_float(-robot.tilt_range - 0.1)} {xml_float(robot.tilt_range + 0.1)}"
                 frictionloss="{xml_float(robot.tilt_friction)}"/>
          <inertial pos="{xml_float(robot.pendulum_offset_x)} {xml_float(robot.pendulum_offset_y)} {xml_float(-l)}" mass="{xml_float(robot.pendulum_mass)}" diaginertia="{xml_float(Ip)} {xml_float(Ip)} {xml_float(Ip)}"/>
          <geom name="pendulum_rod" class="visual" type="capsule" size="0.01" fromto="0 0 0 0 0 {xml_float(-l)}"
                material="pendulum"/>
          <geom name="pendulum_bob" class="visual" type="box" pos="0 0 {xml_float(-l)}"
                size="{xml_float(bob / 2)} {xml_float(bob / 2)} {xml_float(bob / 4)}" material="pendulum"/>
        </body>
      </body>
    </body>
  </worldbody>
  <contact>
    {pair_xml(contact, sim)}
  </contact>
  <sensor>
    <!-- net floor-shell contact force and moment, world frame: the slip measure's forces,
         read per simulation of a batch as well (gimball_env.core) -->
    <contact name="{CONTACT_SENSOR}" geom1="{FLOOR}" geom2="{SHELL}" data="found force torque" reduce="netforce"/>
  </sensor>
  <actuator>
    <general name="{DRIVE}" joint="{DRIVE}" ctrlrange="-1 1"
             forcerange="{xml_float(-robot.drive_torque_limit)} {xml_float(robot.drive_torque_limit)}"
             gainprm="{xml_float(k)}" biastype="affine" biasprm="0 0 {xml_float(-k / robot.drive_no_load_speed)}"/>
    <general name="{TILT}" joint="{TILT}" ctrlrange="-1 1"
             forcerange="{xml_float(-robot.tilt_torque_limit)} {xml_float(robot.tilt_torque_limit)}"
             gainprm="{xml_float(kp * robot.tilt_range)}" biastype="affine"
             biasprm="0 {xml_float(-kp)} {xml_float(-robot.tilt_kv)}"/>
  </actuator>
</mujoco>
"""


def build_model(
    robot: RobotParams = RobotParams(),
    contact: ContactParams = ContactParams(),
    sim: SimParams = SimParams(),
    **render_size,
) -> mujoco.MjModel:
    """Compile the GimBall model."""
    return mujoco.MjModel.from_xml_string(mjcf(robot, contact, sim, **render_size))


def contact_fields(contact: ContactParams) -> tuple[int, tuple[float, ...], float]:
    """``(pair_dim, pair_friction, opt.impratio)`` of the floor-shell pair for ``contact``:
    what :func:`mjcf` writes, and what a compiled model (:func:`apply_contact`) or one
    simulation of a batch (``gimball_env.vector``) is switched to."""
    return contact.condim, pair_friction(contact), contact.impratio


def apply_contact(model: mujoco.MjModel, contact: ContactParams) -> None:
    """Switch a compiled model's floor-shell pair to ``contact`` in place (the
    same condim, friction 5-vector and impratio :func:`mjcf` writes); used to
    draw friction or the contact model per episode without recompiling."""
    pid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PAIR, PAIR)
    model.pair_dim[pid], model.pair_friction[pid], model.opt.impratio = contact_fields(contact)


class RobotFields:
    """Where a robot's numbers live in a compiled GimBall model, and :meth:`write`, which sets
    them to another robot's: the same values :func:`mjcf` writes for it (the compiler's, to the
    last bit: ``tests/test_randomization.py``), for drawing the robot per episode without
    recompiling.  After a write, MuJoCo's derived constants (subtree masses, inverse weights,
    actuator accelerations) must follow: ``mujoco.mj_setConst`` on the model, or a batch's
    ``set_const``.  The visual geoms (axle, marker dots) stay the nominal robot's."""

    # the fields write sets: a batch expands each of them per simulation
    FIELDS = (
        "body_mass",
        "body_inertia",
        "body_ipos",
        "body_pos",
        "qpos0",
        "qpos_spring",
        "geom_size",
        "geom_rbound",
        "geom_aabb",
        "actuator_gainprm",
        "actuator_biasprm",
        "dof_frictionloss",
    )

    def __init__(self, model: mujoco.MjModel):
        body = lambda name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)  # noqa: E731
        joint = lambda name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)  # noqa: E731
        actuator = lambda name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)  # noqa: E731
        self.shell, self.yoke, self.pendulum = body(SHELL), body(YOKE), body(PENDULUM)
        self.geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, SHELL)
        self.root = int(model.jnt_qposadr[joint(ROOT_JOINT)])
        self.drive_dof, self.tilt_dof = (int(model.jnt_dofadr[joint(j)]) for j in (DRIVE, TILT))
        self.drive, self.tilt = actuator(DRIVE), actuator(TILT)

    def write(self, fields, robot: RobotParams) -> None:
        """Set ``robot``'s numbers in ``fields``: a mapping of :data:`FIELDS` to arrays laid out
        as the model's (the model's own arrays, or one simulation's rows of a batch's)."""
        R, l, k, kp = robot.radius, robot.pendulum_length, robot.drive_stall_torque, robot.tilt_kp
        I0, I, Ip = robot.shell_axial_inertia, robot.shell_transverse_inertia, robot.pendulum_inertia
        mass = fields["body_mass"]
        mass[self.shell], mass[self.yoke], mass[self.pendulum] = robot.shell_mass, robot.yoke_mass, robot.pendulum_mass
        inertia = fields["body_inertia"]
        inertia[self.shell] = (I, I0, I)
        inertia[self.pendulum] = (Ip, Ip, Ip)
        fields["body_ipos"][self.pendulum] = (robot.pendulum_offset_x, robot.pendulum_offset_y, -l)
        fields["body_pos"][self.shell, 2] = R
        fields["qpos0"][self.root + 2] = fields["qpos_spring"][self.root + 2] = R
        fields["geom_size"][self.geom, 0] = R
        fields["geom_rbound"][self.geom] = R
        fields["geom_aabb"][self.geom] = (0.0, 0.0, 0.0, R, R, R)
        gain, bias = fields["actuator_gainprm"], fields["actuator_biasprm"]
        gain[self.drive, 0] = k
        bias[self.drive, 2] = -k / robot.drive_no_load_speed
        gain[self.tilt, 0] = kp * robot.tilt_range
        bias[self.tilt, 1], bias[self.tilt, 2] = -kp, -robot.tilt_kv
        friction = fields["dof_frictionloss"]
        friction[self.drive_dof], friction[self.tilt_dof] = robot.drive_friction, robot.tilt_friction

    def of_model(self, model: mujoco.MjModel) -> dict:
        """The model's own arrays, keyed by :data:`FIELDS`, for :meth:`write`."""
        return {name: getattr(model, name) for name in self.FIELDS}
