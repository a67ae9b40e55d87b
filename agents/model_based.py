"""The oracle: the analytic precession models plus simple feedback, planning with the feasible speed profile.

- Speed: the episode's feasible speed profile (:mod:`gimball_env.reference`:
  the friction ellipse at the floor's mu, the patch's torsion, the lean the
  pendulum can hold, the pendulum's acceleration limit, forward and backward
  passes). The env computes it from the path, the contact model and the
  floor's map (friction zones included), so the controller is given mu and
  the map through it (``env.reference``); it drives ``speed_scale`` times the
  profile ``LOOKAHEAD_S`` seconds ahead of the closest path sample (the drive's lag).
- Drive: the motor's back-EMF makes u = v / (R omega0) the steady command,
  plus proportional feedback on speed.
- Curvature: pure pursuit on the path preview point 1 m ahead (observation).
- Lean from curvature: the kinematic relation (6) tan(lean) = R kappa for a
  patch, the dynamic one (17) for a point contact
  (``gimball_env.reference.lean_for_curvature``).
- Tilt from lean: the steady lean under a side tilt beta of the pendulum,
  lean = sin(beta) / (1 + v^2 / V0^2), measured on the model
  (``python -m agents.model_based --calibrate``), plus PD feedback on lean,
  its gains scaled with the same factor 1 + v^2 / V0^2 (gain scheduling);
  on a robot whose pendulum's centre of mass lies off its rod along the axle
  (``robot_randomization``), beta less atan(offset / l), the tilt that offset
  amounts to.

It computes no speed limit of its own: the profile is the one definition.

    python -m agents.evaluate --policy model-based
"""

from __future__ import annotations

import math

import numpy as np

from gimball_env.env import OBS_NAMES
from gimball_env.reference import ACCEL_MARGIN, SIN_BETA_MAX, V0_SQ, lean_for_curvature, pendulum_acceleration_limit

REFERENCE_SPEED = 0.7  # m/s at which the lean gains k_lean, k_lean_rate apply as given
LOOKAHEAD_S = 0.6  # s: the speed set-point is the profile this far ahead at the current speed (the drive lags)
MIN_LOOKAHEAD_SPEED = 0.3  # m/s: ... at least at this speed (from rest the profile starts at 0)
_I = {n: i for i, n in enumerate(OBS_NAMES)}

__all__ = ["ModelBasedController", "lean_for_curvature", "calibrate"]


class ModelBasedController:
    name = "model-based"

    def __init__(
        self,
        speed_scale: float = 1.0,
        k_lean: float = 0.5,
        k_lean_rate: float = 0.6,
        k_speed: float = 0.5,
        lookahead_index: int = 1,
        follow: str = "profile",
        told_robot: bool = True,
    ):
        """``speed_scale``: drive this multiple of the profile. ``follow="target"``: drive the
        task's target speed everywhere instead, as a controller told nothing of the floor would
        (for comparisons: benchmarks/reward_order.py).  ``told_robot``: plan with the episode's
        robot (``env.robot``: the drawn one under ``robot_randomization``), else with the
        nominal one (``env.task.robot``), as a controller built from the datasheet would."""
        if follow not in ("profile", "target"):
            raise ValueError(f"follow must be 'profile' or 'target', got {follow!r}")
        if not isinstance(told_robot, bool):
            raise TypeError(f"told_robot must be True or False, got {told_robot!r}")
        self.told_robot = told_robot
        self.name = "model-based" if told_robot else "model-based-nominal"
        self.speed_scale, self.k_lean, self.k_lean_rate, self.k_speed = speed_scale, k_lean, k_lean_rate, k_speed
        self.follow = follow
        self._v_target = 0.0  # follow="target": the ramp from rest to the target speed
        self.look = lookahead_index  # preview point: 0.5, 1.0, 1.5, 2.0 m

    def reset(self, env):
        self._v_target = 0.0

    def __call__(self, obs, env):
        robot = env.robot if self.told_robot else env.task.robot
        R, w0 = robot.radius, robot.drive_no_load_speed
        v = obs[_I["forward_speed"]]
        lean, lean_rate = obs[_I["lean"]], obs[_I["lean_rate"]]
        x = obs[_I["preview_x_0.5m"] + 2 * self.look]
        y = obs[_I["preview_y_0.5m"] + 2 * self.look]
        kappa = 2.0 * y / max(x * x + y * y, 1e-6)  # pure pursuit
        # speed: the feasible profile a little ahead (the drive lags), scaled
        profile = env.reference.speed
        ahead = int(max(v, MIN_LOOKAHEAD_SPEED) * LOOKAHEAD_S / 0.01)
        if self.follow == "profile":
            v_des = self.speed_scale * float(profile[min(env.path_index + ahead, len(profile) - 1)])
        else:  # the target, reached from rest at the profile's acceleration bound (else the pendulum flips)
            step = ACCEL_MARGIN * pendulum_acceleration_limit(robot) * env.dt
            self._v_target = v_des = min(env.target_speed, self._v_target + step)
        u_drive = v_des / (R * w0) + self.k_speed * (v_des - v)
        # tilt: steady map lean -> pendulum side angle, plus PD on lean
        lean_des = lean_for_curvature(kappa, env.contact.model, robot)
        # the lean's steady gain falls as 1 / (1 + v^2 / V0^2): scale the feedback with it, so the
        # lightly damped lean mode (a tilt step at 1 m/s rings with a period of about 1.4 s) is damped at every speed
        stiff = 1.0 + v * v / V0_SQ
        gain = stiff / (1.0 + REFERENCE_SPEED**2 / V0_SQ)
        s = lean_des * stiff + gain * (self.k_lean * (lean_des - lean) - self.k_lean_rate * lean_rate)
        beta = math.asin(float(np.clip(s, -SIN_BETA_MAX, SIN_BETA_MAX)))
        # a pendulum whose centre of mass lies off its rod along the axle hangs as if tilted by
        # atan(offset / l): tilt back by that much (0 on the nominal robot; robot_randomization)
        beta -= math.atan2(robot.pendulum_offset_y, robot.pendulum_length)
        return np.array([np.clip(u_drive, -1, 1), np.clip(beta / robot.tilt_range, -1, 1)], np.float32)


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
    ap.add_argument(
        "--calibrate", action="store_true", help="fit the lean constant V0^2 from steady turns and print it"
    )
    args = ap.parse_args(argv)
    if not args.calibrate:
        ap.print_help()
        return None
    return calibrate()


if __name__ == "__main__":
    main()
