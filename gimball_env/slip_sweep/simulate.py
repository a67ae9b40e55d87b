"""Running cells: scripted manoeuvres on the lean rig (batched ``mujoco.rollout``), policy
episodes in GimBall-v0, and the backends that spread cells over cores.

"Slipping" is the contact on MuJoCo's elliptic friction cone (friction usage
>= 1 - 1e-3, the solver's tolerance) -- the same measure as
:class:`gimball_env.contact.SlipMeter`, computed from the rig's contact sensor.
"""

from __future__ import annotations

import math
import os

import mujoco
import numpy as np

from gimball_env import analytic as an
from gimball_env.cli import pool_worker_init
from gimball_env.contact import contact_slip, friction_usage
from gimball_env.params import RobotParams
from gimball_env.rig import RIG_SIM, RigConfig, drive_commands, rig_mjcf, settle
from gimball_env.model import pair_friction
from gimball_env.slip_sweep.grid import BRAKE_HOLD, ICE_MANOEUVRES, Cell
from gimball_env.slip_sweep.store import COLUMNS

USAGE_SLIP = 1.0 - 1e-3  # on the cone, to the solver's tolerance
ONSET_SCAN = 48  # diameters in an onset scan
CHUNK = 200  # rollout steps per chunk (0.05 s at h = 0.25 ms)
BACKENDS = ("process", "rollout", "ray")


# ------------------------------------------------------------- scripted runs


def _omega_profile(cell: Cell, theta: float, omega_dot: float):
    """omega(t), omega_dot(t), angle(t) arrays for a manoeuvre."""
    h = RIG_SIM.timestep
    duration = cell.duration if cell.manoeuvre != "onset" else cell.omega_end / omega_dot + 0.05
    t = np.arange(int(round(duration / h))) * h
    ta = cell.omega_end / omega_dot
    if cell.manoeuvre == "ramp":
        w = omega_dot * t
        wd = np.full_like(t, omega_dot)
    else:
        w = omega_dot * np.minimum(t, ta)
        wd = np.where(t < ta, omega_dot, 0.0)
        if cell.manoeuvre in ("brake", "ice_brake"):
            tb = ta + BRAKE_HOLD
            tstop = tb + cell.omega_end / cell.brake_decel
            w = np.where(t < tb, w, np.maximum(cell.omega_end - cell.brake_decel * (t - tb), 0.0))
            wd = np.where((t >= tb) & (t < tstop), -cell.brake_decel, wd)
    # angle by the trapezoid rule of omega, exact for piecewise-linear omega
    angle = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * h)])
    return t, w, wd, angle


def _rig_models(cell: Cell):
    """[(model, theta, omega_dot, contact)] for a cell (one, or the onset scan's diameters)."""
    theta, omega_dot = cell.jittered()
    cfg = RigConfig(theta=theta)
    robot = RobotParams()
    if cell.manoeuvre == "onset":
        ell, _ = an.onset_diameters(cell.mu, cell.omega_end, omega_dot, theta)
        diam = ell * 1e3 * np.geomspace(0.8, 1.25, ONSET_SCAN)
        contacts = [cell.contact_params(float(d)) for d in diam]
    else:
        contacts = [cell.contact_params()]
    return [(mujoco.MjModel.from_xml_string(rig_mjcf(cfg, robot, c, RIG_SIM)), theta, omega_dot, c) for c in contacts]


def rig_shell_slip(qvel, yaw, theta: float, dofs, radius: float):
    """(slip speed, spin slip) of the lean rig's shell, per step, from its joints.

    ``qvel`` (..., nv) and ``yaw`` (...) of rollout states, ``dofs`` the x, y, yaw and spin
    dof addresses. The shell turns at Omega e_z + omega zeta, with the axle
    zeta = Rz(yaw) (0, cos theta, -sin theta) at the rig's fixed lean; then the one slip
    formula, :func:`gimball_env.contact.contact_slip` (what SlipMeter computes)."""
    vx, vy, vyaw, vspin = dofs
    W, Om = qvel[..., vspin], qvel[..., vyaw]
    wx = -W * math.cos(theta) * np.sin(yaw)
    wy = W * math.cos(theta) * np.cos(yaw)
    wz = Om - W * math.sin(theta)
    return contact_slip(qvel[..., vx], qvel[..., vy], wx, wy, wz, radius)


