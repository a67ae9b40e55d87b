"""The paper's kinematic and dynamic precession models (docs/physics.md), pure numpy.

Equation numbers are the paper's.  Conventions: theta is the lean of the
rolling axis, omega the rolling rate relative to the precessing frame, Omega
the precession (heading) rate, Tz the external vertical torque on the ball,
counted positive in the sense of Omega.  Inertias: I0 about the rolling axis,
I about the two others, Ipz an extra inertia about the ground vertical (the
pendulum).  No MuJoCo import: controllers, plots and tests use this alone (the exact
steady turn, (39)-(41), solves its balance with scipy).

``python -m gimball_env.analytic`` prints the paper's reference numbers
recomputed from :class:`gimball_env.params.RobotParams`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gimball_env.params import GRAVITY, YOKE_INERTIA, RobotParams

# ---------------------------------------------------------------- kinematics


def ball_speed(omega, theta, radius):
    """Ball-centre speed v = omega R cos(theta): effective rolling radius R cos(theta)."""
    return omega * radius * np.cos(theta)


def rolling_constraint_radius(omega, Omega, theta, radius):
    """(10) general rolling constraint r Omega = omega R cos(theta), solved for r."""
    return omega * radius * np.cos(theta) / Omega


def kinematic_precession_rate(omega, theta):
    """(3) finite patch, no spin: Omega = omega sin(theta)."""
    return omega * np.sin(theta)


def kinematic_path_radius(theta, radius):
    """(6) r_c = R / tan(theta): the tilted axle's extension meets the ground at the centre."""
    return radius / np.tan(theta)


# ------------------------------------------------------------------- dynamics


def vertical_inertia(theta, I, I0, Ipz=0.0):
    """J(theta) = I cos^2 + I0 sin^2 + Ipz: inertia about the ground vertical."""
    return I * np.cos(theta) ** 2 + I0 * np.sin(theta) ** 2 + Ipz


def vertical_angular_momentum(omega, Omega, theta, I, I0, Ipz=0.0):
    """H_Z = I0 omega sin(theta) - Omega J(theta)."""
    return I0 * omega * np.sin(theta) - Omega * vertical_inertia(theta, I, I0, Ipz)


def dynamic_precession_acceleration(omega, omega_dot, Omega, theta, theta_dot, I, I0, Ipz=0.0, Tz=0.0):
    """(13) Omega_dot = [Tz + I0 (omega_dot sin + omega theta_dot cos) + 2 (I - I0) Omega theta_dot sin cos] / J."""
    s, c = np.sin(theta), np.cos(theta)
    num = Tz + I0 * (omega_dot * s + omega * theta_dot * c) + 2.0 * (I - I0) * Omega * theta_dot * s * c
    return num / vertical_inertia(theta, I, I0, Ipz)


def dynamic_precession_acceleration_constant_lean(omega_dot, theta, I, I0, Ipz=0.0):
    """(14) constant lean, Tz = 0: Omega_dot = I0 omega_dot sin(theta) / J."""
    return I0 * omega_dot * np.sin(theta) / vertical_inertia(theta, I, I0, Ipz)


def dynamic_precession_rate(omega, theta, I, I0, Ipz=0.0):
    """(15) from rest at constant lean: Omega = I0 omega sin(theta) / J."""
    return I0 * omega * np.sin(theta) / vertical_inertia(theta, I, I0, Ipz)


def dynamic_path_radius(theta, radius, I, I0, Ipz=0.0):
    """(17) r = R cos(theta) J / (I0 sin(theta))."""
    return radius * np.cos(theta) * vertical_inertia(theta, I, I0, Ipz) / (I0 * np.sin(theta))


def radius_ratio(theta, I, I0, Ipz=0.0):
    """(18) r_dynamic / r_kinematic = J / I0."""
    return vertical_inertia(theta, I, I0, Ipz) / I0


