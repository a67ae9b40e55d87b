"""Slip across friction settings: a grid of (mu, contact model, manoeuvre, seed) cells.

Library: :func:`make_grid`, :func:`run_sweep`; command::

    python -m gimball_env.slip_sweep --mu 0.05 0.1 0.2 0.4 0.8 --contact point patch:0.5 patch:2 \\
        --manoeuvre circle brake ramp onset --out docs/slip_sweep

Scripted manoeuvres run on the ideal lean rig (:mod:`gimball_env.rig`) with the
robot's numbers, so the analytic predictions apply exactly:

- ``circle``: accelerate at omega_dot to omega_end at lean theta (the paper's run), hold.
- ``brake``: the circle, then brake at ``brake_decel`` to rest.
- ``ramp``: constant omega_dot for the whole run: the speed rises until the
  lateral share exhausts the friction, and the onset speed is measured.
- ``onset``: a patch-diameter scan (48 diameters around the elliptic boundary)
  of the circle's acceleration phase; the smallest diameter that does not
  slip is the measured onset diameter.
- ``policy``: episodes of GimBall-v0 under an SB3 zip (with its VecNormalize
  statistics, via ``--policy``) or ``model-based``; slip from the env's info.

"Slipping" is the contact on MuJoCo's elliptic friction cone (friction usage
>= 1 - 1e-3, the solver's tolerance) -- the same measure as
:class:`gimball_env.contact.SlipMeter`, computed from the rig's contact sensor.

Output: ``cells.csv`` (one row per cell and seed), ``settings.json``, and PNGs.
``--resume`` skips cells already in the CSV.  Backends: ``process`` (a
process pool, each worker running its cells as one batched ``mujoco.rollout``;
the default: fastest on these machines, see ``benchmarks/sweep_backends.py``),
``rollout`` (one batched ``mujoco.rollout`` over threads), ``ray``
(``--backend ray --address ...``, optional).  Results do not depend on the
backend: each cell's solver warm start is carried from its own state.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from gimball_env import analytic as an
from gimball_env.contact import SLIP_SPEED_THRESHOLD, contact_slip, friction_usage
from gimball_env.params import ContactParams, RobotParams
from gimball_env.rig import RIG_SIM, RigConfig, drive_commands, rig_mjcf, settle

MANOEUVRES = ("circle", "brake", "ramp", "onset", "policy")
USAGE_SLIP = 1.0 - 1e-3  # on the cone, to the solver's tolerance
ONSET_SCAN = 48  # diameters in an onset scan
CHUNK = 200  # rollout steps per chunk (0.05 s at h = 0.25 ms)

COLUMNS = [
    "cell", "mu", "contact_model", "patch_diameter_mm", "manoeuvre", "seed", "theta", "omega_dot", "omega_end",
    "duration", "slip_mean", "slip_max", "spin_slip_mean", "spin_slip_max", "first_slip_time", "slip_fraction",
    "friction_usage_max", "radius_measured", "radius_kinematic", "radius_dynamic", "radius_err_kinematic",
    "radius_err_dynamic", "left_path", "onset_speed", "pred_mu_a", "pred_d_linear_mm", "pred_d_elliptic_mm",
    "pred_onset_speed", "onset_d_mm",
]  # fmt: skip


@dataclass(frozen=True)
class Cell:
    mu: float
    contact: str  # "point" or "patch:<diameter in mm>"
    manoeuvre: str
    seed: int = 0
    theta: float = 0.2
    omega_dot: float = 1.0
    omega_end: float = 1.0
    duration: float = 10.0
    brake_decel: float = 4.0
    policy: str | None = None

    @property
    def key(self) -> str:
        return f"{self.manoeuvre}|{self.contact}|mu={self.mu:g}|seed={self.seed}"

    def contact_params(self, diameter_mm: float | None = None) -> ContactParams:
        if self.contact == "point":
            return ContactParams("point", self.mu)
        d = float(self.contact.split(":", 1)[1]) if diameter_mm is None else diameter_mm
        return ContactParams("patch", self.mu, d * 1e-3)

    def jittered(self) -> tuple[float, float]:
        """(theta, omega_dot): nominal for seed 0, else within +-5 % (a neighbourhood of the manoeuvre)."""
        if self.seed == 0:
            return self.theta, self.omega_dot
        rng = np.random.default_rng(self.seed)
        return self.theta * rng.uniform(0.95, 1.05), self.omega_dot * rng.uniform(0.95, 1.05)


def parse_contact(spec: str) -> str:
    if spec == "point":
        return spec
    if spec.startswith("patch:"):
        try:
            d = float(spec.split(":", 1)[1])
        except ValueError:
            raise ValueError(f"contact must be 'point' or 'patch:<diameter mm>', got {spec!r}") from None
        if not d > 0:
            raise ValueError(f"contact patch diameter must be > 0 mm, got {spec!r}")
        return f"patch:{d:g}"
    raise ValueError(f"contact must be 'point' or 'patch:<diameter mm>', got {spec!r}")


def make_grid(mus, contacts, manoeuvres, seeds=(0,), **kw) -> list[Cell]:
    """All cells of the grid, validated: every list non-empty, mu > 0, known manoeuvres."""
    for name, values in (("mu", mus), ("contact", contacts), ("manoeuvre", manoeuvres), ("seeds", seeds)):
        if len(values) == 0:
            raise ValueError(f"{name} must be a non-empty list")
    for mu in mus:
        if not (isinstance(mu, (int, float)) and math.isfinite(mu) and mu > 0):
            raise ValueError(f"mu must be finite and > 0, got {mu!r}")
    for m in manoeuvres:
        if m not in MANOEUVRES:
            raise ValueError(f"manoeuvre must be one of {MANOEUVRES}, got {m!r}")
    if "policy" in manoeuvres and not kw.get("policy"):
        raise ValueError("manoeuvre 'policy' needs policy= (an SB3 .zip / run dir, or 'model-based')")
    contacts = [parse_contact(c) for c in contacts]
    cells = []
    for man in manoeuvres:
        for c in contacts:
            if man == "onset" and c != contacts[0] and not c.startswith("patch"):
                continue
            for mu in mus:
                for s in seeds:
                    if man == "onset":
                        c_onset = "patch:1"  # the scan chooses the diameters
                        cell = Cell(float(mu), c_onset, man, int(s), **kw)
                    else:
                        cell = Cell(float(mu), c, man, int(s), **kw)
                    cells.append(cell)
    # onset cells do not depend on the contact list: deduplicate; drop patches
    # below MuJoCo's torsion floor (mu d / 3 < 1e-5 m) with a warning
    seen, out, dropped = set(), [], []
    for c in cells:
        if c.key in seen:
            continue
        seen.add(c.key)
        if c.manoeuvre != "onset":
            try:
                c.contact_params()
            except ValueError:
                dropped.append(c.key)
                continue
        out.append(c)
    if dropped:
        import warnings

        warnings.warn(f"slip sweep: {len(dropped)} cells dropped, patch below MuJoCo's torsion floor: {dropped}")
    if not out:
        raise ValueError("the grid has no valid cell (every patch is below MuJoCo's torsion floor)")
    return out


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
        if cell.manoeuvre == "brake":
            tb = ta + 1.0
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


def simulate_batch(items, nthread: int = 1) -> list[dict]:
    """Run rig items ``[(cell, model, theta, omega_dot, contact)]`` in one batched
    ``mujoco.rollout``, chunk by chunk, and reduce each to per-step statistics."""
    robot = RobotParams()
    R = robot.radius
    h = RIG_SIM.timestep
    models, ctrls, initial, stats = [], [], [], []
    kv = RigConfig().drive_kv
    for cell, m, theta, omega_dot, contact in items:
        t, w, wd, angle = _omega_profile(cell, theta, omega_dot)
        d = mujoco.MjData(m)
        q0 = settle(m, d)
        ctrls.append(drive_commands(m, theta, kv, q0 + angle, w, wd, robot))
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        s = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, s, spec)
        initial.append(s)
        models.append(m)
        stats.append({"n": 0, "slip_sum": 0.0, "slip_max": 0.0, "spin_sum": 0.0, "spin_max": 0.0, "first": math.nan,
                      "slipping": 0, "usage_max": 0.0, "onset_speed": math.nan})  # fmt: skip
    nstep = max(len(c) for c in ctrls)
    nq = models[0].nq
    jx, jy, jyaw, jspin = (int(models[0].joint(n).qposadr[0]) for n in ("x", "y", "yaw", "spin"))
    vx, vy, vyaw, vspin = (int(models[0].joint(n).dofadr[0]) for n in ("x", "y", "yaw", "spin"))
    datas = [mujoco.MjData(models[0]) for _ in range(max(nthread, 1))]
    state = np.array(initial)
    nb = len(models)
    final = state
    nv = models[0].nv
    # qacc warm start carried across chunks: with the rig's Euler integrator
    # qvel(n+1) = qvel(n) + h qacc(n) exactly, so the last two states give it.
    # (A cold start at every chunk let the stiff torsion solve stop early and
    # moved the onset by 2 % at mu = 0.07.)
    assert RIG_SIM.integrator == "Euler"
    warm = np.zeros((nb, nv))
    for c0 in range(0, nstep, CHUNK):
        c1 = min(c0 + CHUNK, nstep)
        ctrl = np.zeros((nb, c1 - c0, 2))
        for b, cc in enumerate(ctrls):
            seg = cc[c0:c1]
            ctrl[b, : len(seg)] = seg
            if len(seg) < c1 - c0:  # shorter cells hold their last command
                ctrl[b, len(seg):] = cc[-1]
        out, sens = mujoco.rollout.rollout(models, datas, state, ctrl, initial_warmstart=warm)
        state = out[:, -1]
        if out.shape[1] >= 2:
            warm = (out[:, -1, 1 + nq : 1 + nq + nv] - out[:, -2, 1 + nq : 1 + nq + nv]) / h
        final = state
        # per-step quantities, (nb, chunk)
        qv = out[:, :, 1 + nq : 1 + nq + models[0].nv]
        yaw = out[:, :, 1 + jyaw]
        for b, (cell, m, theta, omega_dot, contact) in enumerate(items):
            n_valid = min(len(ctrls[b]), c1) - c0
            if n_valid <= 0:
                continue
            st = stats[b]
            W, Om = qv[b, :n_valid, vspin], qv[b, :n_valid, vyaw]
            ps = yaw[b, :n_valid]
            # shell angular velocity: Omega e_z + omega zeta, zeta = Rz(yaw) (0, cos, -sin)
            wx = -W * math.cos(theta) * np.sin(ps)
            wy = W * math.cos(theta) * np.cos(ps)
            wz = Om - W * math.sin(theta)
            slip, spin = contact_slip(qv[b, :n_valid, vx], qv[b, :n_valid, vy], wx, wy, wz, R)
            f = sens[b, :n_valid]
            mu_t = contact.torsion_coefficient  # 0 for a point contact
            _, _, usage = friction_usage(f[:, 3], np.hypot(f[:, 1], f[:, 2]), np.abs(f[:, 6]), contact.friction, mu_t)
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
                st["onset_speed"] = float(np.hypot(qv[b, i, vx], qv[b, i, vy]))
    results = []
    for b, (cell, m, theta, omega_dot, contact) in enumerate(items):
        st = stats[b]
        qvb = final[b, 1 + nq :]
        results.append({
            "theta": theta, "omega_dot": omega_dot, "contact": contact,
            "slip_mean": st["slip_sum"] / max(st["n"], 1), "slip_max": st["slip_max"],
            "spin_slip_mean": st["spin_sum"] / max(st["n"], 1), "spin_slip_max": st["spin_max"],
            "first_slip_time": st["first"], "slip_fraction": st["slipping"] / max(st["n"], 1),
            "friction_usage_max": st["usage_max"], "onset_speed": st["onset_speed"],
            "final_speed": float(np.hypot(qvb[vx], qvb[vy])), "final_yaw_rate": float(qvb[vyaw]),
            "final_xy": (float(final[b, 1 + jx]), float(final[b, 1 + jy])),
        })  # fmt: skip
    return results


def _scripted_row(cell: Cell, res: list[dict]) -> dict:
    robot = RobotParams()
    R, I0, I, m = robot.radius, robot.shell_axial_inertia, robot.shell_transverse_inertia, robot.total_mass
    theta, omega_dot = res[0]["theta"], res[0]["omega_dot"]
    row = {k: math.nan for k in COLUMNS}
    row.update(cell=cell.key, mu=cell.mu, manoeuvre=cell.manoeuvre, seed=cell.seed, theta=theta, omega_dot=omega_dot,
               omega_end=cell.omega_end, duration=cell.duration, contact_model=res[0]["contact"].model)  # fmt: skip
    ell, lin = (float(d) for d in an.onset_diameters(cell.mu, cell.omega_end, omega_dot, theta))
    row.update(pred_d_elliptic_mm=1e3 * ell, pred_d_linear_mm=1e3 * lin,
               pred_mu_a=float(an.lateral_friction_share(cell.omega_end, omega_dot, theta, R)))  # fmt: skip
    if cell.manoeuvre == "onset":
        not_slipped = [r["contact"].patch_diameter for r in res if r["friction_usage_max"] < USAGE_SLIP]
        row["onset_d_mm"] = 1e3 * min(not_slipped) if not_slipped else math.inf
        row["patch_diameter_mm"] = math.nan
        worst = res[0]
    else:
        worst = res[0]
        c = worst["contact"]
        row["patch_diameter_mm"] = 1e3 * c.patch_diameter if c.model == "patch" else 0.0
    for k in ("slip_mean", "slip_max", "spin_slip_mean", "spin_slip_max", "first_slip_time", "slip_fraction",
              "friction_usage_max", "onset_speed"):  # fmt: skip
        row[k] = worst[k]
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
        if c.model == "point":
            k = float(an.precession_gain("dynamic", theta, I, I0))
            w = an.lateral_share_limit_speed(cell.mu, omega_dot, theta, R, k=k)
        else:
            # elliptic cone: mu_a^2 + (Tz / (mu_t m g))^2 = mu^2 with the patch's torsion
            tz = an.needed_friction_torque(omega_dot, theta, I, I0)
            cap = an.patch_torque_capacity(cell.mu, m, c.patch_diameter)
            if cap <= tz:  # the patch cannot carry (27) at all: it slips from the start
                w = 0.0
            else:
                w = an.lateral_share_limit_speed(cell.mu * math.sqrt(1 - (tz / cap) ** 2), omega_dot, theta, R)
        row["pred_onset_speed"] = float(an.ball_speed(w, theta, R))
    return row


# ---------------------------------------------------------------- policy runs


def _policy_row(cell: Cell) -> dict:
    import gymnasium as gym

    import gimball_env  # noqa: F401
    from agents.evaluate import make_policy

    policy = make_policy(cell.policy)
    c = cell.contact_params()
    task = getattr(policy, "task", {})  # a trained policy runs on the task it was trained for
    env = gym.make("GimBall-v0", **task, contact_model=c.model, friction=cell.mu, patch_diameter=c.patch_diameter)
    obs, _ = env.reset(seed=cell.seed)
    policy.reset(env.unwrapped)
    dt = env.unwrapped.dt
    slips, spins, usage, first, term = [], [], [], math.nan, False
    for i in range(max(int(round(cell.duration / dt)), 1)):
        obs, r, term, trunc, info = env.step(policy(obs, env.unwrapped))
        slips.append(info["slip_speed"])
        spins.append(abs(info["spin_slip"]))
        usage.append(info["friction_usage"])
        if math.isnan(first) and info["slipping"]:
            first = (i + 1) * dt
        if term or trunc:
            break
    env.close()
    slips = np.array(slips)
    row = {k: math.nan for k in COLUMNS}
    row.update(cell=cell.key, mu=cell.mu, contact_model=c.model, manoeuvre="policy", seed=cell.seed,
               duration=cell.duration, patch_diameter_mm=1e3 * c.patch_diameter if c.model == "patch" else 0.0,
               slip_mean=float(slips.mean()), slip_max=float(slips.max()), spin_slip_mean=float(np.mean(spins)),
               spin_slip_max=float(np.max(spins)), first_slip_time=first,
               slip_fraction=float(np.mean(slips > SLIP_SPEED_THRESHOLD)), friction_usage_max=float(np.max(usage)),
               left_path=bool(term))  # fmt: skip
    return row


# ------------------------------------------------------------------- backends


def run_cells(cells: list[Cell], nthread: int = 1) -> list[dict]:
    """Run cells in this process (scripted ones in one batched rollout)."""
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
    for c in cells:
        if c.manoeuvre == "policy":
            rows[c.key] = _policy_row(c)
    return [rows[c.key] for c in cells]


def _chunks(cells, n):
    n = max(1, min(n, len(cells)))
    return [cells[i::n] for i in range(n)]


def run_sweep(cells: list[Cell], backend: str = "process", workers: int | None = None, address: str | None = None,
              progress: bool = True, on_rows=None, batch: int = 25) -> list[dict]:
    """Run ``cells`` on a backend; ``on_rows`` is called with each finished batch of rows."""  # fmt: skip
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

    if backend == "rollout":
        for b in batches:
            done(run_cells(b, nthread=workers))
    elif backend == "process":
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(workers) as ex:
            for b in batches:  # a batch's cells split over the workers, rows back in grid order
                done(sorted((r for rows in ex.map(run_cells, _chunks(b, workers)) for r in rows), key=rank))
    elif backend == "ray":
        import ray

        if not ray.is_initialized():
            ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
        remote = ray.remote(run_cells)
        for b in batches:
            futures = [remote.remote(c) for c in _chunks(b, workers)]
            done(sorted((r for f in futures for r in ray.get(f)), key=rank))
    else:
        raise ValueError(f"backend must be 'rollout', 'process' or 'ray', got {backend!r}")
    if bar is not None:
        bar.close()
    return sorted(out, key=rank)


# ------------------------------------------------------------------ files


def read_csv(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def write_rows(path: Path, rows: list[dict], append: bool):
    new = not (append and path.exists())
    with open(path, "a" if not new else "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        if new:
            w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, math.nan) for k in COLUMNS})


def plots(rows: list[dict], out: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def f(r, k):
        return float(r[k])

    # 1. slip vs mu per contact model (circle and brake)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, man in zip(axes, ("circle", "brake")):
        groups = {}
        for r in rows:
            if r["manoeuvre"] == man and int(r["seed"]) == 0:
                label = "point" if r["contact_model"] == "point" else f"patch {f(r, 'patch_diameter_mm'):g} mm"
                groups.setdefault(label, []).append((f(r, "mu"), f(r, "slip_fraction"), f(r, "spin_slip_mean")))
        for label, pts in sorted(groups.items()):
            pts.sort()
            ax.plot([p[0] for p in pts], [100 * p[1] for p in pts], "o-", label=label)
        ax.set_xscale("log")
        ax.set_xlabel("μ")
        ax.set_ylabel("time on the friction cone (%)")
        ax.set_title(f"{man}: slip vs friction")
        ax.grid(alpha=0.3)
        if groups:
            ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "slip_vs_mu.png", dpi=110)
    plt.close(fig)

    # 2. onset map over (mu, d): circle cells with a patch, plus the onset scans
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for r in rows:
        if r["manoeuvre"] == "circle" and r["contact_model"] == "patch" and int(r["seed"]) == 0:
            slipped = f(r, "friction_usage_max") >= USAGE_SLIP
            ax.plot(f(r, "mu"), f(r, "patch_diameter_mm"), "x" if slipped else "o", color="C3" if slipped else "C2",
                    mfc="none", ms=8)  # fmt: skip
    on = [r for r in rows if r["manoeuvre"] == "onset" and int(r["seed"]) == 0]
    if on:
        ax.plot([f(r, "mu") for r in on], [f(r, "onset_d_mm") for r in on], "k*", ms=10, label="measured onset (scan)")
    mus = np.geomspace(0.03, 1.5, 200)
    ell, lin = (1e3 * d for d in an.onset_diameters(mus, 1.0, 1.0, 0.2))
    ax.plot(mus, ell, "-", color="C0", label="elliptic cone boundary")
    ax.plot(mus, lin, "--", color="C1", label="paper's (35), linear budget")
    ax.plot([], [], "x", color="C3", label="slipped")
    ax.plot([], [], "o", color="C2", mfc="none", label="held")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("μ")
    ax.set_ylabel("patch diameter (mm)")
    ax.set_title("Slip onset, lean 0.2 rad, 1 rad/s² to 1 rad/s")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "onset_map.png", dpi=110)
    plt.close(fig)

    # 3. onset speed vs mu (ramp)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    groups = {}
    for r in rows:
        if r["manoeuvre"] == "ramp" and int(r["seed"]) == 0:
            label = "point" if r["contact_model"] == "point" else f"patch {f(r, 'patch_diameter_mm'):g} mm"
            groups.setdefault(label, []).append((f(r, "mu"), f(r, "onset_speed"), f(r, "pred_onset_speed")))
    for i, (label, pts) in enumerate(sorted(groups.items())):
        pts.sort()
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o", color=f"C{i}", label=f"{label}: measured")
        ax.plot([p[0] for p in pts], [p[2] for p in pts], "-", color=f"C{i}", label=f"{label}: predicted")
    ax.set_xlabel("μ")
    ax.set_ylabel("ball speed at slip onset (m/s)")
    ax.set_title("Speed ramp (1 rad/s², lean 0.2) until slip")
    ax.grid(alpha=0.3)
    if groups:
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "onset_speed.png", dpi=110)
    plt.close(fig)


def report(rows: list[dict]) -> str:
    """Markdown: where simulation and prediction agree and where they part."""

    def f(r, k):
        return float(r[k])

    out = ["# Slip sweep report", ""]
    on = sorted((r for r in rows if r["manoeuvre"] == "onset" and int(r["seed"]) == 0), key=lambda r: f(r, "mu"))
    if on:
        out += ["## Onset diameter (acceleration 1 rad/s² to 1 rad/s, lean 0.2): scan vs prediction", "",
                "| μ | measured (mm) | elliptic (mm) | diff | paper's (35) (mm) | (35) vs measured |", "|---|---|---|---|---|---|"]  # fmt: skip
        for r in on:
            out.append(f"| {f(r, 'mu'):g} | {f(r, 'onset_d_mm'):.4f} | {f(r, 'pred_d_elliptic_mm'):.4f} "
                       f"| {100 * (f(r, 'onset_d_mm') / f(r, 'pred_d_elliptic_mm') - 1):+.2f} % | {f(r, 'pred_d_linear_mm'):.4f} "
                       f"| {100 * (f(r, 'pred_d_linear_mm') / f(r, 'onset_d_mm') - 1):+.1f} % |")  # fmt: skip
        out += ["", "The elliptic boundary is what MuJoCo's cone implements; the scan resolves it to its ~1 % "
                "spacing. The paper's linear budget parts from the simulation by the amounts in the last column: "
                "it is conservative, most at low μ.", ""]  # fmt: skip
    ramp = sorted((r for r in rows if r["manoeuvre"] == "ramp" and int(r["seed"]) == 0),
                  key=lambda r: (r["contact_model"], f(r, "patch_diameter_mm"), f(r, "mu")))  # fmt: skip
    if ramp:
        out += ["## Onset speed under a 1 rad/s² speed ramp: measured vs predicted", "",
                "| contact | μ | measured (m/s) | predicted (m/s) | diff |", "|---|---|---|---|---|"]  # fmt: skip
        for r in ramp:
            c = "point" if r["contact_model"] == "point" else f"patch {f(r, 'patch_diameter_mm'):g} mm"
            m, p = f(r, "onset_speed"), f(r, "pred_onset_speed")
            if p == 0.0:
                diff = "slips at once, as predicted" if m < 0.05 else "predicted to slip at once"
            elif math.isfinite(m) and math.isfinite(p):
                diff = f"{100 * (m / p - 1):+.2f} %"
            else:
                diff = "no slip in the run" if math.isfinite(p) else "–"
            out.append(f"| {c} | {f(r, 'mu'):g} | {m:.4f} | {p:.4f} | {diff} |")
        out += ["", "Predicted: the speed at which the lateral share (29-31) on the model's path (kinematic for a "
                "patch, dynamic for a point contact) exhausts μ, reduced on a patch by the torsion it must carry "
                "(elliptic cone). 'no slip in the run': the ramp ended before the predicted speed.", ""]  # fmt: skip
    circ = [r for r in rows if r["manoeuvre"] == "circle" and int(r["seed"]) == 0]
    if circ:
        held = [r for r in circ if f(r, "friction_usage_max") < USAGE_SLIP]
        worst_kin = max((abs(f(r, "radius_err_kinematic")) for r in held if r["contact_model"] == "patch"), default=math.nan)
        worst_dyn = max((abs(f(r, "radius_err_dynamic")) for r in held if r["contact_model"] == "point"), default=math.nan)
        out += ["## Circles", "",
                f"Cells that never reached the cone: {len(held)} of {len(circ)}. Their steady radius matches the "
                f"kinematic R/tan θ (patch) within {100 * worst_kin:.3f} % and the dynamic (17) (point) within "
                f"{100 * worst_dyn:.3f} %. Cells that slid during the acceleration end between the two models "
                "(a patch too small for the needed torque, eq. 27) and are flagged in `left_path` when the steady "
                "circle is off both by more than 5 %.", ""]  # fmt: skip
    return "\n".join(out) + "\n"


def build_parser():
    ap = argparse.ArgumentParser(description="Slip across friction settings (GimBall lean rig and env)")
    ap.add_argument("--mu", type=float, nargs="+", default=[0.05, 0.1, 0.2, 0.4, 0.8])
    ap.add_argument("--contact", nargs="+", default=["point", "patch:0.5", "patch:1", "patch:2"])
    ap.add_argument("--manoeuvre", nargs="+", default=["circle", "brake", "ramp", "onset"])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--duration", type=float, default=10.0, help="s per scripted run")
    ap.add_argument("--theta", type=float, default=0.2)
    ap.add_argument("--omega-dot", type=float, default=1.0)
    ap.add_argument("--omega-end", type=float, default=1.0)
    ap.add_argument("--policy", default=None, help="for manoeuvre 'policy': SB3 zip / run dir, or 'model-based'")
    ap.add_argument("--backend", choices=["process", "rollout", "ray"], default="process",
                    help="process (default, fastest here), rollout (threads), ray")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--address", default=None, help="Ray cluster address (backend ray)")
    ap.add_argument("--out", type=Path, default=Path("slip_sweep_out"))
    ap.add_argument("--resume", action="store_true", help="skip cells already in <out>/cells.csv")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--no-progress", action="store_true")
    return ap


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        cells = make_grid(args.mu, args.contact, args.manoeuvre, args.seeds, duration=args.duration,
                          theta=args.theta, omega_dot=args.omega_dot, omega_end=args.omega_end,
                          policy=args.policy)  # fmt: skip
    except ValueError as e:
        raise SystemExit(f"slip_sweep: {e}")
    args.out.mkdir(parents=True, exist_ok=True)
    csv_path = args.out / "cells.csv"
    done = {r["cell"] for r in read_csv(csv_path)} if args.resume else set()
    todo = [c for c in cells if c.key not in done]
    settings = {**{k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()},
                "cells": len(cells), "skipped": len(cells) - len(todo)}  # fmt: skip
    (args.out / "settings.json").write_text(json.dumps(settings, indent=1))
    t0 = time.time()
    if not args.resume or not csv_path.exists():
        write_rows(csv_path, [], append=False)
    run_sweep(todo, args.backend, args.workers, args.address, progress=not args.no_progress,
              on_rows=lambda rows: write_rows(csv_path, rows, append=True))  # fmt: skip
    wall = time.time() - t0
    rows = read_csv(csv_path)
    print(f"{len(todo)} cells run ({len(cells) - len(todo)} skipped) in {wall:.1f} s"
          f" ({len(todo) / wall if wall > 0 and todo else 0:.1f} cells/s, backend {args.backend}); wrote {csv_path}")  # fmt: skip
    (args.out / "report.md").write_text(report(rows))
    if not args.no_plots:
        plots(rows, args.out)
        print(f"plots: {args.out}/slip_vs_mu.png, onset_map.png, onset_speed.png; report: {args.out}/report.md")
    return rows


if __name__ == "__main__":
    main()
