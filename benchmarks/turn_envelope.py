"""How hard can GimBall turn? Steady open-loop turns on a high-friction floor.

    python benchmarks/turn_envelope.py   # -> benchmarks/results/turn_envelope.md

For each drive command (straight-line speed v) and side tilt (share of the
tilt range), the robot drives, then eases the tilt in and holds it; over the
last 7.5 s of a 20 s run it reports the speed, the path curvature (yaw rate /
speed), the lean and the lateral acceleration speed x yaw rate in g. With
mu = 2 nothing slides, so the lateral acceleration at full tilt is the most
the pendulum can lean the robot for: a floor with mu above it never makes
the robot slide in a steady turn, one below it does.
"""

from __future__ import annotations

from itertools import product
from pathlib import Path

import gymnasium as gym
import numpy as np

import gimball_env  # noqa: F401
from gimball_env.params import GRAVITY

SPEEDS = (0.6, 0.8, 1.0)  # m/s, straight-line speed of the drive command
TILTS = (0.4, 0.6, 0.8, 1.0)  # share of the tilt range
OUT = Path(__file__).resolve().parent / "results" / "turn_envelope.md"


def steady_turn(contact: str, v: float, tilt: float) -> dict:
    env = gym.make("GimBall-v0", contact_model=contact, friction=2.0, path="circle", max_path_error=100.0)
    u = env.unwrapped
    env.reset(seed=0)
    cmd = v / u.robot.top_speed
    names = u.obs_names
    i_v, i_yaw, i_lean = names.index("forward_speed"), names.index("yaw_rate"), names.index("lean")
    rows = []
    for i in range(400):  # 20 s: drive, ease the tilt in over 3-6 s, hold
        obs, *_ = env.step([cmd, tilt * min(1.0, max(0.0, (i - 60) / 60))])
        if i >= 250:
            rows.append((obs[i_v], obs[i_yaw], obs[i_lean]))
    env.close()
    speed, yaw, lean = np.mean(rows, axis=0)
    return {"speed": speed, "curvature": yaw / speed, "lean": lean, "a_lat_g": speed * yaw / GRAVITY}


def main():
    lines = [
        "# Steady turns (`python benchmarks/turn_envelope.py`)\n",
        "mu = 2 (no sliding); drive command for the straight-line speed v, side tilt as a share of the tilt range.\n",
        "| contact | v command (m/s) | tilt | speed (m/s) | curvature (1/m) | lean (rad) | lateral acceleration (g) |",
        "|---|---|---|---|---|---|---|",
    ]
    full = []
    for contact, v, tilt in product(("point", "patch"), SPEEDS, TILTS):
        r = steady_turn(contact, v, tilt)
        if tilt == TILTS[-1]:
            full.append(r["a_lat_g"])
        lines.append(
            f"| {contact} | {v:g} | {tilt:g} | {r['speed']:.3f} | {r['curvature']:.3f} | {r['lean']:.3f} "
            f"| {r['a_lat_g']:.3f} |"
        )
        print(lines[-1], flush=True)
    lines.append(
        f"\nAt full tilt the lateral acceleration is {min(full):.3f}-{max(full):.3f} g over these speeds "
        "and both contact models."
    )
    OUT.write_text("\n".join(lines) + "\n")
    print(lines[-1].strip(), f"\nwrote {OUT}")


if __name__ == "__main__":
    main()
