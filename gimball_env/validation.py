"""Does the simulation agree with the paper?  MuJoCo against the analytic models.

Experiments (each a function returning numbers):

1. :func:`figure5` -- the paper's run (theta = 0.2, 1 rad/s^2 for 1 s, then
   1 rad/s to t = 100 s) on the lean rig for several I/I0 and once with the
   pendulum's Ipz, against the dynamic closed form (19-25); plus the error's
   scaling with the timestep.
2. :func:`radius_ratio_table` -- steady r_dynamic / r_kinematic against (18).
3. :func:`patch_to_kinematic` -- a patch holds the kinematic path (Omega/omega
   = sin theta); as d -> 0 the path returns to the dynamic one.
4. :func:`slip_onset_table` -- smallest patch diameter without spin slip during
   the acceleration, by bisection, against the elliptic-cone boundary and the
   paper's linear (35).
5. :func:`figure6_data` -- necessary patch diameter against ball speed.
6. :func:`free_robot` -- the full GimBall model (not the rig) turning at
   constant lean and speed, against (17) with the model's own inertias (point)
   and (6) (patch).
7. :func:`lean_limit_speed` -- the speed at which the steady lean at full tilt
   falls through 0.2 rad (the pendulum's limit), from :func:`open_loop` runs.
8. :func:`exact_turn_grid` -- beyond the paper: the free robot's steady turns across
   drive x tilt commands against (17) with the worst-case and the pose's Ipz and
   the exact steady turn (39)-(41).
9. :func:`transients` -- the precession rate through an acceleration at a held tilt
   and a tilt step, against (13) with each Ipz and (38).
10. :func:`slip_budget` -- (27) and (35) with the exact Ipz against the worst case,
    and the rig's onsets measured with it.

``python -m gimball_env.validation [--quick] [--out docs/validation]`` prints
the tables, writes ``results.md``, ``results.json`` and the PNGs.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import mujoco
import numpy as np

from gimball_env import analytic as an
from gimball_env.cli import ArgumentParser, console_entry, UsageError, run as run_cli
from gimball_env.files import atomic_write, atomic_write_text
from gimball_env.params import ContactParams, RobotParams, SimParams
from gimball_env.rig import RIG_SIM, RigConfig, run_rig, slip_onset_diameter

ROBOT = RobotParams()
IPZ = ROBOT.pendulum_vertical_inertia  # the paper's worst-case scalar, 0.015 kg m^2
POINT = ContactParams("point", friction=1.0)  # ideal point contact; mu high enough never to slide


# --------------------------------------------------------------- experiment 1


def figure5(
    ratios=(1.0, 1.18, 1.5, 2.0),
    with_ipz: bool = True,
    duration: float = 100.0,
    theta: float = 0.2,
    sim: SimParams = RIG_SIM,
    keep_runs: bool = False,
):
    """Max |MuJoCo - closed form| position difference over the run, per configuration."""
    configs = [(r, 0.0) for r in ratios] + ([(ROBOT.shell_inertia_ratio, IPZ)] if with_ipz else [])
    rows, runs = [], []
    for ratio, ipz in configs:
        run = run_rig(RigConfig(theta=theta, inertia_ratio=ratio, Ipz=ipz), duration, contact=POINT, sim=sim)
        k = run.I0 * math.sin(theta) / run.J
        _, x, y = an.trajectory(run.t, k, theta, ROBOT.radius)
        err = np.hypot(run.x - x, run.y - y)
        path = float(np.sum(np.hypot(np.diff(run.x), np.diff(run.y))))
        rows.append(
            {
                "I/I0": ratio,
                "Ipz": ipz,
                "distance_m": path,
                "max_error_mm": 1e3 * float(err.max()),
                "final_error_mm": 1e3 * float(err[-1]),
            }
        )
        if keep_runs:
            runs.append((ratio, ipz, run, x, y))
    return (rows, runs) if keep_runs else rows


def figure5_timestep_scaling(steps=(1e-3, 5e-4, 2.5e-4, 1.25e-4), duration: float = 100.0):
    return [
        {"h_ms": 1e3 * h, **figure5((ROBOT.shell_inertia_ratio,), False, duration, sim=SimParams(h, "Euler"))[0]}
        for h in steps
    ]


# --------------------------------------------------------------- experiment 2


def steady_ratio(run) -> float:
    """r / r_kinematic = omega sin(theta) / Omega at the end of a run."""
    return float(run.spin_rate[-1] * math.sin(run.theta) / run.yaw_rate[-1])


def radius_ratio_table(
    ratios=(1.0, 1.18, 1.5), ipzs=(0.0, IPZ), thetas=(0.1, 0.2, 0.4), duration: float = 5.0, robot: RobotParams = ROBOT
):
    """``ratios``: I / I0 of the rig's shell (None: the robot's own)."""
    rows = []
    I0 = robot.shell_axial_inertia
    for theta in thetas:
        for ratio in ratios:
            ratio = robot.shell_inertia_ratio if ratio is None else ratio
            for ipz in ipzs:
                run = run_rig(
                    RigConfig(theta=theta, inertia_ratio=ratio, Ipz=ipz), duration, contact=POINT, robot=robot
                )
                predicted = float(an.radius_ratio(theta, ratio * I0, I0, ipz))
                measured = steady_ratio(run)
                rows.append(
                    {
                        "theta": theta,
                        "I/I0": ratio,
                        "Ipz": ipz,
                        "measured": measured,
                        "eq18": predicted,
                        "rel_diff": measured / predicted - 1,
                    }
                )
    return rows


# --------------------------------------------------------------- experiment 3


def patch_to_kinematic(
    diameters=(0.02, 0.005, 0.002, 0.001, 5e-4, 3e-4, 1.6e-4),
    mu: float = 0.2,
    theta: float = 0.2,
    duration: float = 5.0,
    robot: RobotParams = ROBOT,
):
    """Omega/omega at the end of the acceleration (t = 1 s) and at ``duration``,
    as a fraction f of the way from the dynamic (f = 0) to the kinematic (f = 1) value."""
    I0, I = robot.shell_axial_inertia, robot.shell_transverse_inertia
    k_dyn = float(an.precession_gain("dynamic", theta, I, I0))
    k_kin = math.sin(theta)
    rows = []
    for d in diameters:
        run = run_rig(
            RigConfig(theta=theta), duration, contact=ContactParams("patch", mu, d), record_every=0.01, robot=robot
        )
        i_acc = int(np.argmin(np.abs(run.t - 1.0)))
        k_acc = run.yaw_rate[i_acc] / run.spin_rate[i_acc]
        k_end = run.yaw_rate[-1] / run.spin_rate[-1]
        rows.append(
            {
                "d_mm": 1e3 * d,
                "Omega/omega @1s": k_acc,
                "Omega/omega end": k_end,
                "f @1s": (k_acc - k_dyn) / (k_kin - k_dyn),
                "f end": (k_end - k_dyn) / (k_kin - k_dyn),
                "end vs sin(theta)": k_end / k_kin - 1,
            }
        )
    return rows, {"k_dynamic": k_dyn, "k_kinematic": k_kin}


# --------------------------------------------------------------- experiment 4


def slip_onset_table(
    mus=(0.1, 0.2, 0.4, 0.8),
    ipzs=(0.0,),
    theta: float = 0.2,
    omega_end: float = 1.0,
    accel: float = 1.0,
    rtol: float = 1e-3,
    robot: RobotParams = ROBOT,
):
    rows = []
    for ipz in ipzs:
        for mu in mus:
            cfg = RigConfig(theta=theta, Ipz=ipz, profile=an.AccelerationProfile(accel, omega_end / accel))
            ell, lin = an.onset_diameters(mu, omega_end, accel, theta, robot, ipz)
            # the elliptic boundary as the bisection's first bracket (it saves runs, not accuracy)
            guess = float(ell) if np.isfinite(ell) else None
            measured = slip_onset_diameter(mu, cfg, rtol=rtol, robot=robot, guess=guess)
            rows.append(
                {
                    "mu": mu,
                    "Ipz": ipz,
                    "speed_m_s": float(an.ball_speed(omega_end, theta, robot.radius)),
                    "measured_mm": 1e3 * measured,
                    "elliptic_mm": 1e3 * ell,
                    "linear35_mm": 1e3 * lin,
                    "vs_elliptic": measured / ell - 1,
                    "linear_vs_measured": lin / measured - 1,
                }
            )
    return rows


# --------------------------------------------------------------- experiment 5


def figure6_data(
    mus=(0.1, 0.2, 0.4), theta: float = 0.2, accel: float = 1.0, speeds=None, simulate_speeds=(0.3, 0.6, 0.9)
):
    """Analytic curves d(v) for each mu (shell / with Ipz, linear / elliptic) and simulated onset points."""
    R = ROBOT.radius
    speeds = np.linspace(0.02, 1.6, 200) if speeds is None else np.asarray(speeds)
    omega = speeds / (R * math.cos(theta))
    curves = {}
    for mu in mus:
        for ipz in (0.0, IPZ):
            ell, lin = an.onset_diameters(mu, omega, accel, theta, ROBOT, ipz)
            curves[(mu, ipz)] = {"elliptic": ell, "linear": lin}
    points = []
    for mu in mus:
        for ipz in (0.0, IPZ):
            for v in simulate_speeds:
                w = v / (R * math.cos(theta))
                ell, _ = an.onset_diameters(mu, w, accel, theta, ROBOT, ipz)
                if not np.isfinite(ell) or ell > 0.02:
                    continue
                row = slip_onset_table((mu,), (ipz,), theta, w, accel, rtol=3e-3)[0]
                points.append(
                    {
                        "mu": mu,
                        "Ipz": ipz,
                        "speed": v,
                        "measured_mm": row["measured_mm"],
                        "elliptic_mm": row["elliptic_mm"],
                    }
                )
    return speeds, curves, points


# --------------------------------------------------------------- experiment 6


def free_robot(
    contact: ContactParams,
    drive: float = 0.5,
    tilt: float = 0.6,
    seconds: float = 20.0,
    window: float = 6.0,
    sim: SimParams = SimParams(),
):
    """The full GimBall model turning under constant drive and tilt commands
    (a constant-speed, constant-lean controller: the motor's back-EMF holds the
    speed, the servo the pendulum's side angle, and the lean settles), stepped with
    ``sim`` (the tasks' default step).  Returns the measured steady radius, the lean,
    and the model's inertias."""
    from gimball_env.model import PENDULUM, SHELL, YOKE

    rolls, ipzs = [], []

    def sample(m, d, a, w, yaw):
        mujoco.mj_kinematics(m, d)
        a = np.array(a)
        # rolling rate relative to the precessing frame: w . axle minus the frame's share
        rolls.append(float(np.dot(w, a)) - yaw * a[2])
        # pendulum (and yoke) inertia about the vertical through the ball centre
        ipz = 0.0
        for b in (m.body(PENDULUM).id, m.body(YOKE).id):
            r = d.xipos[b] - d.xpos[m.body(SHELL).id]
            rot = d.ximat[b].reshape(3, 3)
            izz_body = float((rot @ np.diag(m.body_inertia[b]) @ rot.T)[2, 2])
            ipz += izz_body + m.body_mass[b] * (r[0] ** 2 + r[1] ** 2)
        ipzs.append(ipz)

    run = open_loop(drive, tilt, seconds, contact=contact, robot=ROBOT, sim=sim, window=window, sample=sample)
    lean, speed, yaw, ipz = run["lean"], run["speed"], run["yaw_rate"], float(np.mean(ipzs))
    R, I0, I = ROBOT.radius, ROBOT.shell_axial_inertia, ROBOT.shell_transverse_inertia
    measured = speed / yaw
    return {
        "contact": contact.model,
        "lean": lean,
        "lean_ptp": run["lean_ptp"],
        "speed": speed,
        "measured_radius": measured,
        "eq17_radius": float(an.dynamic_path_radius(lean, R, I, I0, ipz)),
        "eq17_no_pendulum": float(an.dynamic_path_radius(lean, R, I, I0, 0.0)),
        "eq6_radius": float(an.kinematic_path_radius(lean, R)),
        "pendulum_Ipz": ipz,
        "rolling_constraint_radius": float(an.rolling_constraint_radius(np.mean(rolls), yaw, lean, R)),
    }


# --------------------------------------------------------------- experiment 8


def vertical_momentum(m, d, shell: int) -> float:
    """The robot's vertical angular momentum about the ball centre O, velocities relative to O's,
    in the paper's sign (minus the world's z): H = H_G + M (G - O) x (v_G - v_O), from MuJoCo's
    own mj_subtreeAngmom H_G about the centre of mass G (needs mj_subtreeVel first)."""
    res = np.zeros(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, shell, res, 0)
    G, v_G, H_G, O = d.subtree_com[shell], d.subtree_linvel[shell], d.subtree_angmom[shell], d.xipos[shell]
    return float(-(H_G + m.body_subtreemass[shell] * np.cross(G - O, v_G - res[3:]))[2])


def exact_turn_grid(
    drives=(0.3, 0.45, 0.6),
    tilts=(0.25, 0.5, 0.75, 1.0),
    seconds: float = 24.0,
    window: float = 6.0,
    tilt_ramp: float = 8.0,
    sim: SimParams = SimParams(),
    fine: SimParams | None = None,
):
    """The free robot on a point contact (mu = 1) across drive x tilt commands (open_loop's
    manoeuvre: drive from rest, the tilt eased in over 3-6 s), its steady radius over the last
    ``window`` s against (17) with the worst-case Ipz, (17) with the pose's Ipz (MuJoCo's
    bodies, as free_robot) and the exact steady turn (analytic.exact_steady_turn at the measured
    speed and lean) with no vertical momentum (the paper's assumption) and with the robot's own
    (MuJoCo's mj_subtreeAngmom about the ball centre). Also the exact model's tilt command for
    the measured turn against the command given: the pose it solves for, checked. ``fine``:
    the same cell stepped again at a finer step (MuJoCo's own convergence of the radius)."""
    from gimball_env.model import PENDULUM, SHELL, YOKE

    R, I0, I = ROBOT.radius, ROBOT.shell_axial_inertia, ROBOT.shell_transverse_inertia
    rows = []
    for drive in drives:
        for tilt in tilts:
            hs, ipzs = [], []

            def sample(m, d, a, w, yaw):
                mujoco.mj_subtreeVel(m, d)
                sh = m.body(SHELL).id
                hs.append(vertical_momentum(m, d, sh))
                bodies = [m.body(PENDULUM).id, m.body(YOKE).id]
                izz = [
                    float((d.ximat[b].reshape(3, 3) @ np.diag(m.body_inertia[b]) @ d.ximat[b].reshape(3, 3).T)[2, 2])
                    for b in bodies
                ]
                ipzs.append(an.pose_vertical_inertia(m.body_mass[bodies], izz, d.xipos[bodies] - d.xipos[sh]))

            kw = dict(contact=POINT, robot=ROBOT, tilt_ramp=tilt_ramp, window=window)
            run = open_loop(drive, tilt, seconds, sim=sim, sample=sample, **kw)
            lean, speed, measured = run["lean"], run["speed"], run["radius"]
            H = float(np.mean(hs))
            free = an.exact_steady_turn(speed, lean, ROBOT)
            held = an.exact_steady_turn(speed, lean, ROBOT, vertical_momentum=H)
            row = {
                "drive": drive,
                "tilt": tilt,
                "speed": speed,
                "lean": lean,
                "lean_ptp": run["lean_ptp"],
                "measured_radius": measured,
                "H_share": H / (I0 * speed / (R * math.cos(lean)) * math.sin(lean)),
                "eq17_worst_pct": 100 * (float(an.dynamic_path_radius(lean, R, I, I0, IPZ)) / measured - 1),
                "eq17_pose_pct": 100
                * (float(an.dynamic_path_radius(lean, R, I, I0, float(np.mean(ipzs)))) / measured - 1),
                "exact_H0_pct": 100 * (free["radius"] / measured - 1),
                "exact_pct": 100 * (held["radius"] / measured - 1),
                "tilt_command_exact": held["tilt_command"],
            }
            if fine is not None:
                row["fine_pct"] = 100 * (open_loop(drive, tilt, seconds, sim=fine, **kw)["radius"] / measured - 1)
            rows.append(row)
    return rows


def plot_exact_turn(rows, path: Path):
    """Each model's radius error against MuJoCo's, cell by cell (exact_turn_grid)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = [f"{r['drive']:g}/{r['tilt']:g}" for r in rows]
    x = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(9, 4))
    for key, name, marker in (
        ("eq17_worst_pct", "(17), worst-case Ipz", "v"),
        ("eq17_pose_pct", "(17), the pose's Ipz", "s"),
        ("exact_H0_pct", "exact (39)-(41), H = 0", "^"),
        ("exact_pct", "exact (39)-(41), the robot's H", "o"),
    ):
        ax.plot(x, [r[key] for r in rows], marker=marker, linestyle="none", label=name)
    ax.axhspan(-0.1, 0.1, color="0.85", label="±0.1 %")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xticks(x, labels, rotation=45)
    ax.set_xlabel("drive / tilt command")
    ax.set_ylabel("radius error against MuJoCo (%)")
    ax.set_title("The free robot's steady radius (point contact, μ = 1)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=110))
    plt.close(fig)


def _pose_ipz(m, d, shell: int) -> float:
    """The yoke's and pendulum's inertia about the vertical through the ball centre at their pose,
    from MuJoCo's bodies (analytic.pose_vertical_inertia)."""
    from gimball_env.model import PENDULUM, YOKE

    bodies = [m.body(PENDULUM).id, m.body(YOKE).id]
    izz = [
        float((d.ximat[b].reshape(3, 3) @ np.diag(m.body_inertia[b]) @ d.ximat[b].reshape(3, 3).T)[2, 2])
        for b in bodies
    ]
    return an.pose_vertical_inertia(m.body_mass[bodies], izz, d.xipos[bodies] - d.xipos[shell])


MANOEUVRES = {
    # name: (drive(t), tilt(t), seconds): the paper's (14)-(15) case, from rest at a held tilt; a tilt step at speed
    "accelerate at a held tilt": (lambda t: 0.5, lambda t: 0.6, 10.0),
    "tilt step at speed": (lambda t: 0.5, lambda t: 0.6 if t >= 6.0 else 0.0, 14.0),
}


def transients(mu: float = 1.0, sim: SimParams = SimParams(), every: int = 5):
    """The free robot on a point contact through :data:`MANOEUVRES`, its precession rate over time
    against (13) integrated with Tz = 0 (on a point contact the floor has no vertical moment; from
    rest it is (15) at every instant, Omega = I0 omega sin(theta) / J, the pendulum as a scalar Ipz):
    with the paper's worst-case Ipz, with the pose's Ipz (MuJoCo's bodies, its rate in J's), and
    (38) with the pose's Ipz and the momentum (36) accrued (MuJoCo's mj_subtreeAngmom). Also the
    slip budget along the way: the friction torque (27) a patch would have to supply to hold the
    kinematic path, with the worst-case and the pose's Ipz. Returns (rows, series): per manoeuvre
    the error of each model over it (RMS and largest, rad/s, after the first 0.5 s) and the peak
    torques; ``series``, every ``every``-th step's values for the figure."""
    from gimball_env.contact import axle_kinematics, shell_frame
    from gimball_env.model import SHELL, build_model

    I0, I = ROBOT.shell_axial_inertia, ROBOT.shell_transverse_inertia
    rows, series = [], {}
    for name, (drive, tilt, seconds) in MANOEUVRES.items():
        m = build_model(ROBOT, ContactParams("point", mu), sim)
        d = mujoco.MjData(m)
        sh, h = m.body(SHELL).id, m.opt.timestep
        rec = {k: [] for k in ("t", "yaw", "omega", "theta", "H", "ipz")}
        for i in range(int(round(seconds / h))):
            t = i * h
            d.ctrl[0], d.ctrl[1] = drive(t), tilt(t)
            mujoco.mj_step(m, d)
            mujoco.mj_subtreeVel(m, d)
            _, a, _, w = shell_frame(d.qpos, d.qvel)
            _, lean, yaw, _ = axle_kinematics(a, w)
            rec["t"].append(t + h)
            rec["yaw"].append(yaw)
            rec["omega"].append(float(np.dot(w, a)) - yaw * a[2])
            rec["theta"].append(lean)
            rec["H"].append(vertical_momentum(m, d, sh))
            rec["ipz"].append(_pose_ipz(m, d, sh))
        rec = {k: np.array(v) for k, v in rec.items()}
        om, th = rec["omega"], rec["theta"]  # the forward roll (about the axle, + forward) and the lean (+ left)
        models = {
            "eq13_worst": an.dynamic_precession_rate(om, th, I, I0, IPZ),
            "eq13_pose": an.dynamic_precession_rate(om, th, I, I0, rec["ipz"]),
            "eq38": an.exact_precession_rate(om, th, I, I0, rec["ipz"], rec["H"]),
        }
        after = rec["t"] >= 0.5
        row = {"manoeuvre": name, "measured_rms": float(np.sqrt(np.mean(rec["yaw"][after] ** 2)))}
        for key, pred in models.items():
            err = (pred - rec["yaw"])[after]
            row[f"{key}_rms"] = float(np.sqrt(np.mean(err**2)))
            row[f"{key}_max"] = float(np.max(np.abs(err)))
        omega_dot = np.gradient(om, h)
        tz_worst = an.needed_friction_torque(omega_dot, th, I, I0, IPZ)
        tz_pose = an.needed_friction_torque(omega_dot, th, I, I0, rec["ipz"])
        peak = int(np.argmax(np.abs(tz_worst)))
        row["tz27_worst_peak"] = float(abs(tz_worst[peak]))
        row["tz27_pose_at_it"] = float(abs(tz_pose[peak]))
        row["worst_over_asks_pct"] = 100 * (abs(tz_worst[peak]) / abs(tz_pose[peak]) - 1)
        rows.append(row)
        series[name] = {
            "t": rec["t"][::every],
            "measured": rec["yaw"][::every],
            **{k: v[::every] for k, v in models.items()},
        }
    return rows, series


def slip_budget(speeds=(0.3, 0.5, 0.7, 0.9), leans=(0.05, 0.1, 0.2, 0.3), omega_dot: float = 1.0, mu: float = 0.2):
    """(27) and (35) with the exact inertia: at each speed and lean where the pendulum can hold the
    turn, the exact steady turn's Ipz (analytic.exact_steady_turn, on a patch: the kinematic path
    (27) asks for), the friction torque (27) needs while the ball accelerates at ``omega_dot``
    with it and with the paper's worst case, and the elliptic-cone patch diameters (35) at ``mu``
    (analytic.onset_diameters, its elliptic value). ``over_asks_pct``: how much more the worst case asks for."""
    R, I0, I = ROBOT.radius, ROBOT.shell_axial_inertia, ROBOT.shell_transverse_inertia
    rows = []
    for v in speeds:
        for lean in leans:
            try:
                ipz = an.exact_steady_turn(v, lean, ROBOT, contact_model="patch")["Ipz"]
            except ValueError:  # beyond the pendulum's limit: no such turn
                continue
            omega = v / (R * math.cos(lean))
            tz_exact = float(an.needed_friction_torque(omega_dot, lean, I, I0, ipz))
            tz_worst = float(an.needed_friction_torque(omega_dot, lean, I, I0, IPZ))
            d_exact = an.onset_diameters(mu, omega, omega_dot, lean, ROBOT, Ipz=ipz)
            d_worst = an.onset_diameters(mu, omega, omega_dot, lean, ROBOT, Ipz=IPZ)
            rows.append(
                {
                    "speed": v,
                    "lean": lean,
                    "Ipz_exact": ipz,
                    "tz27_exact": tz_exact,
                    "tz27_worst": tz_worst,
                    "d35_exact_mm": 1e3 * d_exact[0],
                    "d35_worst_mm": 1e3 * d_worst[0],
                    "over_asks_pct": 100 * (tz_worst / tz_exact - 1),
                }
            )
    return rows


def plot_transients(series, path: Path):
    """The precession rate over each manoeuvre: MuJoCo's and each model's (transients)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(series), figsize=(11, 4))
    for ax, (name, s) in zip(np.atleast_1d(axes), series.items()):
        ax.plot(s["t"], s["measured"], "k", lw=2.2, label="MuJoCo")
        ax.plot(s["t"], s["eq13_worst"], "--", label="(13), worst-case Ipz")
        ax.plot(s["t"], s["eq13_pose"], ":", label="(13), the pose's Ipz")
        ax.plot(s["t"], s["eq38"], "-", lw=0.9, label="(38), the pose's Ipz and accrued H")
        ax.set_title(name)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("precession rate (rad/s)")
    np.atleast_1d(axes)[0].legend(fontsize=8)
    fig.tight_layout()
    atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=110))
    plt.close(fig)


# --------------------------------------------------------------- experiment 7


def open_loop(
    drive,
    tilt,
    seconds,
    contact=ContactParams(friction=1.0),
    robot=RobotParams(),
    sim=SimParams(),
    tilt_start=3.0,
    tilt_ramp=3.0,
    window=5.0,
    sample=None,
):
    """The full GimBall model from rest under a constant (or ``drive(t)``) drive
    command, the tilt command eased in from ``tilt_start`` over ``tilt_ramp`` s.

    Averages over the last ``window`` s: lean (rad, + left), its peak-to-peak,
    speed (m/s), yaw rate (rad/s), radius = speed / yaw rate (m), mean slip speed
    (m/s); also the final qpos/qvel, the slip speed of every step and MuJoCo's
    warning count.  ``sample(model, data, axle, w, yaw_rate)``, if given, is called at every
    step of the window (for quantities of one experiment, e.g. :func:`free_robot`'s).
    """
    from gimball_env.contact import SlipMeter, axle_kinematics, shell_frame
    from gimball_env.model import build_model

    m = build_model(robot, contact, sim)
    d = mujoco.MjData(m)
    meter = SlipMeter(m)
    h = m.opt.timestep
    leans, speeds, yaws, slips, all_slips = [], [], [], [], []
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
            if sample is not None:
                sample(m, d, a, w, yaw_rate)
    lean, speed, yaw = float(np.mean(leans)), float(np.mean(speeds)), float(np.mean(yaws))
    return {
        "lean": lean,
        "lean_ptp": float(np.ptp(leans)),
        "speed": speed,
        "yaw_rate": yaw,
        "radius": speed / yaw if yaw else math.inf,
        "slip": float(np.mean(slips)),
        "qpos": d.qpos.copy(),
        "qvel": d.qvel.copy(),
        "slips": np.array(all_slips),
        "warnings": int(d.warning.number.sum()),
    }


def lean_limit_speed(lean: float = 0.2, drives=(0.5, 0.6, 0.7), seconds: float = 16.0):
    """The speed at which the steady lean at full tilt falls through ``lean``.

    At full tilt the pendulum's m g l holds less gyroscopic lean the faster the
    ball rolls, so the steady lean falls with speed; the paper puts the 0.2 rad
    crossing at about 1.05 m/s.  Steady full-tilt turns (``open_loop``, mu = 1)
    at each drive command; the crossing is interpolated linearly between the two
    that bracket it.  Returns ``(speed, rows)``; raises ValueError when the
    drives do not bracket the crossing."""
    rows = []
    for u in drives:
        r = open_loop(u, 1.0, seconds)
        rows.append({"drive": u, "speed": r["speed"], "lean": r["lean"]})
    for a, b in zip(rows, rows[1:]):
        if a["lean"] > lean >= b["lean"]:
            return a["speed"] + (lean - a["lean"]) * (b["speed"] - a["speed"]) / (b["lean"] - a["lean"]), rows
    raise ValueError(f"drives {drives} do not bracket a steady lean of {lean} rad: {rows}")


# ------------------------------------------------------------------ reporting


def _md_table(rows, fmt=None):
    keys = list(rows[0])
    fmt = fmt or {}
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        cells = []
        for k in keys:
            v = r[k]
            f = fmt.get(k)
            cells.append(format(v, f) if f else (f"{v:.6g}" if isinstance(v, float) else str(v)))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot_figure5(runs, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 8))
    for ratio, ipz, run, x, y in runs:
        label = f"I/I0 = {ratio:g}" + (f", Ipz = {ipz:.3f}" if ipz else "")
        sel = slice(None, None, max(len(run.t) // 60, 1))
        (line,) = ax.plot(x[sel], y[sel], "o", mfc="none", ms=6, label=f"{label} (analytic)")
        ax.plot(run.x[sel], run.y[sel], "x", color=line.get_color(), ms=5, label=f"{label} (MuJoCo)")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(
        "Figure 5: lean 0.2 rad, 1 rad/s² for 1 s, then 1 rad/s to 100 s\n'o' dynamic closed form, 'x' MuJoCo rig"
    )
    ax.legend(fontsize=7, ncol=2, loc="upper center", bbox_to_anchor=(0.5, -0.09))
    fig.tight_layout()
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=110, bbox_inches="tight"))
    plt.close(fig)


def plot_figure6(speeds, curves, points, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True)
    colors = {}
    for ax, boundary in zip(axes, ("linear", "elliptic")):
        for (mu, ipz), c in curves.items():
            style = "--" if ipz else "-"
            kw = {"color": colors[mu]} if mu in colors else {}
            (line,) = ax.plot(speeds, 1e3 * c[boundary], style, label=f"μ = {mu:g}" + (" + Ipz" if ipz else ""), **kw)
            colors.setdefault(mu, line.get_color())
        for p in points:
            ax.plot(p["speed"], p["measured_mm"], "x" if p["Ipz"] else "o", color=colors[p["mu"]], mfc="none", ms=7)
        ax.set_yscale("log")
        ax.set_xlabel("ball speed at the end of the 1 rad/s² acceleration (m/s)")
        ax.set_title({"linear": "paper's (35): μa + μT ≤ μ", "elliptic": "elliptic cone (MuJoCo)"}[boundary])
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("necessary patch diameter (mm)")
    axes[0].legend(fontsize=8)
    fig.suptitle(
        "Figure 6: necessary patch diameter, lean 0.2 rad (dashed: with pendulum Ipz; markers: MuJoCo onset, o shell, x + Ipz)",
        fontsize=9,
    )
    fig.tight_layout()
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=110, bbox_inches="tight"))
    plt.close(fig)


def build_parser():
    ap = ArgumentParser(
        prog="python -m gimball_env.validation", description="MuJoCo against the paper's precession models"
    )
    ap.add_argument("--out", type=Path, default=Path("docs/validation"), help="folder for results.md/json and figures")
    ap.add_argument("--quick", action="store_true", help="shorter runs, fewer points (a smoke run)")
    return ap


def main(argv=None):
    return run_cli("python -m gimball_env.validation", _main, argv)


def _section_figure5(q: bool, out: Path, results: dict) -> str:
    """results.md's section on figure5 (its numbers into ``results``); ``q``: --quick."""
    f5_rows, f5_runs = figure5(duration=20.0 if q else 100.0, keep_runs=True)
    scaling = figure5_timestep_scaling(duration=20.0 if q else 100.0)
    plot_figure5(f5_runs, out / "figure5.png")
    results["figure5"], results["figure5_timestep"] = f5_rows, scaling
    return (
        "## 1. Figure 5: lean rig against the dynamic closed form (19–25)\n\n"
        f"h = {RIG_SIM.timestep * 1e3:g} ms, {RIG_SIM.integrator}, solref = 2h, point contact.\n\n"
        + _md_table(f5_rows)
        + "\n\nTimestep scaling (I/I0 = 1.18): the error is a sideways creep of the soft contact, ∝ h.\n\n"
        + _md_table(scaling)
        + "\n\n![Figure 5](figure5.png)"
    )


def _section_radius_ratio(q: bool, out: Path, results: dict) -> str:
    """results.md's section on radius ratio (its numbers into ``results``); ``q``: --quick."""
    rr = radius_ratio_table(thetas=(0.2,) if q else (0.1, 0.2, 0.4))
    results["radius_ratio"] = rr
    return "## 2. Steady radius ratio r_dynamic / r_kinematic against (18)\n\n" + _md_table(rr)


def _section_patch_to_kinematic(q: bool, out: Path, results: dict) -> str:
    """results.md's section on patch to kinematic (its numbers into ``results``); ``q``: --quick."""
    pk, ks = patch_to_kinematic()
    results["patch_to_kinematic"] = {"rows": pk, **ks}
    return (
        "## 3. Patch ⇒ kinematic path; d → 0 ⇒ dynamic path (μ = 0.2, lean 0.2)\n\n"
        f"f = 0: dynamic Ω/ω = {ks['k_dynamic']:.6f}; f = 1: kinematic sin θ = {ks['k_kinematic']:.6f}. "
        "A patch that slips during the acceleration keeps pulling the precession towards the kinematic "
        "value afterwards (its torque only stops when the spin does), so f grows with time; "
        "at d → 0 it stays at the dynamic value.\n\n" + _md_table(pk)
    )


def _section_slip_onset(q: bool, out: Path, results: dict) -> str:
    """results.md's section on slip onset (its numbers into ``results``); ``q``: --quick."""
    so = slip_onset_table(mus=(0.1, 0.2, 0.4, 0.8), ipzs=(0.0,) if q else (0.0, IPZ))
    results["slip_onset"] = so
    return (
        "## 4. Slip onset: smallest patch diameter without spin slip (ω̇ = 1 rad/s² to 1 rad/s, lean 0.2)\n\n"
        "Measured by bisection on the rig (slip = the contact reaches MuJoCo's elliptic friction cone), "
        "against the elliptic boundary and the paper's linear (35).\n\n" + _md_table(so)
    )


def _section_figure6(q: bool, out: Path, results: dict) -> str:
    """results.md's section on figure6 (its numbers into ``results``); ``q``: --quick."""
    speeds, curves, points = figure6_data(simulate_speeds=(0.5,) if q else (0.3, 0.6, 0.9))
    plot_figure6(speeds, curves, points, out / "figure6.png")
    results["figure6_points"] = points
    return (
        "## 5. Figure 6: necessary patch diameter against speed\n\n"
        + _md_table(points)
        + "\n\n![Figure 6](figure6.png)"
    )


def _section_free_robot(q: bool, out: Path, results: dict) -> str:
    """results.md's section on free robot (its numbers into ``results``); ``q``: --quick."""
    fr = [free_robot(ContactParams("point", 0.5)), free_robot(ContactParams("patch", 0.5, 0.02))]
    for r in fr:
        r["vs_prediction"] = (
            r["measured_radius"] / (r["eq17_radius"] if r["contact"] == "point" else r["eq6_radius"]) - 1
        )
    results["free_robot"] = fr
    pt, pa = fr
    return (
        "## 6. The free robot (full GimBall model), drive 0.5, tilt 0.6\n\n"
        "Constant drive and tilt commands: the motor's back-EMF holds the speed and the servo the pendulum's side "
        "angle; the lean settles (a small nutation remains, lean_ptp). Radius = speed / yaw rate over the last 6 s.\n\n"
        + _md_table(fr)
        + f"\n\nPoint contact: the measured radius is {100 * pt['vs_prediction']:+.2f} % from (17) evaluated with the "
        f"model's own inertias: the shell's I = {ROBOT.shell_transverse_inertia:.4g} and I0 = {ROBOT.shell_axial_inertia:.4g} "
        f"kg m², and Ipz = {pt['pendulum_Ipz']:.4f} kg m² that the pendulum and yoke contribute about the vertical "
        f"through the ball centre at their steady pose (the paper's worst case is {IPZ:.4f}); without the pendulum (17) "
        f"would be {100 * (pt['measured_radius'] / pt['eq17_no_pendulum'] - 1):+.1f} % off. The residual is the "
        "vertical angular momentum the robot accrued on the way, its centre of mass off the ball centre while the ball "
        "accelerated and turned ((36)-(38) in docs/physics.md: with it the precession rate is exact to 0.003 %, "
        "tests/test_validation.py); the pose's Ipz itself is exact. Patch: the radius is {100 * pa['vs_prediction']:+.3f} % from the kinematic R/tan(lean) (6). "
        "The rolling constraint (10) holds in both (last column)."
    )


def _section_lean_limit(q: bool, out: Path, results: dict) -> str:
    """results.md's section on lean limit (its numbers into ``results``); ``q``: --quick."""
    v_lim, lim_rows = lean_limit_speed()
    results["lean_limit"] = {"speed": v_lim, "rows": lim_rows}
    return (
        "## 7. Top speed on a 0.2 rad lean: the pendulum's limit\n\n"
        "Steady open-loop turns at full tilt (μ = 1) from rest, averaged over the last 5 s of 16 s: the "
        "steady lean falls with speed, the pendulum's m g l holding less gyroscopic lean.\n\n"
        + _md_table(lim_rows)
        + f"\n\nThe lean falls through 0.2 rad at **{v_lim:.2f} m/s** (linear between the bracketing "
        "commands; the paper: about 1.05 m/s, read off its plot)."
    )


def _section_exact_turn(q: bool, out: Path, results: dict) -> str:
    """results.md's section on exact turn (its numbers into ``results``); ``q``: --quick."""
    grid = exact_turn_grid(
        drives=(0.45,) if q else (0.3, 0.45, 0.6),
        tilts=(0.5, 1.0) if q else (0.25, 0.5, 0.75, 1.0),
        fine=None if q else SimParams(timestep=SimParams().timestep / 2),
    )
    plot_exact_turn(grid, out / "exact_turn.png")
    results["exact_turn"] = grid
    worst = max(abs(r["exact_pct"]) for r in grid)
    return (
        "## 8. Beyond the paper: the exact steady turn (39)–(41) on the free robot\n\n"
        "The free robot on a point contact (μ = 1) from rest at each drive command, the tilt command eased in over "
        "3–11 s; radius = speed / yaw rate over the last 6 s of 24. Each model's radius error against MuJoCo's, in %: "
        "(17) with the paper's worst-case Ipz; (17) with the pose's Ipz (MuJoCo's bodies); the exact steady turn "
        "(`analytic.exact_steady_turn` at the measured speed and lean) with no vertical momentum (the paper's "
        "assumption) and with the robot's own, H (MuJoCo's mj_subtreeAngmom about the ball centre, as a share of "
        "I0 ω sin θ). tilt_command_exact: the tilt command the exact model solves for to hold that turn (the pose, "
        "checked against the command given)."
        + ("" if q else " fine_pct: MuJoCo's own radius at half the step, against the table's (its convergence).")
        + "\n\n"
        + _md_table(grid)
        + f"\n\nThe exact model with the robot's momentum is within **{worst:.3f} %** of MuJoCo's steady radius in "
        "every cell; the largest errors are where the nutation the 6 s average leaves is largest (lean_ptp). Each "
        "model's error in the precession rate is its radius error's, opposite in sign to first order (both at the measured speed: "
        "r_model / r_MuJoCo = Ω_MuJoCo / Ω_model)."
        "\n\n"
        "![The exact steady turn](exact_turn.png)"
    )


def _section_transients(q: bool, out: Path, results: dict) -> str:
    """results.md's section on transients (its numbers into ``results``); ``q``: --quick."""
    tr_rows, tr_series = transients()
    plot_transients(tr_series, out / "transients.png")
    results["transients"] = tr_rows
    return (
        "## 9. Transients: the precession rate through two manoeuvres\n\n"
        "The free robot on a point contact (μ = 1): from rest at drive 0.5 with the tilt command 0.6 held from the start "
        "(the paper's (14)–(15) case, as near as a free robot comes: its lean settles as it speeds up), and at drive 0.5 "
        "a tilt step 0 → 0.6 at 6 s. Both steps set off the nutation of the lean. MuJoCo's yaw rate against (13) "
        "integrated with Tz = 0 (from rest on a point contact, (15) at every instant) at the measured roll rate and "
        "lean, with the worst-case Ipz and with the pose's (MuJoCo's bodies), and (38) with the pose's Ipz and the "
        "momentum accrued (36). Errors in rad/s after the first 0.5 s (measured_rms: the yaw rate's own RMS there, for scale). tz27_*: the friction torque (27) a patch "
        "would need to hold the kinematic path, at the worst case's peak, with each Ipz.\n\n"
        + _md_table(tr_rows)
        + "\n\n![Transients](transients.png)"
    )


def _section_slip_budget(q: bool, out: Path, results: dict) -> str:
    """results.md's section on slip budget (its numbers into ``results``); ``q``: --quick."""
    budget = slip_budget(speeds=(0.5, 0.9) if q else (0.3, 0.5, 0.7, 0.9))
    ipz_rig = an.exact_steady_turn(an.ball_speed(1.0, 0.2, ROBOT.radius), 0.2, ROBOT, contact_model="patch")["Ipz"]
    onset = slip_onset_table(mus=(0.2,) if q else (0.1, 0.2, 0.4, 0.8), ipzs=(ipz_rig,))
    results["slip_budget"] = {"rows": budget, "rig_onsets": onset}
    return (
        "## 10. The slip budget with the exact inertia\n\n"
        "(27)'s friction torque while the ball accelerates at 1 rad/s² and (35)'s patch diameter (elliptic cone, "
        "μ = 0.2), with the exact steady turn's Ipz (on a patch: the kinematic path) and with the paper's worst "
        "case, wherever the pendulum can hold the turn; over_asks_pct: how much more the worst case asks for.\n\n"
        + _md_table(budget)
        + f"\n\nThe rig's measured onsets (section 4's manoeuvre) with the exact Ipz at its pose, {ipz_rig:.5f} kg m² "
        "(against the worst case's rows in section 4):\n\n" + _md_table(onset)
    )


SECTIONS = (
    _section_figure5,
    _section_radius_ratio,
    _section_patch_to_kinematic,
    _section_slip_onset,
    _section_figure6,
    _section_free_robot,
    _section_lean_limit,
    _section_exact_turn,
    _section_transients,
    _section_slip_budget,
)  # results.md's sections, in order


def _main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"--out: cannot create {args.out}: {e.strerror or e}") from None
    q = args.quick
    t0 = time.time()
    sections, results = [], {}
    for section in SECTIONS:
        sections.append(section(q, args.out, results))
        print(sections[-1], flush=True)

    head = (
        f"# Does the simulation agree with the paper?\n\nProduced by `python -m gimball_env.validation` "
        f"({'--quick, ' if q else ''}{time.time() - t0:.0f} s on 2 cores); numbers in results.json.\n"
    )
    atomic_write_text(args.out / "results.md", head + "\n\n".join(sections) + "\n")
    atomic_write_text(args.out / "results.json", json.dumps(results, indent=1, default=float))
    print(
        f"\nwrote {args.out / 'results.md'}, results.json, figure5.png, figure6.png, exact_turn.png, transients.png in {time.time() - t0:.0f} s"
    )


cli = console_entry(main)  # the console script (pyproject.toml)

if __name__ == "__main__":
    main()
