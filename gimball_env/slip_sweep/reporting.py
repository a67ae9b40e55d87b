"""What the sweep's table shows: ``report.md`` and three figures, written from the rows alone.

Every sentence that states a finding is computed from the rows it is about;
a section or panel with no rows to show says so instead of staying empty.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from gimball_env import analytic as an
from gimball_env.slip_sweep.simulate import USAGE_SLIP

ON_MODEL = 0.01  # a steady radius within 1 % of a model's is "on" that model


def f(r, k) -> float:
    return float(r[k])


def _seed0(rows, manoeuvre):
    return [r for r in rows if r["manoeuvre"] == manoeuvre and int(r["seed"]) == 0]


def _label(r) -> str:
    return "point" if r["contact_model"] == "point" else f"patch {f(r, 'patch_diameter_mm'):g} mm"


def _slid(r) -> bool:
    return f(r, "friction_usage_max") >= USAGE_SLIP


def _nothing(ax, what: str):
    ax.text(
        0.5, 0.5, f"no {what} in this sweep", ha="center", va="center", transform=ax.transAxes, fontsize=11, color="0.4"
    )
    ax.set_xticks([])
    ax.set_yticks([])


def plots(rows: list[dict], out: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gimball_env.files import atomic_write

    for name, draw in (
        ("slip_vs_mu.png", _slip_figure),
        ("onset_map.png", _onset_map_figure),
        ("onset_speed.png", _onset_speed_figure),
    ):
        fig = draw(plt, rows)
        fig.tight_layout()
        atomic_write(Path(out) / name, lambda fh: fig.savefig(fh, format="png", dpi=110))
        plt.close(fig)


def _slip_figure(plt, rows: list[dict]):
    """Time on the friction cone against μ, a panel per manoeuvre that ran (circle, brake, policy)."""
    # 1. time on the friction cone vs mu, one panel per manoeuvre that ran (circle, brake, policy)
    shown = [m for m in ("circle", "brake", "policy") if _seed0(rows, m)] or ["circle"]
    fig, axes = plt.subplots(1, len(shown), figsize=(5.5 * len(shown), 4), squeeze=False)
    for ax, man in zip(axes[0], shown):
        groups = {}
        for r in _seed0(rows, man):
            groups.setdefault(_label(r), []).append((f(r, "mu"), f(r, "slip_fraction")))
        if not groups:
            _nothing(ax, "circle, brake or policy cells")
            continue
        for label, pts in sorted(groups.items()):
            pts.sort()
            ax.plot([p[0] for p in pts], [100 * p[1] for p in pts], "o-", label=label)
        ax.set_xscale("log")
        ax.set_xlabel("μ")
        ax.set_ylabel("time on the friction cone (% of the run)")
        ax.set_title(
            {
                "circle": "circle: accelerate to 1 rad/s at lean θ, hold",
                "brake": "circle, then brake to rest",
                "policy": "policy episodes in GimBall-v0",
            }[man],
            fontsize=10,
        )
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return fig


def _onset_map_figure(plt, rows: list[dict]):
    """The onset map over (μ, d): the patch circle cells and the onset scans, the two boundaries."""
    # 2. onset map over (mu, d): circle cells with a patch, plus the onset scans
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    circles = [r for r in _seed0(rows, "circle") if r["contact_model"] == "patch"]
    on = _seed0(rows, "onset")
    if not circles and not on:
        _nothing(ax, "patch circle or onset cells")
    else:
        for r in circles:
            ax.plot(
                f(r, "mu"),
                f(r, "patch_diameter_mm"),
                "x" if _slid(r) else "o",
                color="C3" if _slid(r) else "C2",
                mfc="none",
                ms=8,
            )
        if on:
            ax.plot(
                [f(r, "mu") for r in on], [f(r, "onset_d_mm") for r in on], "k*", ms=10, label="measured onset (scan)"
            )
        ref = (on or circles)[0]
        theta, wd, we = f(ref, "theta"), f(ref, "omega_dot"), f(ref, "omega_end")
        mus = np.geomspace(0.03, 1.5, 200)
        ell, lin = (1e3 * d for d in an.onset_diameters(mus, we, wd, theta))
        ax.plot(mus, ell, "-", color="C0", label="elliptic cone boundary")
        ax.plot(mus, lin, "--", color="C1", label="paper's (35), linear budget")
        ax.plot([], [], "x", color="C3", label="slipped")
        ax.plot([], [], "o", color="C2", mfc="none", label="held")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("μ")
        ax.set_ylabel("patch diameter (mm)")
        ax.set_title(f"Slip onset, lean {theta:g} rad, {wd:g} rad/s² to {we:g} rad/s")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    return fig


def _onset_speed_figure(plt, rows: list[dict]):
    """The onset speed against μ under the speed ramp, measured and predicted."""
    # 3. onset speed vs mu (ramp)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    groups = {}
    for r in _seed0(rows, "ramp"):
        groups.setdefault(_label(r), []).append((f(r, "mu"), f(r, "onset_speed"), f(r, "pred_onset_speed")))
    if not groups:
        _nothing(ax, "ramp cells")
    else:
        for i, (label, pts) in enumerate(sorted(groups.items())):
            pts.sort()
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o", color=f"C{i}", label=f"{label}: measured")
            ax.plot([p[0] for p in pts], [p[2] for p in pts], "-", color=f"C{i}", label=f"{label}: predicted")
        r0 = _seed0(rows, "ramp")[0]
        ax.set_xlabel("μ")
        ax.set_ylabel("ball speed at slip onset (m/s)")
        ax.set_title(f"Speed ramp ({f(r0, 'omega_dot'):g} rad/s², lean {f(r0, 'theta'):g} rad) until slip")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return fig


def _pct(x: float) -> str:
    return f"{100 * x:.2g} %" if abs(x) >= 1e-5 else f"{100 * x:.1e} %"


def report(rows: list[dict]) -> str:
    """Markdown: where simulation and prediction agree and where they part."""
    out = ["# Slip sweep report", ""]
    if not rows:
        return "\n".join(out + ["No cells in this sweep.", ""])
    out += _onset_section(rows) + _ramp_section(rows)
    circ = _seed0(rows, "circle")
    if circ:
        out += ["## Circles", ""] + _circle_findings(circ) + [""]
    out += _brake_section(rows) + _ice_section(rows) + _policy_section(rows)
    return "\n".join(out) + "\n"


def _onset_section(rows: list[dict]) -> list[str]:
    """The onset diameters: the scan against the elliptic boundary and the paper's (35)."""
    out = []
    on = sorted(_seed0(rows, "onset"), key=lambda r: f(r, "mu"))
    if on:
        r0 = on[0]
        out += [
            f"## Onset diameter (acceleration {f(r0, 'omega_dot'):g} rad/s² to {f(r0, 'omega_end'):g} rad/s, "
            f"lean {f(r0, 'theta'):g} rad): scan vs prediction",
            "",
            "| μ | measured (mm) | elliptic (mm) | diff | paper's (35) (mm) | (35) vs measured |",
            "|---|---|---|---|---|---|",
        ]
        for r in on:
            out.append(
                f"| {f(r, 'mu'):g} | {f(r, 'onset_d_mm'):.4f} | {f(r, 'pred_d_elliptic_mm'):.4f} "
                f"| {100 * (f(r, 'onset_d_mm') / f(r, 'pred_d_elliptic_mm') - 1):+.2f} % | {f(r, 'pred_d_linear_mm'):.4f} "
                f"| {100 * (f(r, 'pred_d_linear_mm') / f(r, 'onset_d_mm') - 1):+.1f} % |"
            )
        diffs = [f(r, "onset_d_mm") / f(r, "pred_d_elliptic_mm") - 1 for r in on]
        lin = [f(r, "pred_d_linear_mm") / f(r, "onset_d_mm") - 1 for r in on]
        spread = (
            f"{100 * min(diffs):+.2f} %"
            if round(min(diffs), 4) == round(max(diffs), 4)
            else f"{100 * min(diffs):+.2f} % to {100 * max(diffs):+.2f} %"
        )
        out += [
            "",
            f"The measured onset lies {spread} from the elliptic "
            "boundary, which is what MuJoCo's cone implements (the scan's diameters are ~1 % apart). The paper's "
            f"linear budget (35) lies {100 * min(lin):+.1f} % to {100 * max(lin):+.1f} % from the measured onset"
            + (", most at low μ." if lin[0] >= lin[-1] else "."),
            "",
        ]
    return out


