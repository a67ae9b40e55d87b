"""MuJoCo on the ideal lean rig against the analytic models (reduced experiments 1-4)."""

import numpy as np
import pytest

from gimball_env import analytic as an
from gimball_env import validation as val
from gimball_env.params import V3_SIM, ContactParams, RobotParams, SimParams
from gimball_env.rig import RigConfig, run_rig


@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_figure5_full_run_within_006_mm():
    """The paper's 100 s run (22 m) for I/I0 = 1.18 and with the pendulum's Ipz.
    Measured 0.0557 mm at h = 0.25 ms: a sideways creep ~ v h of the soft contact
    (docs/physics.md, docs/validation/results.md); 0.06 mm bounds it with 8 %
    margin, while the kinematic path or a 1 % error in J would be metres and
    centimetres off over the 22 m."""
    rows = val.figure5(ratios=(1.18,), with_ipz=True, duration=100.0)
    for r in rows:
        assert r["distance_m"] == pytest.approx(22.0, rel=0.01)
        assert r["max_error_mm"] <= 0.06


def test_figure5_error_scales_with_timestep():
    """Halving h halves the error (first order creep): ratio 2 within 5 %, 20 s runs.
    5 %: the creep is first order plus higher-order terms in h, measured ratio 2.008;
    a creep of any other origin (a model error) would not scale with h at all."""
    rows = val.figure5_timestep_scaling(steps=(1e-3, 5e-4), duration=20.0)
    assert rows[0]["max_error_mm"] / rows[1]["max_error_mm"] == pytest.approx(2.0, rel=0.05)


@pytest.mark.parametrize("theta", [0.1, 0.4])
def test_radius_ratio_matches_eq18(theta):
    """Steady r_dyn / r_kin = J / I0 to 1e-4 (measured ~1e-8: the rig's momentum balance
    holds to rounding; the 3 s run's residual nutation is the rest).  1e-4 fails an
    inertia wrong by 0.01 %, three orders below the 17 % the models differ by."""
    rows = val.radius_ratio_table(ratios=(1.0, 1.5), ipzs=(0.0, val.IPZ), thetas=(theta,), duration=3.0)
    for r in rows:
        assert abs(r["rel_diff"]) <= 1e-4


def test_large_patch_gives_the_kinematic_path_and_tiny_patch_the_dynamic():
    """Omega/omega = sin(theta) within 1e-4 with a 20 mm patch (measured 1e-6 at
    the end of the acceleration); near MuJoCo's torsion floor the precession at the
    end of the acceleration lies much closer to the dynamic value (f < 0.3), and
    a point contact (d = 0) is exactly dynamic (f = 0 within 1e-4)."""
    rows, ks = val.patch_to_kinematic(diameters=(0.02, 1.6e-4), duration=1.5)
    big, tiny = rows
    assert abs(big["Omega/omega @1s"] / ks["k_kinematic"] - 1) <= 1e-4
    # the smallest patch MuJoCo allows at mu = 0.2 still slips from the start, so its
    # precession stays nearer the dynamic value (measured f = 0.24); 0.3 still tells it
    # apart from the kinematic f = 1 that a torsion model ignoring the diameter gives
    assert tiny["f @1s"] < 0.3
    run = run_rig(RigConfig(), 1.5, contact=ContactParams("point", 0.2), record_every=0.01)
    i = int(np.argmin(np.abs(run.t - 1.0)))
    f = (run.yaw_rate[i] / run.spin_rate[i] - ks["k_dynamic"]) / (ks["k_kinematic"] - ks["k_dynamic"])
    assert abs(f) <= 1e-4


@pytest.mark.parametrize("mu", [0.2, 0.8])
def test_slip_onset_on_the_elliptic_boundary(mu):
    """Onset diameter by bisection within 1 % of the elliptic boundary (measured
    0.06-0.12 %); the paper's linear (35) is conservative: larger by ~11 % at
    mu = 0.2 (a 10.5-13.5 % band for its mu-dependence)."""
    row = val.slip_onset_table(mus=(mu,), rtol=2e-3)[0]
    assert abs(row["vs_elliptic"]) <= 0.01
    if mu == 0.2:
        assert 0.105 <= row["linear_vs_measured"] <= 0.135
    assert row["linear35_mm"] > row["measured_mm"]