def path_gain(contact, theta: float, robot: RobotParams = RobotParams()):
    """k (Omega = k omega) of the path the rig follows at lean theta: the dynamic one (15) on a
    point contact, which has no torsional friction (Tz = 0), the kinematic one (None: sin theta)
    on a patch that can carry the torque (27)."""
    if contact.model == "point":
        return float(an.precession_gain("dynamic", theta, robot.shell_transverse_inertia, robot.shell_axial_inertia))
    return None


def usable_lateral_mu(contact, omega_dot: float, theta: float, robot: RobotParams = RobotParams()) -> float:
    """The lateral friction share the contact can give while it also carries the path's
    vertical torque: mu on a point contact; on a patch, MuJoCo's elliptic cone
    (mu_a/mu)^2 + (Tz/Tz_max)^2 <= 1 with Tz (27) and Tz_max (33), 0 if Tz_max <= |Tz|."""
    if contact.model == "point":
        return contact.friction
    tz = abs(
        float(an.needed_friction_torque(omega_dot, theta, robot.shell_transverse_inertia, robot.shell_axial_inertia))
    )
    cap = float(an.patch_torque_capacity(contact.friction, robot.total_mass, contact.patch_diameter))
    return 0.0 if cap <= tz else contact.friction * math.sqrt(1.0 - (tz / cap) ** 2)


def ice_prediction(cell: Cell, theta: float, omega_dot: float, contact, robot: RobotParams = RobotParams()) -> dict:
    """The analytic prediction for an ice manoeuvre: the largest friction share (29-31) the
    rig's path needs on the ice, whether that exceeds what the ice gives (usable_lateral_mu
    with ice_mu) and when slip must then start. ice_turn is on the ice at steady omega_end;
    ice_brake holds omega_end on it, then brakes at brake_decel, whose demand is largest at
    the brake's start (omega falls from there)."""
    R, k, ice = robot.radius, path_gain(contact, theta, robot), cell.ice_contact_params(contact)
    t_e = cell.ice_entry_time(omega_dot)
    steady = float(an.lateral_friction_share(cell.omega_end, 0.0, theta, R, k=k))
    phases = [(t_e, steady, usable_lateral_mu(ice, 0.0, theta, robot))]
    if cell.manoeuvre == "ice_brake":
        t_b = cell.omega_end / omega_dot + BRAKE_HOLD
        brake = float(an.lateral_friction_share(cell.omega_end, cell.brake_decel, theta, R, k=k))
        phases.append((t_b, brake, usable_lateral_mu(ice, -cell.brake_decel, theta, robot)))
    slide = [t for t, need, can in phases if need > can]
    return {
        "pred_ice_mu_a": max(p[1] for p in phases),
        "pred_ice_slip": bool(slide),
        "pred_ice_slip_time": min(slide) if slide else math.nan,
        "pred_ice_entry_time": t_e,
    }


def _ice_zone(cell: Cell, m, theta: float, omega_dot: float, contact, robot: RobotParams):
    """(cx, cy, r^2, [floor row, ice row], ice contact) of an ice cell's disc, else None."""
    if cell.manoeuvre not in ICE_MANOEUVRES:
        return None
    k = path_gain(contact, theta, robot)
    k = math.sin(theta) if k is None else k
    cx, cy, r = cell.ice_zone(theta, omega_dot, k, robot.radius)
    ice = cell.ice_contact_params(contact)
    rows = np.array([m.pair_friction[0].copy(), pair_friction(ice)])
    return cx, cy, r * r, rows, ice


def _zoned_chunks(m, state0, ctrl, zone, jx: int, jy: int):
    """Step one rig item with its floor's friction switched under the contact point every
    step (the ball touches the floor below its centre): the pair's friction is the ice's
    for a step whose start lies inside the ice disc (as GimBall's envs switch it per substep).
    Yields (c0, c1, states, sensordata, on_ice) per CHUNK, states and sensordata as
    ``mujoco.rollout`` returns them (after each step)."""
    cx, cy, r2, rows, _ = zone
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, state0, spec)
    d.qacc_warmstart[:] = 0.0  # (as rollout's zero initial warm start)
    size, nstep, inside_now = mujoco.mj_stateSize(m, spec), len(ctrl), None
    for c0 in range(0, nstep, CHUNK):
        c1 = min(c0 + CHUNK, nstep)
        out, sens, on_ice = np.empty((c1 - c0, size)), np.empty((c1 - c0, m.nsensordata)), np.zeros(c1 - c0, bool)
        for i in range(c1 - c0):
            inside = (d.qpos[jx] - cx) ** 2 + (d.qpos[jy] - cy) ** 2 < r2
            if inside is not inside_now:
                m.pair_friction[0] = rows[int(inside)]
                inside_now = inside
            d.ctrl[:] = ctrl[c0 + i]
            mujoco.mj_step(m, d)
            mujoco.mj_getState(m, d, out[i], spec)
            sens[i] = d.sensordata
            on_ice[i] = inside
        yield c0, c1, out, sens, on_ice