def precession_gain(model: str, theta, I=None, I0=None, Ipz=0.0):
    """k in Omega = k omega: sin(theta) (kinematic) or I0 sin(theta) / J (dynamic)."""
    if model == "kinematic":
        return np.sin(theta)
    if model == "dynamic":
        return I0 * np.sin(theta) / vertical_inertia(theta, I, I0, Ipz)
    raise ValueError(f"model must be 'kinematic' or 'dynamic', got {model!r}")


def _turn_balance(omega, theta, Omega, swing, side, robot: RobotParams, g=GRAVITY):
    """The steady turn's momentum balance about the ball centre O, in the heading frame (x forward,
    y left, z up) of a robot rolling at ``omega`` (relative to the frame that precesses at
    ``Omega`` about the vertical) with its axle at lean ``theta`` (+ left end down, the project's
    sign) and its yoke and pendulum at rest in that frame at ``swing`` (the drive hinge, + the
    pendulum forward) and ``side`` (the tilt hinge). Every body's angular momentum H about O with
    velocities relative to O (the shell axisymmetric about its axle, the yoke and pendulum turning
    at Omega with the frame); in a steady turn H is constant in the frame, so
    Omega z x H = (torque about O) - M (G - O) x a_O, a_O = Omega v y. The torque is gravity's
    and the floor's: its force M a_G + M g z acts at the contact point R below O.

    Returns (residual of the whole robot's balance (3,), residual of the yoke and pendulum's
    balance about the drive hinge (their net joint torque is 0 at constant speed: the motor only
    holds its own friction), the vertical torque the floor must supply (the balance's z), H (3,),
    the pendulum's centre off O (3,), the tilt hinge's axis (3,), the torque the tilt servo
    holds about it)."""
    R, l, mp = robot.radius, robot.pendulum_length, robot.pendulum_mass  # the yoke's centre is at O
    I0, I, Ip = robot.shell_axial_inertia, robot.shell_transverse_inertia, robot.pendulum_inertia
    M = robot.total_mass
    c, s = math.cos(theta), math.sin(theta)
    axle, up = np.array([0.0, c, -s]), np.array([0.0, s, c])
    frame = np.column_stack([[1.0, 0.0, 0.0], axle, up])  # the axle frame: forward, axle, its up
    cw, sw, ct, st = math.cos(swing), math.sin(swing), math.cos(side), math.sin(side)
    yoke = frame @ np.array([[cw, 0.0, -sw], [0.0, 1.0, 0.0], [sw, 0.0, cw]])  # turned -swing about the axle
    pend = yoke @ np.array([[1.0, 0.0, 0.0], [0.0, ct, -st], [0.0, st, ct]])  # then side about the yoke's x
    r = pend @ np.array([robot.pendulum_offset_x, robot.pendulum_offset_y, -l])
    z = np.array([0.0, 0.0, 1.0])
    w = Omega * z + omega * axle  # the shell's angular velocity
    spin = float(w @ axle)
    h_shell = I0 * spin * axle + I * (w - spin * axle)
    h_pend = Ip * Omega * z + mp * np.cross(r, np.cross(Omega * z, r))
    h_yoke = YOKE_INERTIA * Omega * z
    v = R * omega * c
    a_O = np.array([0.0, Omega * v, 0.0])
    centripetal = np.cross(Omega * z, np.cross(Omega * z, r))  # of the pendulum's centre about O
    gravity = mp * np.cross(r, -g * z)  # the shell's and yoke's centres are at O
    floor = np.cross(-R * z, M * a_O + mp * centripetal)
    whole = np.cross(Omega * z, h_shell + h_pend + h_yoke) - gravity - floor + mp * np.cross(r, a_O)
    upper = np.cross(Omega * z, h_pend + h_yoke) - gravity + mp * np.cross(r, a_O)
    tilt_axis = yoke[:, 0]
    return (
        whole,
        float(-upper @ axle),
        float(-whole[2]),
        h_shell + h_pend + h_yoke,
        r,
        tilt_axis,
        float(upper @ tilt_axis),
    )