def test_the_bisections_guess_saves_runs_but_never_moves_the_onset():
    """slip_onset_table brackets its bisection at the elliptic prediction: the onset it finds
    must not depend on that. With guesses 30 % low and 30 % high (the bracket misses on
    either side) and none, the three answers agree within the bisection's width (rtol: each
    is the onset to within it), and the prediction's own bracket costs fewer rig runs. (A
    short manoeuvre, 4 rad/s^2 to 0.5 rad/s, to keep the 40-odd rig runs cheap.)"""
    from gimball_env import rig

    cfg = RigConfig(theta=0.2, profile=an.AccelerationProfile(4.0, 0.5 / 4.0))
    ell, _ = an.onset_diameters(0.2, 0.5, 4.0, 0.2)
    runs = []
    real_usage = rig.max_friction_usage

    def counted(*a, **k):
        runs[-1] += 1
        return real_usage(*a, **k)

    got = {}
    rtol = 3e-3
    for name, guess in (("none", None), ("low", 0.7 * ell), ("high", 1.3 * ell), ("prediction", ell)):
        runs.append(0)
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(rig, "max_friction_usage", counted)
            got[name] = rig.slip_onset_diameter(0.2, cfg, rtol=rtol, guess=float(guess) if guess else None)
    for name in ("low", "high", "prediction"):
        # two answers each within rtol of the onset are within a factor 1 + rtol of each other
        assert got[name] / got["none"] == pytest.approx(1.0, abs=rtol * 1.01), name
    assert abs(got["prediction"] / ell - 1) <= 0.01  # (the boundary itself: the test above)
    assert runs[3] < runs[0] * 0.7, runs  # measured: 13 runs with no guess or a wrong one, 6 with the prediction


def test_onset_is_a_kinematic_slip():
    """Just below the onset the spin slips (vertical angular velocity up by >3x
    against just above it): the force criterion marks a real change of motion."""
    from gimball_env.rig import max_friction_usage

    ell, _ = an.onset_diameters(0.2, 1.0, 1.0, 0.2)
    above = max_friction_usage(RigConfig(), ContactParams("patch", 0.2, 1.02 * ell))
    below = max_friction_usage(RigConfig(), ContactParams("patch", 0.2, 0.9 * ell))
    assert above[0] < 1.0 - 1e-3 and below[0] >= 1.0 - 1e-3
    # measured 130x: below the onset the spin slips freely, above it creeps at the
    # soft-contact floor; 3x separates the two with margin for the bisection width
    assert below[1] > 3 * above[1]


@pytest.mark.parametrize("sim", [SimParams(), V3_SIM], ids=["2ms", "v3"])  # each step a task uses
def test_free_robot_turns_on_the_predicted_circles(sim):
    """The full GimBall model (not the rig) at constant drive and tilt: point contact
    within 3 % of (17) with the model's own inertias (measured -0.6 %, the rest is the
    momentum the offset pendulum accrued, test_the_offset_pendulums_accrued_momentum_...; 3 % is far
    below the 41 % that separates (17) from (6)), patch within 1 % of (6)
    (measured 0.01 %), and the point contact clearly not kinematic."""
    point = val.free_robot(ContactParams("point", 0.5), seconds=14.0, window=4.0, sim=sim)
    patch = val.free_robot(ContactParams("patch", 0.5, 0.02), seconds=14.0, window=4.0, sim=sim)
    assert point["measured_radius"] == pytest.approx(point["eq17_radius"], rel=0.03)
    assert point["measured_radius"] > 1.2 * point["eq6_radius"]
    assert patch["measured_radius"] == pytest.approx(patch["eq6_radius"], rel=0.01)
    assert 0.005 < point["pendulum_Ipz"] < val.IPZ  # the pendulum adds less than the paper's worst case