# Items whose lengths differ by less than this share run together: a batch steps for its
# longest item, so mixing a 1 s onset scan with a 12 s circle would step the scan for
# 12 s; at most this share of a group's steps is spent past an item's end.
GROUP_WASTE = 0.2


def length_groups(lengths, waste: float | None = None) -> list[list[int]]:
    """Indices grouped so that in each group every length is >= (1 - waste) x the
    group's longest (default ``GROUP_WASTE``; 1 puts everything in one group); longest
    groups first, indices ascending within a group."""
    waste = GROUP_WASTE if waste is None else waste
    order = sorted(range(len(lengths)), key=lambda i: -lengths[i])
    groups, longest = [], None
    for i in order:
        if longest is None or lengths[i] < (1.0 - waste) * longest:
            groups.append([])
            longest = lengths[i]
        groups[-1].append(i)
    return [sorted(g) for g in groups]


def simulate_batch(items, nthread: int = 1) -> list[dict]:
    """Run rig items ``[(cell, model, theta, omega_dot, contact)]`` in one batched
    ``mujoco.rollout``, chunk by chunk, and reduce each to per-step statistics."""
    run = _BatchRun(items, nthread)
    # items on a floor whose friction changes under them step one by one in Python (rollout
    # keeps a model's friction fixed); the others in batched rollouts
    for b, zone in enumerate(run.zones):
        if zone is not None:
            for c0, c1, out, sens, on_ice in _zoned_chunks(run.models[b], run.initial[b], run.ctrls[b], zone, *run.jxy):
                run.account(b, out, sens, c0, on_ice)
    plain = [b for b, zone in enumerate(run.zones) if zone is None]
    for group in length_groups([len(run.ctrls[b]) for b in plain]):
        run.roll([plain[i] for i in group])
    return [run.result(b) for b in range(len(items))]


def _new_stats() -> dict:
    """An item's running statistics before its first step."""
    return {
        "n": 0,
        "slip_sum": 0.0,
        "slip_max": 0.0,
        "spin_sum": 0.0,
        "spin_max": 0.0,
        "first": math.nan,
        "slipping": 0,
        "usage_max": 0.0,
        "onset_speed": math.nan,
        "ice_n": 0,
        "ice_slip_sum": 0.0,
        "ice_slipping": 0,
        "ice_entry": math.nan,
        "ice_first": math.nan,
    }


