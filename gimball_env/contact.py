"""Slip measurement at the floor-shell contact: the one slip measure.

The contact model itself (point or patch, and how it maps onto MuJoCo) is
:class:`gimball_env.params.ContactParams` together with the ``<pair>`` that
:mod:`gimball_env.model` writes from it.  This module measures what the
contact does.  The env, the validation rig, the slip sweep and the tests all
call :class:`SlipMeter` (or, on batched arrays, :func:`contact_slip` and
:func:`friction_usage`, the same formulas).

Definitions (world frame, flat floor z = 0, shell centre c, radius R):

- ``slip_speed``: horizontal speed of the shell's material point at the
  contact, |(v_c + w x (-R e_z))_xy| (m/s).  Zero for rolling without slip.
- ``spin_slip``: the shell's angular velocity about the ground vertical,
  w . e_z (rad/s): the relative spin at the contact, the floor being at rest.
  The kinematic (patch) model has none; the dynamic (point) model spins freely.
- ``cone_usage``: |tangential force| / (mu * normal force) of the contact.
- ``torsion_usage``: |torsional moment| / (mu_torsion * normal force) (patch
  only, 0 otherwise), and ``friction_usage`` the elliptic-cone norm of both,
  which MuJoCo keeps <= 1.
- ``normal_force`` (N), and ``airborne`` (no floor contact).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np

from gimball_env import model as mdl

SLIP_FIELDS = (
    "slip_speed",
    "spin_slip",
    "cone_usage",
    "torsion_usage",
    "friction_usage",
    "normal_force",
    "airborne",
)

# MuJoCo's soft contact creeps even when it should stick (docs/physics.md): a slip
# floor of about 1e-3 m/s.  "Slipping" means above this threshold.
SLIP_SPEED_THRESHOLD = 5e-3  # m/s


# Elementwise helpers for formulas written once for a single robot's floats and a batch's
# arrays (n,): numpy's function on arrays, Python's on numbers (about 0.5 us less per call).
# The same values wherever neither input is NaN (a NaN state is an unstable robot's, whose
# numbers the envs drop).
def where(cond, a, b):
    """np.where(cond, a, b), or ``a if cond else b`` for one robot."""
    return np.where(cond, a, b) if isinstance(cond, np.ndarray) else (a if cond else b)


def _numbers_to_float(f):
    """numpy's elementwise ``f``, returning a Python float where its inputs were numbers: the
    same bits (numpy's kernel, so one robot's step equals its row of a batch), without the
    numpy scalar that makes every later operation on it about 10x slower."""

    def g(*args):
        r = f(*args)
        return r if type(r) is not np.float64 else float(r)

    g.__name__ = g.__qualname__ = f.__name__
    g.__doc__ = f"np.{f.__name__}, a Python float on numbers."
    return g


sin, cos, arcsin, arctan2 = (_numbers_to_float(f) for f in (np.sin, np.cos, np.arcsin, np.arctan2))
sqrt, hypot, exp = (_numbers_to_float(f) for f in (np.sqrt, np.hypot, np.exp))


def minimum(a, b):
    return np.minimum(a, b) if isinstance(a, np.ndarray) or isinstance(b, np.ndarray) else min(a, b)


def maximum(a, b):
    return np.maximum(a, b) if isinstance(a, np.ndarray) or isinstance(b, np.ndarray) else max(a, b)


def clip(x, lo, hi):
    """min(hi, max(lo, x)), as np.minimum(hi, np.maximum(lo, x)) computes it on arrays."""
    return np.minimum(hi, np.maximum(lo, x)) if isinstance(x, np.ndarray) else min(hi, max(lo, x))


class Slip(NamedTuple):
    slip_speed: float
    spin_slip: float
    cone_usage: float
    torsion_usage: float
    friction_usage: float
    normal_force: float
    airborne: bool


def shell_frame(qpos_free, qvel_free):
    """Shell axes and world angular velocity from the free joint's qpos (7) and qvel (6).

    Returns ``(ex, axle, ez, w)``: the shell's local x, y (= axle) and z axes in
    world coordinates and its angular velocity in world coordinates (the free
    joint's qvel holds it in the body frame).  Sequences of floats, or of arrays
    over a batch of robots (``qpos.T``), alike.
    """
    qw, qx, qy, qz = qpos_free[3], qpos_free[4], qpos_free[5], qpos_free[6]
    ex = (1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy + qw * qz), 2 * (qx * qz - qw * qy))
    a = (2 * (qx * qy - qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz + qw * qx))
    ez = (2 * (qx * qz + qw * qy), 2 * (qy * qz - qw * qx), 1 - 2 * (qx * qx + qy * qy))
    bx, by, bz = qvel_free[3], qvel_free[4], qvel_free[5]
    w = (
        ex[0] * bx + a[0] * by + ez[0] * bz,
        ex[1] * bx + a[1] * by + ez[1] * bz,
        ex[2] * bx + a[2] * by + ez[2] * bz,
    )
    return ex, a, ez, w


def axle_kinematics(a, w):
    """(heading, lean, yaw rate, lean rate) of the shell from its axle ``a`` and
    world angular velocity ``w`` (3-sequences of floats, or of arrays over a batch
    of robots): the one definition of the heading frame.  Heading: the direction
    of forward rolling, a x e_z; lean: the axle's tilt from the horizontal, + =
    leaning left (its left end down), which turns the ball left."""
    adot0, adot1, adot2 = w[1] * a[2] - w[2] * a[1], w[2] * a[0] - w[0] * a[2], w[0] * a[1] - w[1] * a[0]
    h2 = a[0] * a[0] + a[1] * a[1]
    heading = arctan2(-a[0], a[1])
    lean = -arcsin(clip(a[2], -1.0, 1.0))
    yaw_rate = (a[0] * adot1 - a[1] * adot0) / maximum(h2, 1e-18)
    lean_rate = -adot2 / maximum(sqrt(h2), 1e-9)
    return heading, lean, yaw_rate, lean_rate


def contact_slip(vx, vy, wx, wy, wz, radius):
    """(slip speed, spin slip) from the shell centre's horizontal velocity and its
    world angular velocity: the material point at the bottom moves at
    v + w x (0, 0, -R) = (vx - R wy, vy + R wx).  Floats or arrays alike."""
    sx = vx - radius * wy
    sy = vy + radius * wx
    return sqrt(sx * sx + sy * sy), wz  # (not ** 0.5: a float's pow may differ from sqrt in the last bit)


def friction_usage(normal, tangential, torsional, mu, mu_torsion):
    """(cone usage, torsion usage, elliptic norm) from contact force magnitudes.

    ``tangential`` = |f_t|, ``torsional`` = |moment about the normal|; all 0
    where there is no normal force.  Floats or arrays alike (arrays where any input is one)."""
    if isinstance(normal, np.ndarray) or isinstance(mu_torsion, np.ndarray):
        normal, mu_torsion = np.asarray(normal, float), np.asarray(mu_torsion, float)
    touching = normal > 0
    safe = where(touching, normal, 1.0)
    cone = where(touching, tangential / (mu * safe), 0.0)
    twists = mu_torsion > 0
    tors = where(touching & twists, torsional / (where(twists, mu_torsion, 1.0) * safe), 0.0)
    return cone, tors, hypot(cone, tors)


class SlipMeter:
    """Measures :class:`Slip` for one compiled GimBall model (ids cached)."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.radius = float(model.geom_size[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, mdl.SHELL), 0])
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, mdl.ROOT_JOINT)
        # The robot's shell is free-jointed (fast path from qpos/qvel); other
        # models (the lean rig) are read through mj_objectVelocity, which uses
        # the kinematics of the last mj_forward / mj_step.
        self.free = jid >= 0 and model.jnt_type[jid] == mujoco.mjtJoint.mjJNT_FREE
        self.qpos_adr = int(model.jnt_qposadr[jid]) if self.free else -1
        self.qvel_adr = int(model.jnt_dofadr[jid]) if self.free else -1
        self.body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, mdl.SHELL)
        self._force = np.zeros(6)
        self._vel = np.zeros(6)

    def __call__(self, data: mujoco.MjData, frame=None) -> Slip:
        """Slip of ``data``; ``frame`` may pass a :func:`shell_frame` already computed."""
        if self.free:
            qv = data.qvel[self.qvel_adr : self.qvel_adr + 6].tolist()
            if frame is None:
                frame = shell_frame(data.qpos[self.qpos_adr : self.qpos_adr + 7].tolist(), qv)
            w = frame[3]
        else:
            mujoco.mj_objectVelocity(self.model, data, mujoco.mjtObj.mjOBJ_BODY, self.body, self._vel, 0)
            w, qv = self._vel[0:3], (*self._vel[3:6], 0.0, 0.0, 0.0)
        slip_speed, spin = contact_slip(qv[0], qv[1], w[0], w[1], w[2], self.radius)
        fn = ft = tz = 0.0
        mu = mu_t = 0.0
        f = self._force
        # Only the floor-shell <pair> makes contacts in this model.
        ncon = data.ncon
        if ncon:
            con = data.contact
            frictions, dims = con.friction, con.dim
            for i in range(ncon):
                mujoco.mj_contactForce(self.model, data, i, f)
                f0, f1, f2, f3 = f[:4].tolist()
                fn += f0
                ft += math.hypot(f1, f2)
                mu = float(frictions[i, 0])
                if dims[i] >= 4:
                    tz += abs(f3)
                    mu_t = float(frictions[i, 2])
        airborne = fn <= 0.0
        cone = tors = 0.0
        if not airborne:  # scalar form of friction_usage (hot path)
            cone = ft / (mu * fn)
            tors = tz / (mu_t * fn) if mu_t > 0 else 0.0
        return Slip(
            float(slip_speed),
            float(spin),
            float(cone),
            float(tors),
            float(math.hypot(cone, tors)),
            float(fn),
            bool(airborne),
        )
