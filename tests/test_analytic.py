"""The paper's equations: reference numbers, identities and limits."""

import math

import numpy as np
import pytest

from gimball_env import analytic as an
from gimball_env.params import RobotParams

P = RobotParams()
R, I0, I, M = P.radius, P.shell_axial_inertia, P.shell_transverse_inertia, P.total_mass
IPZ = 0.015  # the paper's rounded worst-case pendulum inertia about the vertical


def test_paper_reference_numbers_within_2_percent():
    """The paper's figures (docs/physics.md table) from the GimBall parameters.  2 %:
    its inputs were rounded (the patch diameters are ~1.5 % above what (35) gives)."""
    theta, mu = 0.2, 0.2
    assert 100 * (an.radius_ratio(theta, I, I0) - 1) == pytest.approx(17, rel=0.02)
    assert 100 * (an.radius_ratio(theta, I, I0, IPZ) - 1) == pytest.approx(41, rel=0.02)
    tz0, tz1 = an.needed_friction_torque(1.0, theta, I, I0), an.needed_friction_torque(1.0, theta, I, I0, IPZ)
    assert 1e3 * tz0 == pytest.approx(2.17, rel=0.02)
    assert 1e3 * tz1 == pytest.approx(5.15, rel=0.02)
    mua = an.lateral_friction_share(1.0, 1.0, theta, R)
    assert 1e3 * an.necessary_patch_diameter(tz0, mu, mua, M) == pytest.approx(0.75, rel=0.02)
    assert 1e3 * an.necessary_patch_diameter(tz1, mu, mua, M) == pytest.approx(1.76, rel=0.02)
    # docs/physics.md: the exact values of (35) with these inputs (rounding of the table only)
    assert 1e3 * an.necessary_patch_diameter(tz0, mu, mua, M) == pytest.approx(0.737, abs=5e-4)
    assert 1e3 * an.necessary_patch_diameter(tz1, mu, mua, M) == pytest.approx(1.746, abs=5e-4)
    assert an.kinematic_path_radius(theta, R) == pytest.approx(1.1, rel=0.02)
    assert P.pendulum_vertical_inertia == pytest.approx(IPZ, rel=0.02)


def test_uniform_shell_without_pendulum_is_kinematic():
    """I = I0, Ipz = 0: the dynamic model gives exactly the kinematic path."""
    for theta in (0.05, 0.2, 0.7):
        assert an.dynamic_precession_rate(1.3, theta, I0, I0) == pytest.approx(
            an.kinematic_precession_rate(1.3, theta), rel=1e-14
        )
        assert an.dynamic_path_radius(theta, R, I0, I0) == pytest.approx(an.kinematic_path_radius(theta, R), rel=1e-14)
        assert an.radius_ratio(theta, I0, I0) == pytest.approx(1.0, rel=1e-14)
        assert an.needed_friction_torque(1.0, theta, I0, I0) == pytest.approx(0.0, abs=1e-18)


def test_dynamic_equations_are_consistent():
    theta, omega = 0.3, 2.0
    Om = an.dynamic_precession_rate(omega, theta, I, I0, IPZ)
    # (15) conserves H_Z = 0 from rest
    assert an.vertical_angular_momentum(omega, Om, theta, I, I0, IPZ) == pytest.approx(0.0, abs=1e-15)
    # (10) with (15) gives (17)
    assert an.rolling_constraint_radius(omega, Om, theta, R) == pytest.approx(
        an.dynamic_path_radius(theta, R, I, I0, IPZ), rel=1e-13
    )
    # (13) reduces to (14) at constant lean, Tz = 0
    assert an.dynamic_precession_acceleration(omega, 0.7, Om, theta, 0.0, I, I0, IPZ) == pytest.approx(
        an.dynamic_precession_acceleration_constant_lean(0.7, theta, I, I0, IPZ), rel=1e-14
    )
    # (13): the external torque adds Tz / J
    d = an.dynamic_precession_acceleration(
        omega, 0.7, Om, theta, 0.1, I, I0, IPZ, Tz=1e-3
    ) - an.dynamic_precession_acceleration(omega, 0.7, Om, theta, 0.1, I, I0, IPZ)
    assert d == pytest.approx(1e-3 / an.vertical_inertia(theta, I, I0, IPZ), rel=1e-10)
    # (13) with lean rate: d(H_Z)/dt = Tz (finite-difference check of the whole equation)
    th_dot, om_dot, tz = 0.4, 0.7, 2e-3
    Om_dot = an.dynamic_precession_acceleration(omega, om_dot, Om, theta, th_dot, I, I0, IPZ, tz)
    eps = 1e-6
    h1 = an.vertical_angular_momentum(omega + om_dot * eps, Om + Om_dot * eps, theta + th_dot * eps, I, I0, IPZ)
    h0 = an.vertical_angular_momentum(omega - om_dot * eps, Om - Om_dot * eps, theta - th_dot * eps, I, I0, IPZ)
    # H_Z = I0 w sin - Omega J, so dH/dt = -Tz in this sign convention (Tz counted with Omega)
    assert (h1 - h0) / (2 * eps) == pytest.approx(-tz, rel=1e-6)