class _BatchRun:
    """simulate_batch's items: each one's model, commands, settled start state, ice zone and
    running statistics, and the steps that fill them (:meth:`account`, :meth:`roll`)."""

    def __init__(self, items, nthread: int):
        robot = RobotParams()
        self.items, self.R, self.h = items, robot.radius, RIG_SIM.timestep
        self.models, self.ctrls, self.initial, self.stats, self.zones = [], [], [], [], []
        kv = RigConfig().drive_kv
        for cell, m, theta, omega_dot, contact in items:
            self.zones.append(_ice_zone(cell, m, theta, omega_dot, contact, robot))
            t, w, wd, angle = _omega_profile(cell, theta, omega_dot)
            d = mujoco.MjData(m)
            q0 = settle(m, d)
            self.ctrls.append(drive_commands(m, theta, kv, q0 + angle, w, wd, robot))
            spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
            s = np.empty(mujoco.mj_stateSize(m, spec))
            mujoco.mj_getState(m, d, s, spec)
            self.initial.append(s)
            self.models.append(m)
            self.stats.append(_new_stats())
        m0 = self.models[0]
        self.nq, self.nv = m0.nq, m0.nv
        jx, jy, self.jyaw, _ = (int(m0.joint(n).qposadr[0]) for n in ("x", "y", "yaw", "spin"))
        self.jxy = (jx, jy)
        self.dofs = tuple(int(m0.joint(n).dofadr[0]) for n in ("x", "y", "yaw", "spin"))
        self.datas = [mujoco.MjData(m0) for _ in range(max(nthread, 1))]
        self.final = np.array(self.initial)
        # qacc warm start carried across chunks: with the rig's Euler integrator
        # qvel(n+1) = qvel(n) + h qacc(n) exactly, so the last two states give it.
        # (A cold start at every chunk let the stiff torsion solve stop early and
        # moved the onset by 2 % at mu = 0.07.)
        assert RIG_SIM.integrator == "Euler"

    def account(self, b, out, sens, c0, on_ice=None):
        """Item b's statistics from its states and sensor rows of steps c0 .. (after each step)."""
        cell, m, theta, omega_dot, contact = self.items[b]
        nq, nv, h = self.nq, self.nv, self.h
        vx, vy = self.dofs[:2]
        n_valid = min(len(self.ctrls[b]), c0 + len(out)) - c0
        if n_valid <= 0:
            return
        out, sens = out[:n_valid], sens[:n_valid]
        on_ice = np.zeros(n_valid, bool) if on_ice is None else on_ice[:n_valid]
        st = self.stats[b]
        slip, spin = rig_shell_slip(out[:, 1 + nq : 1 + nq + nv], out[:, 1 + self.jyaw], theta, self.dofs, self.R)
        # the friction in effect at each step: the floor's, or the ice's where the step began on it
        ice = self.zones[b][4] if self.zones[b] is not None else contact
        mu = np.where(on_ice, ice.friction, contact.friction)
        mu_t = np.where(on_ice, ice.torsion_coefficient, contact.torsion_coefficient)  # 0 for a point contact
        _, _, usage = friction_usage(sens[:, 3], np.hypot(sens[:, 1], sens[:, 2]), np.abs(sens[:, 6]), mu, mu_t)
        t = (c0 + np.arange(n_valid)) * h
        live = t > 0.02  # past the drive's start-up transient
        slipping = (usage >= USAGE_SLIP) & live
        st["n"] += n_valid
        st["slip_sum"] += float(slip.sum())
        st["slip_max"] = max(st["slip_max"], float(slip.max()))
        st["spin_sum"] += float(np.abs(spin).sum())
        st["spin_max"] = max(st["spin_max"], float(np.abs(spin).max()))
        st["usage_max"] = max(st["usage_max"], float(usage[live].max()) if live.any() else 0.0)
        st["slipping"] += int(slipping.sum())
        if math.isnan(st["first"]) and slipping.any():
            # slip onset: the first step on the cone; its ball speed is the onset speed
            i = int(np.argmax(slipping))
            st["first"] = float(t[i])
            st["onset_speed"] = float(np.hypot(out[i, 1 + nq + vx], out[i, 1 + nq + vy]))
        if on_ice.any():
            st["ice_n"] += int(on_ice.sum())
            st["ice_slip_sum"] += float(slip[on_ice].sum())
            st["ice_slipping"] += int((slipping & on_ice).sum())
            if math.isnan(st["ice_entry"]):
                st["ice_entry"] = float(t[int(np.argmax(on_ice))])
            if math.isnan(st["ice_first"]) and (slipping & on_ice).any():
                st["ice_first"] = float(t[int(np.argmax(slipping & on_ice))])
        if c0 + n_valid == len(self.ctrls[b]):  # the item's own last step: its final state
            self.final[b] = out[n_valid - 1]

    def roll(self, group):
        """Step the items ``group`` together for the longest one's steps (the others hold
        their last command past their end, unrecorded)."""
        ctrls, nq, nv = self.ctrls, self.nq, self.nv
        nstep = max(len(ctrls[b]) for b in group)
        state = np.array([self.initial[b] for b in group])
        gm = [self.models[b] for b in group]
        warm = np.zeros((len(group), nv))
        for c0 in range(0, nstep, CHUNK):
            c1 = min(c0 + CHUNK, nstep)
            ctrl = np.zeros((len(group), c1 - c0, 2))
            for g, b in enumerate(group):
                cc = ctrls[b]
                seg = cc[c0:c1]
                ctrl[g, : len(seg)] = seg
                if len(seg) < c1 - c0:  # shorter cells hold their last command
                    ctrl[g, len(seg) :] = cc[-1]
            out, sens = mujoco.rollout.rollout(gm, self.datas, state, ctrl, initial_warmstart=warm)
            state = out[:, -1]
            if out.shape[1] >= 2:
                warm = (out[:, -1, 1 + nq : 1 + nq + nv] - out[:, -2, 1 + nq : 1 + nq + nv]) / self.h
            for g, b in enumerate(group):
                self.account(b, out[g], sens[g], c0)

    def result(self, b) -> dict:
        """Item b's row of statistics, after its last step."""
        cell, m, theta, omega_dot, contact = self.items[b]
        st, h = self.stats[b], self.h
        vx, vy, vyaw, _ = self.dofs
        jx, jy = self.jxy
        qvb = self.final[b, 1 + self.nq :]
        return {
            "theta": theta,
            "omega_dot": omega_dot,
            "contact": contact,
            "slip_mean": st["slip_sum"] / max(st["n"], 1),
            "slip_max": st["slip_max"],
            "spin_slip_mean": st["spin_sum"] / max(st["n"], 1),
            "spin_slip_max": st["spin_max"],
            "first_slip_time": st["first"],
            "slip_fraction": st["slipping"] / max(st["n"], 1),
            "friction_usage_max": st["usage_max"],
            "onset_speed": st["onset_speed"],
            "final_speed": float(np.hypot(qvb[vx], qvb[vy])),
            "final_yaw_rate": float(qvb[vyaw]),
            "final_xy": (float(self.final[b, 1 + jx]), float(self.final[b, 1 + jy])),
            "ice_time": st["ice_n"] * h,
            "ice_entry_time": st["ice_entry"],
            "ice_first_slip_time": st["ice_first"],
            "ice_slip_mean": st["ice_slip_sum"] / st["ice_n"] if st["ice_n"] else math.nan,
            "ice_slip_fraction": st["ice_slipping"] / st["ice_n"] if st["ice_n"] else math.nan,
        }