def _steady_pose(omega, theta, robot: RobotParams, contact_model: str, momentum: float, speed, lean):
    """(swing, side, Omega) of the left turn at roll rate ``omega`` and lean ``theta`` > 0 with
    vertical momentum ``momentum`` (the paper's sign): (39)'s x component and the drive hinge's
    balance, with (38) on a point contact or (3) on a patch, solved from several hanging angles;
    the pose nearest hanging straight down of those with the pendulum below the axle.
    ``speed``, ``lean``: the caller's, for the error where the pendulum cannot hold the turn."""
    from scipy.optimize import fsolve

    I0, I = robot.shell_axial_inertia, robot.shell_transverse_inertia
    kinematic = omega * math.sin(theta)

    def equations(x):
        swing, side, Omega = x
        if contact_model == "patch":
            Omega = kinematic
        whole, upper, _, H, *_ = _turn_balance(omega, theta, Omega, swing, side, robot)
        third = (-H[2] - momentum) if contact_model == "point" else x[2] - kinematic
        return [upper, whole[0], third]

    found = []
    for hang in (0.1, 0.4, 0.8, 1.2, 1.5):  # the pendulum's angle from the vertical, towards the turn's inside
        guess = [0.0, theta + hang, float(dynamic_precession_rate(omega, theta, I, I0, 0.0098))]
        (swing, side, Omega), _, ok, _ = fsolve(equations, guess, full_output=True, xtol=1e-13)
        if contact_model == "patch":
            Omega = kinematic
        swing, side = (math.remainder(float(x), 2 * math.pi) for x in (swing, side))  # the hinges' angles in (-pi, pi]
        whole, upper, _, _, r, _, _ = _turn_balance(omega, theta, Omega, swing, side, robot)
        residual = float(np.max(np.abs(np.append(whole[:2] if contact_model == "patch" else whole, upper))))
        if ok == 1 and residual < 1e-9 and r[2] < 0:  # converged, with the pendulum below the axle
            found.append((abs(math.atan2(r[1], -r[2])), swing, side, Omega))
    if not found:
        raise ValueError(
            f"no steady turn at speed {speed!r} m/s and lean {lean!r} rad: the pendulum hanging below the axle "
            f"cannot hold that lean at that speed (beyond the pendulum's limit, docs/physics.md)"
        )
    return min(found)[1:]  # the pose nearest hanging straight down: the one a turn eases into