def _ramp_section(rows: list[dict]) -> list[str]:
    """The onset speeds under a speed ramp against the prediction."""
    out = []
    ramp = sorted(_seed0(rows, "ramp"), key=lambda r: (r["contact_model"], f(r, "patch_diameter_mm"), f(r, "mu")))
    if ramp:
        out += [
            "## Onset speed under a speed ramp: measured vs predicted",
            "",
            "| contact | μ | measured (m/s) | predicted (m/s) | diff |",
            "|---|---|---|---|---|",
        ]
        for r in ramp:
            m, p = f(r, "onset_speed"), f(r, "pred_onset_speed")
            if p == 0.0:
                diff = "slips at once, as predicted" if m < 0.05 else "predicted to slip at once"
            elif math.isfinite(m) and math.isfinite(p):
                diff = f"{100 * (m / p - 1):+.2f} %"
            else:
                diff = "no slip in the run" if math.isfinite(p) else "–"
            out.append(f"| {_label(r)} | {f(r, 'mu'):g} | {m:.4f} | {p:.4f} | {diff} |")
        out += [
            "",
            "Predicted: the speed at which the lateral share (29-31) on the model's path (kinematic for a "
            "patch, dynamic for a point contact) exhausts μ, reduced on a patch by the torsion it must carry "
            "(elliptic cone). 'no slip in the run': the ramp ended before the predicted speed.",
            "",
        ]
    return out