def _predictions(cell: Cell, worst: dict, theta: float, omega_dot: float, robot: RobotParams) -> dict:
    """A scripted row's models beside its measurement: both path radii (and a circle's measured
    one against them), a ramp's predicted onset speed, an ice manoeuvre's prediction."""
    R, I0, I = robot.radius, robot.shell_axial_inertia, robot.shell_transverse_inertia
    row = {}
    r_kin = float(an.kinematic_path_radius(theta, R))
    r_dyn = float(an.dynamic_path_radius(theta, R, I, I0))
    row.update(radius_kinematic=r_kin, radius_dynamic=r_dyn)
    if cell.manoeuvre == "circle" and abs(worst["final_yaw_rate"]) > 1e-9:
        r = worst["final_speed"] / worst["final_yaw_rate"]
        row.update(radius_measured=r, radius_err_kinematic=r / r_kin - 1, radius_err_dynamic=r / r_dyn - 1)
        # left the path: the steady circle is neither model's (off both by > 5 %)
        row["left_path"] = bool(min(abs(r / r_kin - 1), abs(r / r_dyn - 1)) > 0.05)
    else:
        row["left_path"] = False
    if cell.manoeuvre == "ramp":
        c = worst["contact"]
        usable = usable_lateral_mu(c, omega_dot, theta, robot)  # 0: the patch cannot carry (27): slips at once
        w = (
            an.lateral_share_limit_speed(usable, omega_dot, theta, R, k=path_gain(c, theta, robot))
            if usable > 0
            else 0.0
        )
        row["pred_onset_speed"] = float(an.ball_speed(w, theta, R))
    if cell.manoeuvre in ICE_MANOEUVRES:
        row.update(
            ice_mu=cell.ice_mu,
            **{
                k: worst[k]
                for k in ("ice_time", "ice_entry_time", "ice_first_slip_time", "ice_slip_mean", "ice_slip_fraction")
            },
        )
        row.update(ice_prediction(cell, theta, omega_dot, worst["contact"], robot))
    return row