def exact_steady_turn(
    speed, lean, robot: RobotParams = RobotParams(), contact_model: str = "point", vertical_momentum: float = 0.0
) -> dict:
    """(39)-(41): the steady turn of the whole robot (shell, yoke and pendulum) rolling at
    ``speed`` (m/s, the ball centre's) with its axle at ``lean`` (rad, the paper's sign: the
    precession ``omega sin(lean)`` is positive), the pendulum at its actual pose and its centre
    of mass off the ball centre (docs/physics.md, "The exact steady turn").

    The pose is solved for, not assumed: the yoke and pendulum hang at rest in the precessing
    frame where their balance about the drive hinge needs no net torque (the swing: the robot
    rolls at constant speed, so the motor holds only its own friction) and the whole robot's
    balance about the forward axis holds (the side angle that holds the lean against gravity,
    the gyroscopic torque and the floor's centripetal force). On a ``"point"`` contact the
    floor has no vertical moment, so the vertical angular momentum about the ball centre (in the
    paper's sign, I0 omega sin(theta) - Omega J) is what the manoeuvre left (36)-(37): steady
    turns at one speed and lean form a family labelled by it, ``vertical_momentum`` (0: the
    paper's (15), from rest with the centre of mass on the axle). On a ``"patch"`` that holds
    (no spin) the precession is the kinematic omega sin(theta) (3), and the floor supplies the
    vertical torque the balance needs (``floor_torque``).

    Returns a dict: ``precession_rate`` (rad/s), ``radius`` (m, speed / precession_rate: signed as the lean),
    ``Ipz`` (kg m^2, the yoke's and pendulum's inertia about the vertical through O at the pose:
    the exact value for the paper's scalar), ``J`` (I cos^2 + I0 sin^2 + Ipz), ``swing`` and
    ``side`` (rad, the drive and tilt hinges' angles: the pendulum's steady pose), ``tilt_torque``
    (N m, what the tilt servo holds), ``tilt_command`` (the servo command in [-1, 1] units that
    holds the side angle: (side + tilt_torque / kp) / tilt_range), ``drive_command`` (the drive
    command that keeps the speed: omega / no-load speed + friction / stall torque),
    ``floor_torque`` (N m), ``residual`` (the largest left in the balance, N m), and in the heading
    frame (x forward, y left, z up; the world's sign): ``momentum`` (3,), H about the ball centre
    with velocities relative to it, and ``pendulum_centre`` (3,), the pendulum's centre of mass
    off the ball centre (m)."""
    if contact_model not in ("point", "patch"):
        raise ValueError(f"contact_model must be 'point' or 'patch', got {contact_model!r}")
    sign = 1.0 if lean >= 0 else -1.0
    theta = abs(float(lean))  # solved for a left turn; a right turn is its mirror image
    if not 0.0 < theta < math.pi / 2:
        raise ValueError(f"lean must be in (-pi/2, pi/2) and not 0 (a straight line has no turn), got {lean!r}")
    if not speed > 0:
        raise ValueError(f"speed must be > 0, got {speed!r}")
    R, I0, I = robot.radius, robot.shell_axial_inertia, robot.shell_transverse_inertia
    omega = float(speed) / (R * math.cos(theta))
    swing, side, Omega = _steady_pose(omega, theta, robot, contact_model, sign * vertical_momentum, speed, lean)
    whole, upper, floor_torque, H, r, _, tilt_torque = _turn_balance(omega, theta, Omega, swing, side, robot)
    residual = float(np.max(np.abs(np.append(whole[:2] if contact_model == "patch" else whole, upper))))
    ipz = YOKE_INERTIA + robot.pendulum_inertia + robot.pendulum_mass * float(r[0] ** 2 + r[1] ** 2)
    return {
        "precession_rate": sign * Omega,
        "radius": float(speed) / (sign * Omega),
        "Ipz": ipz,
        "J": float(vertical_inertia(theta, I, I0, ipz)),
        "swing": swing,
        "side": sign * side,
        "tilt_torque": sign * tilt_torque,
        "tilt_command": sign * (side + tilt_torque / robot.tilt_kp) / robot.tilt_range,
        "drive_command": omega / robot.drive_no_load_speed + robot.drive_friction / robot.drive_stall_torque,
        "floor_torque": sign * floor_torque,
        "residual": residual,
        "momentum": H * np.array([sign, 1.0, sign]),  # a pseudovector: mirrored in y, its x and z flip
        "pendulum_centre": r * np.array([1.0, sign, 1.0]),
    }


# --------------------------------------------------------------- trajectories


# ------------------------------------------- beyond the paper: the offset pendulum (36)-(38)


def pose_vertical_inertia(masses, izz, offsets):
    """Ipz(pose) = sum_b [Izz_b + m_b |(x_b - O)_h|^2]: the inertia about the vertical through the
    ball centre O of the bodies that precess with the frame (yoke, pendulum) at their pose, from
    their masses, their own inertia about the world vertical through their centres (``izz``) and
    their centres' offsets from O (``offsets``, (n, 3) or (n, 2): the horizontal part counts)."""
    offsets = np.asarray(offsets, float)
    return float(np.sum(np.asarray(izz, float) + np.asarray(masses, float) * np.sum(offsets[:, :2] ** 2, axis=1)))


