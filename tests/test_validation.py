"""MuJoCo on the ideal lean rig against the analytic models (reduced experiments 1-4)."""


import numpy as np
import pytest

from gimball_env import analytic as an
from gimball_env import validation as val
from gimball_env.params import ContactParams
from gimball_env.rig import RigConfig, run_rig


def test_figure5_full_run_within_006_mm():
    """The paper's 100 s run (22 m) for I/I0 = 1.18 and with the pendulum's Ipz.
    0.06 mm is the issue's target; measured 0.0557 mm at h = 0.25 ms, a
    sideways creep ~ v h of the soft contact (docs/physics.md)."""
    rows = val.figure5(ratios=(1.18,), with_ipz=True, duration=100.0)
    for r in rows:
        assert r["distance_m"] == pytest.approx(22.0, rel=0.01)
        assert r["max_error_mm"] <= 0.06


def test_figure5_error_scales_with_timestep():
    """Halving h halves the error (first order creep): ratio 2 within 5 %, 20 s runs."""
    rows = val.figure5_timestep_scaling(steps=(1e-3, 5e-4), duration=20.0)
    assert rows[0]["max_error_mm"] / rows[1]["max_error_mm"] == pytest.approx(2.0, rel=0.05)


@pytest.mark.parametrize("theta", [0.1, 0.4])
def test_radius_ratio_matches_eq18(theta):
    """Steady r_dyn / r_kin = J / I0 to 1e-4 (the issue's target; measured ~1e-8)."""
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
    assert tiny["f @1s"] < 0.3
    run = run_rig(RigConfig(), 1.5, contact=ContactParams("point", 0.2), record_every=0.01)
    i = int(np.argmin(np.abs(run.t - 1.0)))
    f = (run.yaw_rate[i] / run.spin_rate[i] - ks["k_dynamic"]) / (ks["k_kinematic"] - ks["k_dynamic"])
    assert abs(f) <= 1e-4


@pytest.mark.parametrize("mu", [0.2, 0.8])
def test_slip_onset_on_the_elliptic_boundary(mu):
    """Onset diameter by bisection within 1 % of the elliptic boundary (measured
    0.07-0.14 %); the paper's linear (35) is conservative: larger by ~11 % at
    mu = 0.2 (a 10.5-13.5 % band for its mu-dependence)."""
    row = val.slip_onset_table(mus=(mu,), rtol=2e-3)[0]
    assert abs(row["vs_elliptic"]) <= 0.01
    if mu == 0.2:
        assert 0.105 <= row["linear_vs_measured"] <= 0.135
    assert row["linear35_mm"] > row["measured_mm"]


def test_onset_is_a_kinematic_slip():
    """Just below the onset the spin slips (vertical angular velocity up by >3x
    against just above it): the force criterion marks a real change of motion."""
    from gimball_env.rig import max_friction_usage

    ell, _ = an.onset_diameters(0.2, 1.0, 1.0, 0.2)
    above = max_friction_usage(RigConfig(), ContactParams("patch", 0.2, 1.02 * ell))
    below = max_friction_usage(RigConfig(), ContactParams("patch", 0.2, 0.9 * ell))
    assert above[0] < 1.0 - 1e-3 and below[0] >= 1.0 - 1e-3
    assert below[1] > 3 * above[1]


def test_free_robot_turns_on_the_predicted_circles():
    """The full GimBall model (not the rig) at constant drive and tilt: point contact
    within 3 % of (17) with the model's own inertias (the issue's target; measured
    -0.6 %, the rest is the pendulum not being a scalar Ipz), patch within 1 % of (6)
    (measured 0.01 %), and the point contact clearly not kinematic."""
    point = val.free_robot(ContactParams("point", 0.5), seconds=14.0, window=4.0)
    patch = val.free_robot(ContactParams("patch", 0.5, 0.02), seconds=14.0, window=4.0)
    assert point["measured_radius"] == pytest.approx(point["eq17_radius"], rel=0.03)
    assert point["measured_radius"] > 1.2 * point["eq6_radius"]
    assert patch["measured_radius"] == pytest.approx(patch["eq6_radius"], rel=0.01)
    assert 0.005 < point["pendulum_Ipz"] < val.IPZ  # the pendulum adds less than the paper's worst case
