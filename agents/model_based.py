"""A non-learning baseline: the analytic precession models plus simple feedback.

- Curvature: pure pursuit on the path preview point 1 m ahead (observation).
- Lean from curvature: the kinematic relation (6) tan(lean) = R kappa for a
  patch, the dynamic one (17) for a point contact (solved for the lean, with
  the pendulum's own inertia as Ipz).
- Tilt from lean: the steady lean under a side tilt beta of the pendulum,
  lean = sin(beta) / (1 + v^2 / V0^2), measured on the model
  (``python -m agents.model_based --calibrate``), plus PD feedback on lean,
  its gains scaled with the same factor 1 + v^2 / V0^2 (gain scheduling).
- Speed from the friction budget: the lateral share (29-31) v^2 kappa / g stays
  below ``budget`` * mu, and the drive command is rate-limited so that the
  forward acceleration stays below ``budget`` times the smaller of mu g and
  the pendulum's limit m_p g l / (R (m + I0 / R^2)) (the acceleration that
  needs the pendulum held horizontal; beyond it the pendulum swings over).
  It knows mu: the episode's floor, and on a floor with friction zones the
  map (``env.friction_at``): the lowest mu over the 3 m of path ahead for the
  speed, over the next 0.5 m for the acceleration.
- Speed from the lean limit: at most the speed at which the needed lean is
  ``LEAN_MARGIN`` of the steady lean at full tilt, sin(beta_max) / (1 + v^2 / V0^2).
- Drive: the motor's back-EMF makes u = v / (R omega0) the steady command,
  plus proportional feedback on speed.

    python -m agents.evaluate --policy model-based
"""

from __future__ import annotations

import math

import numpy as np

from gimball_env import analytic as an
from gimball_env.env import OBS_NAMES
from gimball_env.params import GRAVITY

V0_SQ = 0.2346  # m^2/s^2, fitted by --calibrate on RobotParams() (see module docstring)
SIN_BETA_MAX = 0.985  # largest side tilt used, sin(beta)
LEAN_MARGIN = 0.8  # plan speeds for at most this share of the largest steady lean
REFERENCE_SPEED = 0.7  # m/s at which the lean gains k_lean, k_lean_rate apply as given
_I = {n: i for i, n in enumerate(OBS_NAMES)}


def lean_for_curvature(kappa: float, contact_model: str, robot) -> float:
    """The lean that turns on curvature ``kappa`` (1/m, signed)."""
    R, I0, I = robot.radius, robot.shell_axial_inertia, robot.shell_transverse_inertia
    k = abs(kappa)
    if k < 1e-9:
        return 0.0
    if contact_model == "patch":
        lean = math.atan(R * k)  # (6)
    else:
        # (17): 1/r = I0 sin / (R cos J(lean)); fixed point on tan(lean) = R k J / I0
        lean = math.atan(R * k)
        for _ in range(8):
            J = float(an.vertical_inertia(lean, I, I0, robot.pendulum_inertia))
            lean = math.atan(R * k * J / I0)
    return math.copysign(lean, kappa)


