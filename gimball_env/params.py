"""The robot's numbers and the simulation settings: the one place they live.

Every consumer -- the MuJoCo model builder (:mod:`gimball_env.model`), the
analytic precession models (:mod:`gimball_env.analytic`), the environment and
the documentation tables -- reads :class:`RobotParams`; none repeats a value.
The defaults are the Aalto GimBall of the paper (docs/physics.md, "GimBall's
numbers").
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from gimball_env.checks import choice, real

GRAVITY = 9.81  # m/s^2, as in the paper and docs/physics.md
YOKE_INERTIA = 1e-5  # kg m^2, the light yoke's moment of inertia about each axis through the ball centre

# Upper bounds of the robot's numbers: far beyond any hand-held spherical robot,
# there only so that no value overflows the model's arithmetic.
ROBOT_LIMITS = {"radius": 10.0, "shell_inertia_ratio": 100.0}
ROBOT_LIMIT = 1e6
OFFSETS = ("pendulum_offset_x", "pendulum_offset_y")  # signed, 0 nominal
ZERO_ALLOWED = ("drive_friction", "tilt_friction")  # >= 0, 0 nominal (no dry friction)


@dataclass(frozen=True)
class RobotParams:
    """Physical parameters of a pendulum-driven spherical robot.

    Frames: the shell's axle (rolling axis, zeta in the paper) is the shell
    body's local y axis; positive drive rolls the ball towards the yoke's +x
    ("forward").  The pendulum hangs ``pendulum_length`` below the axle.

    Attributes (SI units):
        radius: shell radius R (m).
        total_mass: mass of the whole robot m (kg).
        shell_axial_inertia: shell moment of inertia I0 about the axle (kg m^2).
        shell_inertia_ratio: I / I0, the shell's inertia about the two other
            principal axes over I0.
        pendulum_mass: pendulum mass (kg).
        pendulum_length: axle-to-pendulum-centre-of-mass distance l (m).
        pendulum_inertia: the pendulum's main moment of inertia about its own
            centre of mass (kg m^2); the paper gives one value, the model takes
            the pendulum's inertia isotropic.
        yoke_mass: mass of the light yoke between the drive and tilt hinges
            (kg); the shell gets ``total_mass - pendulum_mass - yoke_mass``.
        drive_stall_torque: drive motor torque at full command and zero speed
            (N m), before the torque limit.
        drive_no_load_speed: relative shell/yoke speed at which a full command
            gives zero torque (rad/s): the back-EMF.  ``R * drive_no_load_speed``
            is the top straight speed.
        drive_torque_limit: drive torque cap (N m), near m_p g l so that a full
            command swings the pendulum far forward without flipping it.
        tilt_range: tilt servo set-point range, +-rad (pendulum angle from the
            yoke's vertical).
        tilt_kp, tilt_kv: tilt servo stiffness (N m/rad) and damping (N m s/rad).
        tilt_torque_limit: tilt servo torque cap (N m).
        pendulum_offset_x, pendulum_offset_y: the pendulum's centre of mass off
            its rod (m), forward (x) and along the axle (y) in the pendulum's
            frame; 0 on the nominal robot (a built robot's is not exactly 0).
        drive_friction, tilt_friction: dry (Coulomb) friction of the drive and
            tilt hinges (N m, MuJoCo's ``frictionloss``); 0 on the nominal robot.
    """

    radius: float = 0.226
    total_mass: float = 5.1
    shell_axial_inertia: float = 0.0633
    shell_inertia_ratio: float = 1.18
    pendulum_mass: float = 1.795
    pendulum_length: float = 0.065
    pendulum_inertia: float = 0.0074
    yoke_mass: float = 0.01
    drive_stall_torque: float = 2.5
    drive_no_load_speed: float = 8.0
    drive_torque_limit: float = 1.2
    tilt_range: float = 1.4
    tilt_kp: float = 12.0
    tilt_kv: float = 0.5
    tilt_torque_limit: float = 2.5
    pendulum_offset_x: float = 0.0
    pendulum_offset_y: float = 0.0
    drive_friction: float = 0.0
    tilt_friction: float = 0.0

    def __post_init__(self):
        for f in dataclasses.fields(self):
            name = f.name
            if name in OFFSETS:  # a centre-of-mass offset: either sign, inside the shell
                value = real(name, getattr(self, name), lo=-self.radius, hi=self.radius, lo_open=True, hi_open=True)
            else:
                value = real(
                    name,
                    getattr(self, name),
                    lo=0.0,
                    hi=ROBOT_LIMITS.get(name, ROBOT_LIMIT),
                    lo_open=name not in ZERO_ALLOWED,
                )
            object.__setattr__(self, name, value)
        if self.shell_inertia_ratio < 0.5:
            # principal moments (I, I0, I) of a real body obey I0 <= I + I
            raise ValueError(
                f"shell_inertia_ratio must be >= 0.5 (a body's principal moments obey I0 <= 2 I), "
                f"got {self.shell_inertia_ratio}"
            )
        if self.pendulum_mass + self.yoke_mass >= self.total_mass:
            raise ValueError(
                "pendulum_mass + yoke_mass must be < total_mass (the shell needs mass), got "
                f"{self.pendulum_mass} + {self.yoke_mass} >= {self.total_mass}"
            )
        if self.pendulum_length >= self.radius:
            raise ValueError(f"pendulum_length must be < radius ({self.radius} m), got {self.pendulum_length}")
        if math.hypot(self.pendulum_length, self.pendulum_offset_x, self.pendulum_offset_y) >= self.radius:
            raise ValueError(
                "the pendulum's centre of mass must lie inside the shell: hypot(pendulum_length, "
                f"pendulum_offset_x, pendulum_offset_y) < radius ({self.radius} m), got "
                f"{math.hypot(self.pendulum_length, self.pendulum_offset_x, self.pendulum_offset_y):.4g}"
            )
        if self.tilt_range >= math.pi / 2:
            raise ValueError(f"tilt_range must be in (0, pi/2) rad, got {self.tilt_range}")

    # Derived values (never stored twice).
    @property
    def shell_mass(self) -> float:
        return self.total_mass - self.pendulum_mass - self.yoke_mass

    @property
    def shell_transverse_inertia(self) -> float:
        """I, the shell's inertia about the two axes normal to the axle."""
        return self.shell_inertia_ratio * self.shell_axial_inertia

    @property
    def pendulum_gravity_torque(self) -> float:
        """m_p g l: the largest torque the hanging pendulum can exert (N m)."""
        return self.pendulum_mass * GRAVITY * self.pendulum_length

    @property
    def pendulum_vertical_inertia(self) -> float:
        """The paper's worst-case scalar Ipz = I_p + m_p l^2 (docs/physics.md: 0.015 kg m^2)."""
        return self.pendulum_inertia + self.pendulum_mass * self.pendulum_length**2

    @property
    def top_speed(self) -> float:
        """Straight-line speed at full drive command, R * no-load speed (m/s)."""
        return self.radius * self.drive_no_load_speed

    def replace(self, **changes) -> "RobotParams":
        return dataclasses.replace(self, **changes)


CONTACT_MODELS = ("point", "patch")
MAX_FRICTION = 10.0  # mu above 10 is no floor material; it only stiffens the solver

# MuJoCo refuses torsional friction coefficients below this (m): docs/physics.md.
MIN_TORSION_COEFFICIENT = 1e-5


@dataclass(frozen=True)
class ContactParams:
    """Floor-shell contact: an ideal point contact or a finite circular patch.

    Attributes:
        model: ``"point"`` (condim 3, elliptic cone) or ``"patch"`` (condim 4,
            torsional coefficient ``friction * patch_diameter / 3``: a uniform
            pressure disc, docs/physics.md eq. 33).
        friction: Coulomb coefficient mu between floor and shell, set through
            one explicit MuJoCo ``<pair>`` (geom frictions combine by maximum).
        patch_diameter: patch diameter d (m), used by ``"patch"`` only.
        patch_impratio: MuJoCo ``impratio`` used with the patch: the default 1
            regularises torsion into a weak damper; 1e4 behaves as Coulomb
            friction (docs/physics.md).
    """

    model: str = "point"
    friction: float = 0.2
    patch_diameter: float = 0.01
    patch_impratio: float = 1e4

    def __post_init__(self):
        choice("contact_model", self.model, CONTACT_MODELS)
        object.__setattr__(self, "friction", real("friction", self.friction, lo=0.0, hi=MAX_FRICTION))
        object.__setattr__(self, "patch_diameter", real("patch_diameter", self.patch_diameter, lo=0.0, hi=1.0))
        object.__setattr__(self, "patch_impratio", real("patch_impratio", self.patch_impratio, lo=0.0, hi=1e8))
        if self.model == "patch" and self.torsion_coefficient < MIN_TORSION_COEFFICIENT:
            raise ValueError(
                f"patch_diameter must be >= {3 * MIN_TORSION_COEFFICIENT / self.friction:.3g} m "
                f"at friction={self.friction}: MuJoCo refuses torsional coefficients "
                f"friction*patch_diameter/3 below {MIN_TORSION_COEFFICIENT} m; "
                f"got patch_diameter={self.patch_diameter}. Use contact_model='point' instead."
            )

    @property
    def condim(self) -> int:
        return 3 if self.model == "point" else 4

    @property
    def torsion_coefficient(self) -> float:
        """mu * d / 3 (m): pure spin of a uniform-pressure disc gives eq. (33)."""
        return self.friction * self.patch_diameter / 3.0 if self.model == "patch" else 0.0

    @property
    def impratio(self) -> float:
        return self.patch_impratio if self.model == "patch" else 1.0

    def replace(self, **changes) -> "ContactParams":
        return dataclasses.replace(self, **changes)


INTEGRATORS = ("Euler", "implicitfast", "RK4")
# MuJoCo step bounds (s): below 10 us a second of simulation costs 10^5 steps; above
# 10 ms (5x the converged default, benchmarks/results/convergence.md) the contact's
# time constant 2h no longer resolves the ball's dynamics.
MIN_TIMESTEP, MAX_TIMESTEP = 1e-5, 0.01


@dataclass(frozen=True)
class SimParams:
    """Numerical settings; the defaults come from ``benchmarks/convergence_study.py``.

    Attributes:
        timestep: MuJoCo step h (s).
        integrator: one of ``INTEGRATORS``.
        solref_factor: contact time constant in units of h (solref = factor*h, 1).
    """

    timestep: float = 0.002
    integrator: str = "RK4"
    solref_factor: float = 2.0

    def __post_init__(self):
        object.__setattr__(
            self, "timestep", real("timestep", self.timestep, lo=MIN_TIMESTEP, hi=MAX_TIMESTEP, lo_open=False)
        )
        # MuJoCo clamps solref below 2h; above 100 h the floor is a sponge
        object.__setattr__(
            self, "solref_factor", real("solref_factor", self.solref_factor, lo=2.0, hi=100.0, lo_open=False)
        )
        choice("integrator", self.integrator, INTEGRATORS)

    @property
    def solref_timeconst(self) -> float:
        return self.solref_factor * self.timestep


# The v3 tasks' step (GimBallFast-v3, GimBallIce-v3): RK4 at h = 50/12 ms (4.17 ms, 12 substeps
# keep dt = 50 ms), 2.1x less physics per env step than 2 ms. python benchmarks/convergence_study.py
# --steps 3.3333333,4.1666667,5 --integrators RK4: +0.01 % lean, -0.07 % radius, 2.3 mm after
# 20 s and a slip floor of 0.27 mm/s (point) at 4.17 ms, below a tenth of the 5 mm/s "slipping"
# threshold. 5 ms (10 substeps) was the first choice: its contact (solref = 2h = 10 ms) sinks the
# resting ball by 0.12 mm, past the 0.1 mm that tests/test_model_physics.py holds; 4.17 ms sinks
# it by 0.09 mm and passes every open-loop check there at its tolerance. benchmarks/v3_step.py
# checks the env on it. GimBall-v0..v2 and the rigs keep their steps.
V3_SIM = SimParams(timestep=0.05 / 12, integrator="RK4")