def _brake_section(rows: list[dict]) -> list[str]:
    """Which brake cells slid, per contact."""
    out = []
    brake = _seed0(rows, "brake")
    if brake:
        slid = [r for r in brake if _slid(r)]
        per = {}
        for r in brake:
            per.setdefault(_label(r), []).append(r)
        parts = []
        for label, rs in sorted(per.items()):
            s_mu = sorted(f(r, "mu") for r in rs if _slid(r))
            h_mu = sorted(f(r, "mu") for r in rs if not _slid(r))
            parts.append(
                f"{label}: slid at μ = {', '.join(f'{m:g}' for m in s_mu) or 'none'}, held at μ = "
                f"{', '.join(f'{m:g}' for m in h_mu) or 'none'}"
            )
        out += [
            "## Brake",
            "",
            f"{len(slid)} of {len(brake)} brake cells (the circle, then braking to rest) reached "
            "the friction cone. " + "; ".join(parts) + ".",
            "",
        ]
    return out


def _policy_section(rows: list[dict]) -> list[str]:
    """The policy episodes: slip, time slipping, first slip, early ends (and on the zones)."""
    out = []
    pol = sorted(_seed0(rows, "policy"), key=lambda r: (r["contact_model"], f(r, "patch_diameter_mm"), f(r, "mu")))
    if pol:
        out += [
            "## Policy episodes",
            "",
            "| contact | μ | seed | slip mean / max (cm/s) | spin slip mean (rad/s) "
            "| time slipping | first slip (s) | left the path |",
            "|---|---|---|---|---|---|---|---|",
        ]
        zoned = any(f(r, "ice_time") > 0 for r in pol)
        if zoned:
            out[-2] = out[-2] + " on zones: time / slip mean (cm/s) / time slipping |"
            out[-1] = out[-1] + "---|"
        for r in sorted(
            (r for r in rows if r["manoeuvre"] == "policy"),
            key=lambda r: (r["contact_model"], f(r, "patch_diameter_mm"), f(r, "mu"), int(r["seed"])),
        ):
            first = f(r, "first_slip_time")
            zone = ""
            if zoned:
                zone = (
                    f" {f(r, 'ice_time'):.1f} s / {100 * f(r, 'ice_slip_mean'):.3f} / {100 * f(r, 'ice_slip_fraction'):.1f} % |"
                    if f(r, "ice_time") > 0
                    else " never on one |"
                )
            out.append(
                f"| {_label(r)} | {f(r, 'mu'):g} | {r['seed']} | {100 * f(r, 'slip_mean'):.3f} / "
                f"{100 * f(r, 'slip_max'):.2f} | {f(r, 'spin_slip_mean'):.4f} | {100 * f(r, 'slip_fraction'):.1f} % "
                f"| {'never' if math.isnan(first) else f'{first:.2f}'} | {r['left_path']} |" + zone
            )
        ended = sum(r["left_path"] == "True" for r in pol)
        worst = max(pol, key=lambda r: f(r, "slip_fraction"))
        out += [
            "",
            f"Episodes of {f(pol[0], 'duration'):g} s. {ended} of {len(pol)} ended early; the most slip: "
            f"{_label(worst)} at μ = {f(worst, 'mu'):g}, on the cone {100 * f(worst, 'slip_fraction'):.1f} % of "
            "the time.",
            "",
        ]
    return out