class ModelBasedController:
    name = "model-based"

    def __init__(self, budget: float = 0.5, k_lean: float = 0.5, k_lean_rate: float = 0.6,
                 k_speed: float = 0.5, lookahead_index: int = 1):  # fmt: skip
        self.budget, self.k_lean, self.k_lean_rate, self.k_speed = budget, k_lean, k_lean_rate, k_speed
        self.look = lookahead_index  # preview point: 0.5, 1.0, 1.5, 2.0 m
        self.u_drive = 0.0

    def reset(self, env):
        self.u_drive = 0.0

    def __call__(self, obs, env):
        robot = env.robot
        R, w0 = robot.radius, robot.drive_no_load_speed
        # the friction it plans with: the floor's, or on a floor with friction zones the lowest
        # over the path ahead (it is given the map: env.friction_at), for the acceleration the
        # lowest over the next 0.5 m
        mu = mu_here = env.contact.friction
        if env.task.friction_zones is not None:
            ahead_pts = env.path.points[env._hint : env._hint + 300 : 10]
            if len(ahead_pts):
                mu_path = env.friction_at(ahead_pts)
                mu, mu_here = float(mu_path.min()), float(mu_path[:6].min())
        v = obs[_I["forward_speed"]]
        lean, lean_rate = obs[_I["lean"]], obs[_I["lean_rate"]]
        x = obs[_I["preview_x_0.5m"] + 2 * self.look]
        y = obs[_I["preview_y_0.5m"] + 2 * self.look]
        kappa = 2.0 * y / max(x * x + y * y, 1e-6)  # pure pursuit
        # speed from the friction budget over the path ahead
        ahead = env.path.curvature[env._hint : env._hint + 300]
        k_max = max(abs(kappa), float(np.abs(ahead).max()) if len(ahead) else 0.0, 1e-6)
        v_des = min(env.target_speed, math.sqrt(self.budget * mu * GRAVITY / k_max))
        # ... and from the lean the pendulum can hold at speed v: sin(beta_max) / (1 + v^2 / V0^2)
        lean_need = abs(lean_for_curvature(k_max, env.contact.model, robot))
        v_des = min(v_des, math.sqrt(V0_SQ * max(0.0, LEAN_MARGIN * SIN_BETA_MAX / lean_need - 1.0)))
        # drive: steady command + feedback, rate-limited to the acceleration budget
        u = v_des / (R * w0) + self.k_speed * (v_des - v)
        a_pend = robot.pendulum_gravity_torque / (R * (robot.total_mass + robot.shell_axial_inertia / R**2))
        du_max = self.budget * min(mu_here * GRAVITY, a_pend) / (R * w0) * env.dt
        self.u_drive += float(np.clip(u - self.u_drive, -du_max, du_max))
        # tilt: steady map lean -> pendulum side angle, plus PD on lean
        lean_des = lean_for_curvature(kappa, env.contact.model, robot)
        # the lean's steady gain falls as 1 / (1 + v^2 / V0^2): scale the feedback with it, so the
        # lightly damped lean mode (a tilt step at 1 m/s rings with a period of about 1.4 s) is damped at every speed
        stiff = 1.0 + v * v / V0_SQ
        gain = stiff / (1.0 + REFERENCE_SPEED**2 / V0_SQ)
        s = lean_des * stiff + gain * (self.k_lean * (lean_des - lean) - self.k_lean_rate * lean_rate)
        beta = math.asin(float(np.clip(s, -SIN_BETA_MAX, SIN_BETA_MAX)))
        return np.array([np.clip(self.u_drive, -1, 1), np.clip(beta / robot.tilt_range, -1, 1)], np.float32)


def calibrate():
    """Fit V0^2 in lean = sin(beta) / (1 + v^2/V0^2) from open-loop steady turns
    (:func:`gimball_env.validation.open_loop`: 16 s from rest, mu = 1, the last 5 s averaged)."""
    from gimball_env.params import RobotParams
    from gimball_env.validation import open_loop

    robot = RobotParams()
    xs, ys = [], []
    for ud in (0.15, 0.25, 0.35, 0.5, 0.7):
        for ut in (0.1, 0.3):
            r = open_loop(ud, ut, 16.0, robot=robot, window=5.0)
            beta = ut * robot.tilt_range
            # sin(beta)/lean - 1 = v^2 / V0^2
            xs.append(r["speed"] ** 2)
            ys.append(math.sin(beta) / r["lean"] - 1.0)
    xs, ys = np.array(xs), np.array(ys)
    v0sq = float(np.sum(xs * xs) / np.sum(xs * ys))
    print(f"V0^2 = {v0sq:.4f} m^2/s^2 (least squares through the origin over {len(xs)} steady turns)")
    return v0sq


def main(argv=None):
    from gimball_env.cli import ArgumentParser

    ap = ArgumentParser(prog="python -m agents.model_based", description=__doc__.splitlines()[0])
    ap.add_argument("--calibrate", action="store_true", help="fit the lean constant V0^2 from steady turns and print it")
    args = ap.parse_args(argv)
    if not args.calibrate:
        ap.print_help()
        return None
    return calibrate()


if __name__ == "__main__":
    main()