def test_patch_limits():
    """d -> infinity: the lateral share may use all of mu (d is finite iff mu_a < mu);
    the elliptic boundary is never larger than the paper's linear one."""
    tz = an.needed_friction_torque(1.0, 0.2, I, I0)
    mus = np.linspace(0.05, 1.0, 20)
    for mu in mus:
        mua_lim = an.lateral_friction_share(an.lateral_share_limit_speed(mu, 1.0, 0.2, R), 1.0, 0.2, R)
        assert mua_lim == pytest.approx(mu, rel=1e-12)
        for mua in (0.0, 0.5 * mu, 0.99 * mu):
            lin = an.necessary_patch_diameter(tz, mu, mua, M)
            ell = an.necessary_patch_diameter(tz, mu, mua, M, boundary="elliptic")
            assert 0 < ell <= lin < math.inf
        assert an.necessary_patch_diameter(tz, mu, mu, M) == math.inf
        assert an.necessary_patch_diameter(tz, mu, 1.01 * mu, M, boundary="elliptic") == math.inf
    # capacity (33) of the necessary diameter at mu_a = 0 is exactly the needed torque
    d = an.necessary_patch_diameter(tz, 0.2, 0.0, M)
    assert an.patch_torque_capacity(0.2, M, d) == pytest.approx(tz, rel=1e-14)
    with pytest.raises(ValueError, match="boundary"):
        an.necessary_patch_diameter(tz, 0.2, 0.0, M, boundary="square")


def test_closed_form_trajectory_matches_quadrature():
    """(19-25): the closed form against composite Gauss-Legendre quadrature of (25)
    over the paper's 100 s run; agreement to 1e-9 m (the quadrature's accuracy)."""
    prof = an.AccelerationProfile(1.0, 1.0)
    for k in (math.sin(0.2), float(an.precession_gain("dynamic", 0.2, I, I0, IPZ))):
        for t_end in (0.5, 1.0, 37.3, 100.0):
            _, x, y = an.trajectory(np.array([t_end]), k, 0.2, R, prof)
            xq, yq = an.trajectory_quadrature(t_end, k, 0.2, R, prof)
            assert xq == pytest.approx(x[0], abs=1e-9) and yq == pytest.approx(y[0], abs=1e-9)
    # the ball rolls the paper's 22 m
    assert an.ball_speed(1.0, 0.2, R) * 99.5 == pytest.approx(22.0, rel=0.01)


def _hand_paper_numbers():
    """The paper's reference quantities by hand from the robot's numbers (theta = 0.2,
    mu = 0.2, omega = 1 rad/s, omega_dot = 1 rad/s^2), without the module's functions."""
    th, mu, g = 0.2, 0.2, 9.81
    s, c = math.sin(th), math.cos(th)
    ipz = 0.0074 + 1.795 * 0.065**2
    j0 = I * c * c + I0 * s * s
    tz0, tz1 = s * (j0 - I0), s * (j0 + ipz - I0)
    mua = math.hypot(R * c, s * R * c) / g
    lin = lambda tz: 1e3 * 3 * tz / (M * g * (mu - mua))  # noqa: E731
    ell = lambda tz: 1e3 * 3 * tz / (M * g * math.sqrt(mu * mu - mua * mua))  # noqa: E731
    return {
        "kinematic path radius R/tan(theta)": R / math.tan(th),
        "dynamic vs kinematic radius, shell": 100 * (j0 / I0 - 1),
        "dynamic vs kinematic radius, with Ipz": 100 * ((j0 + ipz) / I0 - 1),
        "needed friction torque, shell": 1e3 * tz0,
        "needed friction torque, with Ipz": 1e3 * tz1,
        "lateral friction share mu_a": mua,
        "necessary patch diameter (35), shell": lin(tz0),
        "necessary patch diameter, elliptic cone, shell": ell(tz0),
        "necessary patch diameter (35), with Ipz": lin(tz1),
        "necessary patch diameter, elliptic cone, with Ipz": ell(tz1),
        "pendulum Ipz = I_p + m_p l^2": ipz,
    }