def _free_robot_momentum(seconds=14.0, window=4.0, drive=0.5, tilt=0.6):
    """The full GimBall model on a point contact (mu = 1) from rest: constant drive, the tilt
    eased in over 3-6 s (validation.open_loop's manoeuvre), stepped at 2 ms. Each step, from
    MuJoCo's own quantities: the vertical angular momentum about the ball centre O with velocities
    relative to O, H = H_G + M (G - O) x (v_G - v_O) from mj_subtreeAngmom's H_G about the centre
    of mass G, in the paper's sign (minus the world's z); the offset G - O; O's velocity; the
    yaw rate, the roll rate and axle of shell_frame; the yoke's and pendulum's Ipz at their pose."""
    import mujoco

    from gimball_env.contact import axle_kinematics, shell_frame
    from gimball_env.model import PENDULUM, SHELL, YOKE, build_model

    m = build_model(RobotParams(), ContactParams("point", 1.0), SimParams())
    d = mujoco.MjData(m)
    h, sh = m.opt.timestep, m.body(SHELL).id
    mass = float(m.body_subtreemass[sh])
    out = {k: [] for k in ("H", "offset", "v_O", "yaw", "omega", "theta", "ipz")}
    res = np.zeros(6)
    for i in range(int(round(seconds / h))):
        d.ctrl[0], d.ctrl[1] = drive, tilt * min(1.0, max(0.0, (i * h - 3.0) / 3.0))
        mujoco.mj_step(m, d)
        mujoco.mj_subtreeVel(m, d)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, sh, res, 0)
        G, v_G, H_G, O, v_O = d.subtree_com[sh], d.subtree_linvel[sh], d.subtree_angmom[sh], d.xipos[sh], res[3:]
        out["H"].append(-(H_G + mass * np.cross(G - O, v_G - v_O))[2])
        out["offset"].append(G - O)
        out["v_O"].append(v_O.copy())
        _, a, _, w = shell_frame(d.qpos, d.qvel)
        _, _, yaw, _ = axle_kinematics(a, w)
        out["yaw"].append(yaw)
        roll = float(np.dot(w, a)) - yaw * a[2]  # the rolling rate relative to the precessing frame
        out["omega"].append(abs(roll))
        out["theta"].append(np.arcsin(-np.sign(roll) * a[2]))  # the lean, in the sense of omega sin(theta) > 0
        bodies = [m.body(PENDULUM).id, m.body(YOKE).id]
        izz = [
            float((d.ximat[b].reshape(3, 3) @ np.diag(m.body_inertia[b]) @ d.ximat[b].reshape(3, 3).T)[2, 2])
            for b in bodies
        ]
        out["ipz"].append(an.pose_vertical_inertia(m.body_mass[bodies], izz, d.xipos[bodies] - O))
    out = {k: np.array(v) for k, v in out.items()}
    out["steady"] = np.arange(len(out["H"])) * h >= seconds - window
    return out, mass, h


def test_the_offset_pendulums_accrued_momentum_is_the_free_robots_residual():
    """Beyond the paper, (36)-(38) (docs/physics.md): on the free robot the vertical angular
    momentum about the ball centre is not conserved on a point contact. It changes at (36)'s
    M [(G - O) x a_O]_Z, the centre of mass G off the ball centre O while O accelerates, so the
    steady turn keeps what the manoeuvre accrued, and (38) with it predicts the precession.

    - (36): MuJoCo's own momentum (mj_subtreeAngmom, independent of the formula) equals the
      integral of accrued_momentum_rate over the run (O's acceleration by central differences of
      MuJoCo's velocity) within 1e-3 of the accrued value (measured 5e-5: the differences' error
      at 2 ms);
    - (38) with that accrued momentum gives the measured yaw rate over the last 4 s within 0.02 %
      (measured 0.003 %: what remains is the nutation the average smooths);
    - (15) with the pose's Ipz alone, the accrued momentum left out, is off by over 0.3 % (measured
      0.54 %: the residual that docs/validation.md put down to the pendulum not being a scalar
      Ipz is this momentum; the pose's Ipz itself is exact)."""
    run, mass, h = _free_robot_momentum()
    a_O = np.gradient(run["v_O"], h, axis=0)
    rate = an.accrued_momentum_rate(mass, run["offset"], a_O)
    accrued = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * h)])
    assert abs(run["H"][0]) < 1e-9 and abs(run["H"][-1]) > 1e-4  # from rest; then a momentum to explain
    assert run["H"][-1] == pytest.approx(accrued[-1], rel=1e-3)
    p = RobotParams()
    I0, I, s = p.shell_axial_inertia, p.shell_transverse_inertia, run["steady"]
    measured = run["yaw"][s].mean()
    exact = an.exact_precession_rate(run["omega"], run["theta"], I, I0, run["ipz"], accrued)[s].mean()
    pose_only = an.exact_precession_rate(run["omega"], run["theta"], I, I0, run["ipz"])[s].mean()
    assert pose_only == pytest.approx(
        an.dynamic_precession_rate(run["omega"], run["theta"], I, I0, run["ipz"])[s].mean()
    )
    assert exact == pytest.approx(measured, rel=2e-4)
    assert abs(pose_only / measured - 1) > 3e-3


def _elliptic_diameter_by_hand(mu, v, ipz, theta=0.2, accel=1.0):
    """(27) and (29-31) on the kinematic path, MuJoCo's elliptic cone: d = 3 Tz / (m g sqrt(mu^2 - mu_a^2))."""
    from gimball_env.params import RobotParams

    p, g = RobotParams(), 9.81
    s, c = np.sin(theta), np.cos(theta)
    omega = v / (p.radius * c)
    j = p.shell_transverse_inertia * c * c + p.shell_axial_inertia * s * s + ipz
    tz = accel * s * (j - p.shell_axial_inertia)
    mua = np.hypot(p.radius * accel * c, s * omega**2 * p.radius * c) / g
    with np.errstate(invalid="ignore"):
        return np.where(mua < mu, 3 * tz / (p.total_mass * g * np.sqrt(mu * mu - mua * mua)), np.inf)