def _scripted_row(cell: Cell, res: list[dict]) -> dict:
    robot = RobotParams()
    R = robot.radius
    theta, omega_dot = res[0]["theta"], res[0]["omega_dot"]
    row = {k: math.nan for k in COLUMNS}
    row.update(
        cell=cell.key,
        mu=cell.mu,
        manoeuvre=cell.manoeuvre,
        seed=cell.seed,
        theta=theta,
        omega_dot=omega_dot,
        omega_end=cell.omega_end,
        duration=cell.duration,
        contact_model=res[0]["contact"].model,
    )
    ell, lin = (float(d) for d in an.onset_diameters(cell.mu, cell.omega_end, omega_dot, theta))
    row.update(
        pred_d_elliptic_mm=1e3 * ell,
        pred_d_linear_mm=1e3 * lin,
        pred_mu_a=float(an.lateral_friction_share(cell.omega_end, omega_dot, theta, R)),
    )
    if cell.manoeuvre == "onset":
        not_slipped = [r["contact"].patch_diameter for r in res if r["friction_usage_max"] < USAGE_SLIP]
        row["onset_d_mm"] = 1e3 * min(not_slipped) if not_slipped else math.inf
        row["patch_diameter_mm"] = math.nan
        worst = res[0]
    else:
        worst = res[0]
        c = worst["contact"]
        row["patch_diameter_mm"] = 1e3 * c.patch_diameter if c.model == "patch" else 0.0
    for k in (
        "slip_mean",
        "slip_max",
        "spin_slip_mean",
        "spin_slip_max",
        "first_slip_time",
        "slip_fraction",
        "friction_usage_max",
        "onset_speed",
    ):
        row[k] = worst[k]
    row.update(_predictions(cell, worst, theta, omega_dot, robot))
    return row


# ---------------------------------------------------------------- policy runs


def policy_row(cell: Cell, ep) -> dict:
    """A policy cell's row from its episode (a :class:`gimball_env.episodes.Episode`): slip over
    its stable steps, "slipping" as the env flags it, the first slip's time and, where the
    task has friction zones, the slip on them."""
    c = ep.columns
    slips, slipping, zone = c["slip_speed"], c["slipping"], c["friction_zone"] >= 0
    t = (np.arange(len(slips)) + 1) * ep.dt  # each stable step's end (an unstable one can only be the last)
    con = cell.contact_params()
    row = {k: math.nan for k in COLUMNS}
    row.update(
        cell=cell.key,
        mu=cell.mu,
        contact_model=con.model,
        manoeuvre="policy",
        seed=cell.seed,
        duration=cell.duration,
        patch_diameter_mm=1e3 * con.patch_diameter if con.model == "patch" else 0.0,
        slip_mean=float(slips.mean()),
        slip_max=float(slips.max()),
        spin_slip_mean=float(np.abs(c["spin_slip"]).mean()),
        spin_slip_max=float(np.abs(c["spin_slip"]).max()),
        first_slip_time=float(t[slipping][0]) if slipping.any() else math.nan,
        slip_fraction=float(slipping.mean()),
        friction_usage_max=float(c["friction_usage"].max()),
        left_path=bool(ep.terminated),
        progress_m=float(c["progress"][-1]),
        cross_track_mean=float(np.abs(c["cross_track_error"]).mean()),
    )
    if zone.any():  # slip on the friction zones (the same flag as slip_fraction)
        on = slipping[zone]
        row.update(
            ice_time=float(zone.sum() * ep.dt),
            ice_entry_time=float(t[zone][0]),
            ice_slip_mean=float(slips[zone].mean()),
            ice_slip_fraction=float(on.mean()),
            ice_first_slip_time=float(t[zone][on][0]) if on.any() else math.nan,
        )
    return row


# ------------------------------------------------------------------- backends


class NoPolicyRunner(ValueError):
    """Policy cells asked of a sweep that was given no way to run policies."""


def run_cells(cells: list[Cell], nthread: int = 1, policy_rows=None) -> list[dict]:
    """Run cells in this process (scripted ones in one batched rollout). ``policy_rows``: a
    picklable callable giving policy cells' rows by key (``agents.sweep.policy_rows``: policies
    are the agents package's, a layer above this one); policy cells without it are refused."""
    rows = {}
    scripted = [c for c in cells if c.manoeuvre != "policy"]
    items, owners = [], []
    for c in scripted:
        for m, theta, omega_dot, contact in _rig_models(c):
            items.append((c, m, theta, omega_dot, contact))
            owners.append(c.key)
    if items:
        res = simulate_batch(items, nthread)
        by_cell = {}
        for key, r in zip(owners, res):
            by_cell.setdefault(key, []).append(r)
        for c in scripted:
            rows[c.key] = _scripted_row(c, by_cell[c.key])
    policy_cells = [c for c in cells if c.manoeuvre == "policy"]
    if policy_cells:
        if policy_rows is None:
            raise NoPolicyRunner(
                "policy cells need a policy runner (policy_rows=agents.sweep.policy_rows; "
                "the command: python -m agents.sweep)"
            )
        rows.update(policy_rows(policy_cells))
    return [rows[c.key] for c in cells]