def test_analytic_cli_prints_the_papers_numbers(capsys):
    """`python -m gimball_env.analytic`: every row against the hand computation (to the
    4 significant digits it prints) and against the paper's value where the paper
    gives one (2 %: the paper's inputs were rounded, docs/physics.md); the stored
    docs/paper_numbers.md is exactly this output."""
    from pathlib import Path

    an.main([])
    out = capsys.readouterr().out
    rows = {}
    for line in out.splitlines():
        cells = [x.strip() for x in line.strip("|").split("|")]
        if len(cells) == 4 and cells[1] not in ("computed", "---"):
            rows[cells[0]] = (float(cells[1]), cells[2])
    hand = _hand_paper_numbers()
    assert set(rows) == set(hand)
    for name, (value, paper) in rows.items():
        assert value == pytest.approx(hand[name], rel=5e-4), name  # 4 significant digits
        if paper != "–":
            assert value == pytest.approx(float(paper), rel=0.02), name
    docs = Path(__file__).resolve().parents[1] / "docs" / "paper_numbers.md"
    assert docs.read_text().strip() == out.strip()


def test_analytic_cli_refuses_arguments(refused):
    refused(an.main, ["--verbose"], "python -m gimball_env.analytic")


def test_acceleration_profile_by_hand():
    """(19-21) with a = 0.7 rad/s^2 for Ta = 1.5 s (not the paper's 1 and 1, where a * x and
    x / a, Ta^2 and Ta^3 coincide): omega = a min(t, Ta); omega_dot = a up to and at Ta,
    0 after; the rolled angle 0.5 a t^2, then 0.5 a Ta^2 + a Ta (t - Ta)."""
    p = an.AccelerationProfile(0.7, 1.5)
    t = np.array([0.0, 0.4, 1.5, 2.0, 7.3])
    np.testing.assert_allclose(p.omega(t), [0.0, 0.28, 1.05, 1.05, 1.05], rtol=1e-15)
    np.testing.assert_array_equal(p.omega_dot(t), [0.7, 0.7, 0.7, 0.0, 0.0])
    np.testing.assert_allclose(p.angle(t), [0.0, 0.056, 0.7875, 0.7875 + 0.525, 0.7875 + 1.05 * 5.8], rtol=1e-14)
    assert p.angle(3) == pytest.approx(0.7875 + 1.05 * 1.5, rel=1e-15)  # an int time works too


def test_dynamic_models_default_to_no_pendulum_and_no_torque():
    """The Ipz and Tz defaults are 0: each function without them equals the hand formula of
    the bare shell, J = I cos^2 + I0 sin^2."""
    th, w, W, wd, thd = 0.35, 1.7, 0.3, 0.6, 0.2
    s, c = math.sin(th), math.cos(th)
    J = I * c * c + I0 * s * s
    assert an.vertical_inertia(th, I, I0) == pytest.approx(J, rel=1e-15)
    assert an.vertical_angular_momentum(w, W, th, I, I0) == pytest.approx(I0 * w * s - W * J, rel=1e-14)
    num = I0 * (wd * s + w * thd * c) + 2 * (I - I0) * W * thd * s * c
    assert an.dynamic_precession_acceleration(w, wd, W, th, thd, I, I0) == pytest.approx(num / J, rel=1e-14)
    assert an.dynamic_precession_acceleration_constant_lean(wd, th, I, I0) == pytest.approx(I0 * wd * s / J, rel=1e-14)
    assert an.dynamic_precession_rate(w, th, I, I0) == pytest.approx(I0 * w * s / J, rel=1e-14)
    assert an.dynamic_path_radius(th, R, I, I0) == pytest.approx(R * c * J / (I0 * s), rel=1e-14)
    assert an.radius_ratio(th, I, I0) == pytest.approx(J / I0, rel=1e-14)
    assert an.needed_friction_torque(wd, th, I, I0) == pytest.approx(wd * s * (J - I0), rel=1e-14)
    # (10) r = R cos(theta) omega / Omega, (1) v = R omega cos(theta), (5) Omega = omega sin(theta)
    assert an.rolling_constraint_radius(w, W, th, R) == pytest.approx(R * c * w / W, rel=1e-14)
    assert an.ball_speed(w, th, R) == pytest.approx(R * w * c, rel=1e-15)
    assert an.kinematic_precession_rate(w, th) == pytest.approx(w * s, rel=1e-15)


def test_precession_gain_names_its_models():
    th = 0.3
    assert an.precession_gain("kinematic", th) == pytest.approx(math.sin(th), rel=1e-15)
    J = I * math.cos(th) ** 2 + I0 * math.sin(th) ** 2 + IPZ
    assert an.precession_gain("dynamic", th, I, I0, IPZ) == pytest.approx(I0 * math.sin(th) / J, rel=1e-14)
    with pytest.raises(ValueError, match="model must be 'kinematic' or 'dynamic', got 'Kinematic'"):
        an.precession_gain("Kinematic", th)


