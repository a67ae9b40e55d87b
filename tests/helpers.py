"""Open-loop runs of the bare GimBall model shared by the physics tests."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from gimball_env.contact import SlipMeter, axle_kinematics, shell_frame
from gimball_env.model import build_model
from gimball_env.params import ContactParams, RobotParams, SimParams


def open_loop(drive, tilt, seconds, contact=ContactParams(friction=1.0), robot=RobotParams(),
              sim=SimParams(), tilt_start=3.0, tilt_ramp=3.0, window=5.0):
    """Constant drive from rest, tilt eased in; averages over the last ``window`` s.

    Returns lean (rad, + left), its peak-to-peak, speed (m/s), yaw rate (rad/s),
    radius = speed / yaw rate (m), mean slip speed (m/s), final qpos, slip history.
    """  # fmt: skip
    m = build_model(robot, contact, sim)
    d = mujoco.MjData(m)
    meter = SlipMeter(m)
    h = m.opt.timestep
    leans, speeds, yaws, slips = [], [], [], []
    all_slips = []
    for i in range(int(round(seconds / h))):
        t = i * h
        d.ctrl[0] = drive(t) if callable(drive) else drive
        d.ctrl[1] = tilt * min(1.0, max(0.0, (t - tilt_start) / tilt_ramp))
        mujoco.mj_step(m, d)
        s = meter(d)
        all_slips.append(s.slip_speed)
        if t >= seconds - window:
            _, a, _, w = shell_frame(d.qpos, d.qvel)
            _, lean, yaw_rate, _ = axle_kinematics(a, w)
            leans.append(lean)
            speeds.append(math.hypot(d.qvel[0], d.qvel[1]))
            yaws.append(yaw_rate)
            slips.append(s.slip_speed)
    lean, speed, yaw = np.mean(leans), np.mean(speeds), np.mean(yaws)
    return {
        "lean": lean,
        "lean_ptp": np.ptp(leans),
        "speed": speed,
        "yaw_rate": yaw,
        "radius": speed / yaw if yaw else math.inf,
        "slip": np.mean(slips),
        "qpos": d.qpos.copy(),
        "qvel": d.qvel.copy(),
        "slips": np.array(all_slips),
        "warnings": int(d.warning.number.sum()),
    }