def accrued_momentum_rate(mass, com_offset, centre_acceleration):
    """(36)'s source: M [(G - O) x a_O]_Z, the rate at which the vertical angular momentum about
    the ball centre O (velocities relative to O) changes while O accelerates with its centre of
    mass G off O (the pendulum swung forward to drive, or sideways to hold a lean), in the
    paper's sign (H_Z = I0 omega sin(theta) - Omega J). Arrays of (..., 3) alike."""
    g, a = np.asarray(com_offset, float), np.asarray(centre_acceleration, float)
    return mass * (g[..., 0] * a[..., 1] - g[..., 1] * a[..., 0])


def exact_precession_rate(omega, theta, I, I0, Ipz, accrued=0.0):
    """(38) Omega = (I0 omega sin(theta) - H_acc) / J(theta), J with the pose's Ipz: (15) with
    the vertical momentum the robot accrued, H_acc = integral of (36)'s source from rest (0 for
    a robot whose centre of mass stays at the ball centre: then (15) exactly)."""
    return (I0 * omega * np.sin(theta) - accrued) / vertical_inertia(theta, I, I0, Ipz)


def exact_path_radius(omega, theta, radius, I, I0, Ipz, accrued=0.0):
    """(38)'s radius, omega R cos(theta) / Omega: (17) when ``accrued`` is 0."""
    return ball_speed(omega, theta, radius) / exact_precession_rate(omega, theta, I, I0, Ipz, accrued)


@dataclass(frozen=True)
class AccelerationProfile:
    """(19-21) omega_dot = a for 0 <= t <= Ta, else 0; omega = a min(t, Ta)."""

    accel: float = 1.0  # rad/s^2
    accel_time: float = 1.0  # s

    def omega(self, t):
        return self.accel * np.minimum(np.asarray(t, float), self.accel_time)

    def omega_dot(self, t):
        t = np.asarray(t, float)
        return np.where(t <= self.accel_time, self.accel, 0.0)

    def angle(self, t):
        """Rolled angle q(t) = integral of omega."""
        t = np.asarray(t, float)
        ta, a = self.accel_time, self.accel
        return np.where(t <= ta, 0.5 * a * t**2, 0.5 * a * ta**2 + a * ta * (t - ta))


def trajectory(t, k, theta, radius, profile: AccelerationProfile = AccelerationProfile()):
    """(22-25) heading phi(t) and position (x, y) for Omega = k omega, from the origin heading +x.

    Closed form: phi = k q(t) with q the rolled angle, and since
    dx/dphi = R cos(theta) cos(phi) / k the path is the circle
    x = (R cos(theta)/k) sin(phi), y = (R cos(theta)/k) (1 - cos(phi)),
    exact for any omega(t) that starts from rest.  Returns (phi, x, y).
    """
    phi = k * profile.angle(t)
    r = radius * np.cos(theta) / k
    return phi, r * np.sin(phi), r * (1.0 - np.cos(phi))