def _ice_section(rows: list[dict]) -> list[str]:
    """The ice manoeuvres: slip on the ice against the analytic prediction, cell by cell."""
    ice = sorted(
        (r for r in rows if r["manoeuvre"] in ("ice_brake", "ice_turn") and int(r["seed"]) == 0),
        key=lambda r: (r["manoeuvre"], r["contact_model"], f(r, "patch_diameter_mm"), f(r, "mu"), f(r, "ice_mu")),
    )
    if not ice:
        return []
    out = [
        "## Onto ice: slip on the ice vs the analytic prediction",
        "",
        "| manoeuvre | contact | floor μ | ice μ | needed share on the ice (29-31) | predicted | first slip on the ice (s) "
        "| time slipping on the ice | slip on the ice (cm/s) | agrees |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    agree = 0
    for r in ice:
        pred = r["pred_ice_slip"] == "True"
        slid = f(r, "ice_slip_fraction") > 0
        first, pt = f(r, "ice_first_slip_time"), f(r, "pred_ice_slip_time")
        # the onset agrees when it comes within 10 rig steps (2.5 ms) of the predicted time
        ok = pred == slid and (not pred or abs(first - pt) <= 10 * 2.5e-4)
        agree += ok
        out.append(
            f"| {r['manoeuvre']} | {_label(r)} | {f(r, 'mu'):g} | {f(r, 'ice_mu'):g} | {f(r, 'pred_ice_mu_a'):.4f} "
            f"| {f'slides from {pt:.3f} s' if pred else 'holds'} | {'never' if math.isnan(first) else f'{first:.4f}'} "
            f"| {100 * f(r, 'ice_slip_fraction'):.1f} % | {100 * f(r, 'ice_slip_mean'):.3f} | {'yes' if ok else 'NO'} |"
        )
    out += [
        "",
        f"{agree} of {len(ice)} ice cells agree with the prediction (slide or hold, and the first slip on the ice "
        "within 2.5 ms of the predicted time). The rig rolls from the floor onto an ice disc whose edge it reaches "
        "at the predicted entry time; ice_brake holds its speed on the ice, then brakes (its demand is largest at "
        "the brake's start), ice_turn turns onto it at steady speed. Predicted: the lateral share (29-31) on the "
        "model's path exceeds the ice's μ, reduced on a patch by the torsion (27) it must carry (elliptic cone).",
        "",
    ]
    return out


def _circle_findings(circ: list[dict]) -> list[str]:
    held = [r for r in circ if not _slid(r)]
    slid = [r for r in circ if _slid(r)]
    lines = []
    kin = [abs(f(r, "radius_err_kinematic")) for r in held if r["contact_model"] == "patch"]
    dyn = [abs(f(r, "radius_err_dynamic")) for r in held if r["contact_model"] == "point"]
    text = f"{len(held)} of {len(circ)} circle cells never reached the friction cone."
    if kin:
        text += f" Their steady radius matches the kinematic R/tan θ (patch) within {_pct(max(kin))}"
    if dyn:
        text += (
            " and" if kin else " Their steady radius matches"
        ) + f" the dynamic (17) (point) within {_pct(max(dyn))}"
    lines.append(text + ("." if kin or dyn else ""))
    if slid:
        ends = {"kinematic": [], "dynamic": [], "between": [], "neither": []}
        for r in slid:
            ek, ed = f(r, "radius_err_kinematic"), f(r, "radius_err_dynamic")
            if not (math.isfinite(ek) and math.isfinite(ed)):
                ends["neither"].append(r)
            elif abs(ek) <= ON_MODEL:
                ends["kinematic"].append(r)
            elif abs(ed) <= ON_MODEL:
                ends["dynamic"].append(r)
            elif ek * ed < 0:
                ends["between"].append(r)
            else:
                ends["neither"].append(r)
        parts = []
        for where, rs in ends.items():
            if not rs:
                continue
            cells = ", ".join(f"{_label(r)} at μ = {f(r, 'mu'):g}" for r in rs)
            if where == "kinematic":
                worst = max(abs(f(r, "radius_err_kinematic")) for r in rs)
                parts.append(
                    f"{len(rs)} {'ends' if len(rs) == 1 else 'end'} on the kinematic radius (within {_pct(worst)}): {cells}"
                )
            elif where == "dynamic":
                worst = max(abs(f(r, "radius_err_dynamic")) for r in rs)
                parts.append(
                    f"{len(rs)} {'ends' if len(rs) == 1 else 'end'} on the dynamic radius (within {_pct(worst)}): {cells}"
                )
            elif where == "between":
                parts.append(f"{len(rs)} {'ends' if len(rs) == 1 else 'end'} between the two models: {cells}")
            else:
                parts.append(
                    f"{len(rs)} {'ends' if len(rs) == 1 else 'end'} off both models (flagged in `left_path` when by more than 5 %): {cells}"
                )
        lines.append(
            f"{len(slid)} reached the friction cone during the run (on a patch: too small to carry the "
            "torque (27) the precession needs while accelerating). Of those, " + "; ".join(parts) + "."
        )
    return lines