def test_lateral_share_and_its_limit_speed_by_hand():
    """(29-31) mu_a = hypot(R omega_dot c, k omega^2 R c) / g, at omega_dot = 0.4 (not 1),
    with the kinematic k = sin(theta) by default and a given k otherwise; the limit speed
    solves mu_a = mu for omega, nan where R omega_dot c alone exceeds mu g."""
    th, w, wd, g = 0.3, 1.3, 0.4, 9.81
    s, c = math.sin(th), math.cos(th)
    assert an.lateral_friction_share(w, wd, th, R) == pytest.approx(
        math.hypot(R * wd * c, s * w * w * R * c) / g, rel=1e-14
    )
    k = 0.21
    assert an.lateral_friction_share(w, wd, th, R, k=k) == pytest.approx(
        math.hypot(R * wd * c, k * w * w * R * c) / g, rel=1e-14
    )
    for kk in (None, k):
        lim = an.lateral_share_limit_speed(0.1, wd, th, R, k=kk)
        kv = s if kk is None else kk
        assert math.hypot(R * wd * c, kv * lim**2 * R * c) / g == pytest.approx(0.1, rel=1e-12)
    # R omega_dot cos(theta) = 0.226 * 5 * 0.955 = 1.08 m/s^2 > 0.1 g: no speed is slip-free
    assert math.isnan(an.lateral_share_limit_speed(0.1, 5.0, th, R))
    np.testing.assert_array_equal(
        np.isnan(an.lateral_share_limit_speed(np.array([0.1, 0.5]), 5.0, th, R)), [True, False]
    )


def test_patch_diameter_returns_floats_for_scalars_and_arrays_for_arrays():
    tz = an.needed_friction_torque(1.0, 0.2, I, I0)
    d = an.necessary_patch_diameter(tz, 0.2, 0.05, M)
    assert type(d) is float and d == pytest.approx(3 * tz / (M * 9.81 * 0.15), rel=1e-14)
    e = an.necessary_patch_diameter(tz, 0.2, 0.05, M, boundary="elliptic")
    assert e == pytest.approx(3 * tz / (M * 9.81 * math.sqrt(0.04 - 0.0025)), rel=1e-14)
    arr = an.necessary_patch_diameter(tz, np.array([0.2, 0.4]), 0.05, M)
    assert isinstance(arr, np.ndarray) and arr.shape == (2,)
    assert an.patch_torque_capacity(0.3, M, 0.004) == pytest.approx(0.3 * M * 9.81 * 0.004 / 3, rel=1e-15)


def test_onset_diameters_by_hand():
    """(27) torque and (29-31) share at omega = 1.2, omega_dot = 0.5, lean 0.25, with the
    pendulum's Ipz: the elliptic and the linear (35) boundaries written out."""
    mu, w, wd, th, g = 0.3, 1.2, 0.5, 0.25, 9.81
    s, c = math.sin(th), math.cos(th)
    tz = wd * s * (I * c * c + I0 * s * s + IPZ - I0)
    mua = math.hypot(R * wd * c, s * w * w * R * c) / g
    ell, lin = an.onset_diameters(mu, w, wd, th, P, IPZ)
    assert ell == pytest.approx(3 * tz / (M * g * math.sqrt(mu * mu - mua * mua)), rel=1e-13)
    assert lin == pytest.approx(3 * tz / (M * g * (mu - mua)), rel=1e-13)


def test_limit_speed_is_zero_when_the_forward_share_alone_uses_all_friction():
    """R omega_dot cos(theta) = mu g exactly (theta = 0, g = 1, mu = 0.5, R = 1, omega_dot = 0.5):
    no lateral budget is left, so slip starts at once (omega = 0); beyond it, nan."""
    assert an.lateral_share_limit_speed(0.5, 0.5, 0.0, 1.0, g=1.0, k=1.0) == 0.0
    assert math.isnan(an.lateral_share_limit_speed(0.5, 0.5000001, 0.0, 1.0, g=1.0, k=1.0))


def test_analytic_cli_help_says_what_it_prints(capsys):
    with pytest.raises(SystemExit) as e:
        an.main(["--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: python -m gimball_env.analytic")
    assert (
        "Print the paper's reference numbers (sections 2-5) recomputed from RobotParams() with the analytic "
        "models of this module: precession gains, friction torques, necessary patch diameters." in " ".join(out.split())
    )