def test_figure6_curves_are_the_closed_form():
    """figure6_data's analytic curves against the formula written out here; beyond the
    speed where the lateral share reaches mu no patch suffices (infinite diameter)."""
    speeds = np.linspace(0.05, 1.6, 40)
    got, curves, points = val.figure6_data(mus=(0.1, 0.4), speeds=speeds, simulate_speeds=())
    assert points == [] and np.array_equal(got, speeds)
    for (mu, ipz), c in curves.items():
        np.testing.assert_allclose(c["elliptic"], _elliptic_diameter_by_hand(mu, speeds, ipz), rtol=1e-12)
        finite = np.isfinite(c["elliptic"])
        assert finite[0] and (mu == 0.4 or not finite[-1])  # mu = 0.1 runs out of friction by 1.6 m/s
        assert np.all(c["linear"][finite] >= c["elliptic"][finite])  # (35) is the conservative bound


@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_quick_validation_run_writes_what_it_measured(tmp_path):
    """`python -m gimball_env.validation --quick`: every number it writes against its
    reference -- the closed forms and the paper, with the tolerances of the tests
    above (each explained there) -- and results.md carries the same numbers."""
    import json

    val.main(["--quick", "--out", str(tmp_path)])
    res = json.loads((tmp_path / "results.json").read_text())
    md = (tmp_path / "results.md").read_text()
    R = val.ROBOT.radius
    for r in res["figure5"]:
        # the 20 s quick run: 1 s accelerating (0.5 rad), then 1 rad/s: R cos(0.2) (20 - 0.5)
        assert r["distance_m"] == pytest.approx(R * np.cos(0.2) * 19.5, rel=1e-3)
        assert r["max_error_mm"] <= 0.06
    e = [r["max_error_mm"] for r in res["figure5_timestep"]]
    assert e[0] / e[1] == pytest.approx(2.0, rel=0.05)  # first order in h
    assert all(abs(r["rel_diff"]) <= 1e-4 for r in res["radius_ratio"])
    for r in res["slip_onset"]:
        assert abs(r["vs_elliptic"]) <= 0.01 and r["linear35_mm"] > r["measured_mm"]
    assert len(res["figure6_points"]) == 6  # 3 mu x 2 Ipz at 0.5 m/s, all under 20 mm
    for p in res["figure6_points"]:
        # the bisection's 0.3 % width plus the boundary's 0.1-0.3 % offset (test above)
        assert p["measured_mm"] == pytest.approx(p["elliptic_mm"], rel=0.01)
        assert 1e-3 * p["elliptic_mm"] == pytest.approx(
            float(_elliptic_diameter_by_hand(p["mu"], p["speed"], p["Ipz"])), rel=1e-12
        )
    point, patch = res["free_robot"]
    assert abs(point["vs_prediction"]) <= 0.03 and abs(patch["vs_prediction"]) <= 0.01
    assert res["lean_limit"]["speed"] == pytest.approx(1.05, rel=0.05)  # tests/test_model_physics.py
    # beyond the paper: the exact turn within the 0.1 % (tests/test_exact_turn.py) and
    # the tilt command it solves for within 0.02 of the one given; (17) with the pose off by more
    for r in res["exact_turn"]:
        assert abs(r["exact_pct"]) <= 0.1 and r["tilt_command_exact"] == pytest.approx(r["tilt"], abs=0.02)
        assert abs(r["eq17_pose_pct"]) > 3 * abs(r["exact_pct"])
    for r in res["transients"]:  # (38) follows the transients closer than (13) with the worst case
        assert r["eq38_rms"] < r["eq13_pose_rms"] < r["eq13_worst_rms"]
    # the worst case asks (27) for more torque everywhere (its Ipz is the largest a pose can have)
    assert all(r["over_asks_pct"] > 0 for r in res["slip_budget"]["rows"])
    for r in res["slip_budget"]["rig_onsets"]:  # the rig's onset with the exact Ipz, as section 4's
        assert abs(r["vs_elliptic"]) <= 0.01
    for header in ("## 1.", "## 2.", "## 3.", "## 4.", "## 5.", "## 6.", "## 7.", "## 8.", "## 9.", "## 10."):
        assert header in md
    assert f"**{res['lean_limit']['speed']:.2f} m/s**" in md
    for png in ("figure5.png", "figure6.png", "exact_turn.png", "transients.png"):
        assert (tmp_path / png).stat().st_size > 10_000


def test_validation_cli_refuses_an_unwritable_folder(tmp_path, refused):
    (tmp_path / "file").write_text("")
    err = refused(val.main, ["--quick", "--out", str(tmp_path / "file" / "sub")], "python -m gimball_env.validation")
    assert "--out" in err