def _chunks(cells, n):
    n = max(1, min(n, len(cells)))
    return [cells[i::n] for i in range(n)]


def _run_cells_in_worker(job):
    cells, policy_rows = job
    return run_cells(cells, policy_rows=policy_rows)


class Stopped(Exception):
    """``run_sweep`` stopped early because ``stop()`` said so (the finished batches were handed out)."""


def _run_rollout(batches, done, rank, stop, workers, address, policy_rows) -> None:
    """run_sweep's batches in this process, each a batched rollout on ``workers`` threads."""
    for b in batches:
        if stop():
            raise Stopped()
        done(run_cells(b, nthread=workers, policy_rows=policy_rows))


def _run_process(batches, done, rank, stop, workers, address, policy_rows) -> None:
    """run_sweep's batches on a process pool, each batch's cells split over the workers."""
    import multiprocessing

    # Pool's context manager terminates its workers on the way out, exception or not
    with multiprocessing.get_context().Pool(workers, initializer=pool_worker_init) as pool:
        for b in batches:  # a batch's cells split over the workers, rows back in grid order
            pending = pool.map_async(_run_cells_in_worker, [(c, policy_rows) for c in _chunks(b, workers)])
            while True:  # wait in short steps, so that a stop request is seen within 0.1 s
                try:
                    parts = pending.get(timeout=0.1)
                    break
                except multiprocessing.TimeoutError:
                    if stop():
                        raise Stopped() from None
            done(sorted((r for rows in parts for r in rows), key=rank))


def _run_ray(batches, done, rank, stop, workers, address, policy_rows) -> None:
    """run_sweep's batches as Ray tasks (``address``: the cluster; started if none is)."""
    import ray

    if not ray.is_initialized():
        ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
    remote = ray.remote(run_cells)
    for b in batches:
        if stop():
            raise Stopped()
        futures = [remote.remote(c, policy_rows=policy_rows) for c in _chunks(b, workers)]
        done(sorted((r for f in futures for r in ray.get(f)), key=rank))


_BACKEND_RUNS = {"rollout": _run_rollout, "process": _run_process, "ray": _run_ray}  # (BACKENDS' runners)


def run_sweep(
    cells: list[Cell],
    backend: str = "process",
    workers: int | None = None,
    address: str | None = None,
    progress: bool = True,
    on_rows=None,
    batch: int = 25,
    stop=None,
    policy_rows=None,
) -> list[dict]:
    """Run ``cells`` on a backend; ``on_rows`` is called with each finished batch of rows,
    in grid order. ``stop``: a callable polled while batches run (every 0.1 s for the process
    pool, between batches otherwise); when it returns true the sweep raises :class:`Stopped`.
    However it ends, the process pool's workers are terminated before it returns.
    ``policy_rows``: what runs policy cells (:func:`run_cells`), refused here, before any
    worker starts, when policy cells come without it."""
    stop = stop or (lambda: False)
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if policy_rows is None and any(c.manoeuvre == "policy" for c in cells):
        raise NoPolicyRunner(
            "policy cells need a policy runner (policy_rows=agents.sweep.policy_rows; "
            "the command: python -m agents.sweep)"
        )
    if not cells:  # (a resume of a finished sweep) no pool: terminating one whose workers are still
        return []  # starting can hang for good (CPython issue 78178), and there is nothing to run
    workers = workers or os.cpu_count() or 1
    batches = [cells[i : i + batch] for i in range(0, len(cells), batch)]
    bar = None
    if progress:
        try:
            from tqdm.auto import tqdm

            bar = tqdm(total=len(cells), unit="cell", desc=f"slip sweep ({backend})")
        except ImportError:
            pass
    out = []
    order = {c.key: i for i, c in enumerate(cells)}

    def rank(row):
        return order[row["cell"]]

    def done(rows):
        out.extend(rows)
        if on_rows:
            on_rows(rows)
        if bar is not None:
            bar.update(len(rows))

    try:
        _BACKEND_RUNS[backend](batches, done, rank, stop, workers, address, policy_rows)
    finally:
        if bar is not None:
            bar.close()
    return sorted(out, key=rank)
