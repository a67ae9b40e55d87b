"""Timestep / integrator / solref convergence study for the full GimBall model.

Runs the same open-loop manoeuvres under every integrator and several steps h
(solref = 2h), against a fine RK4 reference, and prints a markdown table of the
quantities the project reports: steady lean and turning radius in a turn
(point and patch contact), the patch radius against the kinematic R/tan(lean),
the no-slip floor of straight rolling, and cost per simulated second.

    python benchmarks/convergence_study.py [--out benchmarks/results/convergence.md]

The defaults in ``gimball_env.params.SimParams`` follow from this table.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import mujoco
import numpy as np

from gimball_env.contact import SlipMeter, axle_kinematics, shell_frame
from gimball_env.model import build_model
from gimball_env.params import ContactParams, RobotParams, SimParams

T_END = 20.0
WINDOW = (12.0, 20.0)


def turn(contact: ContactParams, sim: SimParams, drive=0.5, tilt=0.5):
    """Constant drive from rest, tilt eased in over t in [2, 4] s."""
    m = build_model(RobotParams(), contact, sim)
    d = mujoco.MjData(m)
    meter = SlipMeter(m)
    h = m.opt.timestep
    n = int(round(T_END / h))
    leans, yaws, speeds, slips = [], [], [], []
    t0 = time.perf_counter()
    for i in range(n):
        t = i * h
        d.ctrl[0] = drive
        d.ctrl[1] = tilt * min(1.0, max(0.0, (t - 2.0) / 2.0))
        mujoco.mj_step(m, d)
        if WINDOW[0] <= t < WINDOW[1]:
            _, axle, _, w = shell_frame(d.qpos, d.qvel)
            _, lean, yaw, _ = axle_kinematics(axle, w)
            yaws.append(yaw)
            leans.append(lean)
            speeds.append(np.hypot(*d.qvel[:2]))
            slips.append(meter(d).slip_speed)
    wall = time.perf_counter() - t0
    lean, yaw, speed = np.mean(leans), np.mean(yaws), np.mean(speeds)
    return dict(
        lean=lean,
        radius=speed / yaw,
        kin_radius=RobotParams().radius / np.tan(lean),
        slip=np.mean(slips),
        xy=d.qpos[:2].copy(),
        warn=int(d.warning.number.sum()),
        cost=wall / T_END,
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="benchmarks/results/convergence.md")
    ap.add_argument("--steps", default="0.5,1,2,4,4.1666667,5,6.25", help="timesteps in ms")
    ap.add_argument("--integrators", default="Euler,implicitfast,RK4", help="MuJoCo integrators")
    args = ap.parse_args()
    steps = [float(s) * 1e-3 for s in args.steps.split(",")]
    point = ContactParams("point", friction=0.5)
    patch = ContactParams("patch", friction=0.5, patch_diameter=0.02)
    ref = {name: turn(c, SimParams(2.5e-4, "RK4")) for name, c in (("point", point), ("patch", patch))}
    rows = []
    for integ in args.integrators.split(","):
        for h in steps:
            sim = SimParams(h, integ)
            p, q = turn(point, sim), turn(patch, sim)
            rows.append(
                (
                    integ,
                    h * 1e3,
                    100 * (p["lean"] / ref["point"]["lean"] - 1),
                    100 * (p["radius"] / ref["point"]["radius"] - 1),
                    1e3 * np.linalg.norm(p["xy"] - ref["point"]["xy"]),
                    1e3 * p["slip"],
                    100 * (q["lean"] / ref["patch"]["lean"] - 1),
                    100 * (q["radius"] / q["kin_radius"] - 1),
                    1e3 * q["slip"],
                    p["warn"] + q["warn"],
                    1e3 * (p["cost"] + q["cost"]) / 2,
                )
            )
            print(rows[-1], flush=True)
    head = (
        "| integrator | h (ms) | point: lean err % | point: radius err % | point: pos. err at 20 s (mm) "
        "| point: slip floor (mm/s) | patch: lean err % | patch: r / (R/tan lean) - 1 (%) "
        "| patch: slip floor (mm/s) | warnings | wall ms per sim s |"
    )
    lines = [
        "# Convergence study (full robot, solref = 2h, mu = 0.5, drive 0.5, tilt 0.5)",
        "",
        f"Reference: RK4 at h = 0.25 ms. Point reference: lean {ref['point']['lean']:.4f} rad, "
        f"radius {ref['point']['radius']:.4f} m. Patch (d = 20 mm) reference: lean "
        f"{ref['patch']['lean']:.4f} rad, radius {ref['patch']['radius']:.4f} m "
        f"(R/tan lean = {ref['patch']['kin_radius']:.4f} m).",
        "Averages over t in [12, 20] s. Produced by `python benchmarks/convergence_study.py`"
        + (f" `--steps {args.steps}`" if args.steps != ap.get_default("steps") else "")
        + (f" `--integrators {args.integrators}`" if args.integrators != ap.get_default("integrators") else "")
        + ".",
        "",
        head,
        "|" + "---|" * 11,
    ]
    for r in rows:
        lines.append(
            f"| {r[0]} | {r[1]:g} | {r[2]:+.2f} | {r[3]:+.2f} | {r[4]:.1f} | {r[5]:.2f} | {r[6]:+.2f} "
            f"| {r[7]:+.2f} | {r[8]:.2f} | {r[9]} | {r[10]:.0f} |"
        )
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