def trajectory_quadrature(
    t_end, k, theta, radius, profile: AccelerationProfile = AccelerationProfile(), panels: int = 4000, order: int = 10
):
    """(25) by composite Gauss-Legendre quadrature of x' = omega R cos(theta) cos(phi),
    the check of :func:`trajectory` (the paper used adaptive Gauss-Kronrod).

    Panels are split at Ta, where omega_dot jumps.  Returns (x, y) at t_end.
    """
    nodes, weights = np.polynomial.legendre.leggauss(order)
    edges = np.unique(
        np.concatenate(
            [
                np.linspace(0, min(t_end, profile.accel_time), panels // 4 + 1),
                np.linspace(min(t_end, profile.accel_time), t_end, panels + 1),
            ]
        )
    )
    a, b = edges[:-1, None], edges[1:, None]
    tt = 0.5 * (b - a) * nodes[None, :] + 0.5 * (a + b)
    ww = 0.5 * (b - a) * weights[None, :]
    phi = k * profile.angle(tt)
    v = profile.omega(tt) * radius * np.cos(theta)
    return float(np.sum(ww * v * np.cos(phi))), float(np.sum(ww * v * np.sin(phi)))


# ----------------------------------------------------------------------- slip


def needed_friction_torque(omega_dot, theta, I, I0, Ipz=0.0):
    """(27) vertical friction torque for the kinematic path: Tz = omega_dot sin(theta) (J - I0)."""
    return omega_dot * np.sin(theta) * (vertical_inertia(theta, I, I0, Ipz) - I0)


def lateral_friction_share(omega, omega_dot, theta, radius, g=GRAVITY, k=None):
    """(29-31) mu_a = sqrt((R omega_dot cos)^2 + (omega^2 R sin cos)^2) / g on the kinematic path.

    ``k``: precession gain Omega = k omega of another path (e.g. the dynamic
    one, :func:`precession_gain`); the centripetal term is v Omega = k omega^2 R cos.
    The default k = sin(theta) is the paper's kinematic path.
    """
    s, c = np.sin(theta), np.cos(theta)
    k = s if k is None else k
    return np.hypot(radius * omega_dot * c, k * omega**2 * radius * c) / g


def patch_torque_capacity(mu_T, mass, diameter, g=GRAVITY):
    """(33) uniform-pressure circular patch: Tz_max = mu_T m g d / 3."""
    return mu_T * mass * g * diameter / 3.0


def necessary_patch_diameter(Tz, mu, mu_a, mass, g=GRAVITY, boundary: str = "linear"):
    """Smallest patch diameter that supplies Tz without slip.

    ``boundary="linear"``: the paper's (35) with its budget (28) mu_a + mu_T <= mu,
    d = 3 |Tz| / (m g (mu - mu_a)).  ``boundary="elliptic"``: MuJoCo's elliptic
    cone (mu_a/mu)^2 + (Tz / (mu d/3 m g))^2 <= 1, d = 3 |Tz| / (m g sqrt(mu^2 - mu_a^2)).
    Infinite where mu_a >= mu (the lateral force alone exhausts friction).
    """
    mu, mu_a = np.asarray(mu, float), np.asarray(mu_a, float)
    if boundary == "linear":
        margin = mu - mu_a
    elif boundary == "elliptic":
        margin = np.sqrt(np.clip(mu**2 - mu_a**2, 0.0, None)) * (mu_a < mu)
    else:
        raise ValueError(f"boundary must be 'linear' or 'elliptic', got {boundary!r}")
    with np.errstate(divide="ignore"):
        d = np.where(margin > 0, 3.0 * np.abs(Tz) / (mass * g * np.where(margin > 0, margin, 1.0)), np.inf)
    return d if d.ndim else float(d)


def onset_diameters(mu, omega, omega_dot, theta, robot: RobotParams = RobotParams(), Ipz: float = 0.0):
    """(elliptic, linear) necessary patch diameter (m) for the paper's manoeuvre:
    the torque (27) with the lateral share (29-31) at (omega, omega_dot), lean theta."""
    I0, I = robot.shell_axial_inertia, robot.shell_transverse_inertia
    tz = needed_friction_torque(omega_dot, theta, I, I0, Ipz)
    mua = lateral_friction_share(omega, omega_dot, theta, robot.radius)
    return (
        necessary_patch_diameter(tz, mu, mua, robot.total_mass, boundary="elliptic"),
        necessary_patch_diameter(tz, mu, mua, robot.total_mass, boundary="linear"),
    )


def lateral_share_limit_speed(mu, omega_dot, theta, radius, g=GRAVITY, k=None):
    """Rolling rate omega at which mu_a (29-31) reaches mu: slip must start there.

    Solves (R omega_dot c)^2 + (k omega^2 R c)^2 = (mu g)^2 (k = sin(theta) on
    the kinematic path); nan if the forward acceleration alone exceeds mu g.
    """
    s, c = np.sin(theta), np.cos(theta)
    k = s if k is None else k
    rest = (mu * g) ** 2 - (radius * omega_dot * c) ** 2
    return np.where(rest >= 0, np.sqrt(np.sqrt(np.clip(rest, 0, None)) / (radius * k * c)), np.nan)


# -------------------------------------------------------------- paper numbers


def paper_numbers(
    robot: RobotParams = RobotParams(), theta: float = 0.2, mu: float = 0.2, omega: float = 1.0, omega_dot: float = 1.0
) -> list[tuple[str, float, float, str]]:
    """The paper's reference numbers recomputed: (name, computed, paper, unit)."""
    R, I0, I, m = robot.radius, robot.shell_axial_inertia, robot.shell_transverse_inertia, robot.total_mass
    Ipz = robot.pendulum_vertical_inertia
    mu_a = lateral_friction_share(omega, omega_dot, theta, R)
    rows = []
    rows.append(("kinematic path radius R/tan(theta)", kinematic_path_radius(theta, R), 1.1, "m"))
    rows.append(("dynamic vs kinematic radius, shell", 100 * (radius_ratio(theta, I, I0) - 1), 17.0, "%"))
    rows.append(("dynamic vs kinematic radius, with Ipz", 100 * (radius_ratio(theta, I, I0, Ipz) - 1), 41.0, "%"))
    tz0 = needed_friction_torque(omega_dot, theta, I, I0)
    tz1 = needed_friction_torque(omega_dot, theta, I, I0, Ipz)
    rows.append(("needed friction torque, shell", 1e3 * tz0, 2.17, "mN m"))
    rows.append(("needed friction torque, with Ipz", 1e3 * tz1, 5.15, "mN m"))
    rows.append(("lateral friction share mu_a", mu_a, float("nan"), "-"))
    for label, tz, paper in (("shell", tz0, 0.75), ("with Ipz", tz1, 1.76)):
        rows.append(
            (f"necessary patch diameter (35), {label}", 1e3 * necessary_patch_diameter(tz, mu, mu_a, m), paper, "mm")
        )
        rows.append(
            (
                f"necessary patch diameter, elliptic cone, {label}",
                1e3 * necessary_patch_diameter(tz, mu, mu_a, m, boundary="elliptic"),
                float("nan"),
                "mm",
            )
        )
    rows.append(("pendulum Ipz = I_p + m_p l^2", Ipz, 0.015, "kg m^2"))
    return rows


def format_paper_numbers(rows) -> str:
    lines = ["| quantity | computed | paper | unit |", "|---|---|---|---|"]
    for name, value, paper, unit in rows:
        p = "–" if math.isnan(paper) else f"{paper:g}"
        lines.append(f"| {name} | {value:.4g} | {p} | {unit} |")
    return "\n".join(lines)


def main(argv=None):
    from gimball_env.cli import ArgumentParser

    ArgumentParser(
        prog="python -m gimball_env.analytic",
        description="Print the paper's reference numbers (sections 2-5) recomputed from RobotParams() with the "
        "analytic models of this module: precession gains, friction torques, necessary patch diameters.",
    ).parse_args(argv)
    robot = RobotParams()
    print("GimBall: the paper's reference numbers recomputed from RobotParams()")
    print(
        f"(R = {robot.radius} m, m = {robot.total_mass} kg, I0 = {robot.shell_axial_inertia} kg m^2, "
        f"I/I0 = {robot.shell_inertia_ratio}; theta = 0.2 rad, mu = 0.2, omega = 1 rad/s, omega_dot = 1 rad/s^2)\n"
    )
    print(format_paper_numbers(paper_numbers(robot)))
    print("\nThe paper's patch diameters are ~1.5 % above what (35) gives: its inputs were rounded (docs/physics.md).")


if __name__ == "__main__":
    main()
