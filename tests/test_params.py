"""The robot's numbers, the contact model and the numerical settings (gimball_env.params).

Expected values are the paper's numbers (docs/physics.md, "GimBall's numbers")
and arithmetic done here by hand, never the properties under test."""

import math

import pytest

from gimball_env.params import MIN_TORSION_COEFFICIENT, ContactParams, RobotParams, SimParams


def test_defaults_are_the_papers_robot():
    p = RobotParams()
    assert (p.radius, p.total_mass, p.shell_axial_inertia, p.shell_inertia_ratio) == (0.226, 5.1, 0.0633, 1.18)
    assert (p.pendulum_mass, p.pendulum_length, p.pendulum_inertia) == (1.795, 0.065, 0.0074)


def test_derived_numbers_by_hand():
    p = RobotParams()
    # exact decimal arithmetic of the defaults; 1e-12 is float rounding
    assert p.shell_mass == pytest.approx(5.1 - 1.795 - 0.01, rel=1e-12)  # 3.295 kg
    assert p.shell_transverse_inertia == pytest.approx(1.18 * 0.0633, rel=1e-12)  # I = 0.074694
    assert p.pendulum_gravity_torque == pytest.approx(1.795 * 9.81 * 0.065, rel=1e-12)  # 1.1445 N m
    assert p.pendulum_vertical_inertia == pytest.approx(0.0074 + 1.795 * 0.065**2, rel=1e-12)  # 0.0150 (paper)
    assert p.top_speed == pytest.approx(0.226 * 8.0, rel=1e-12)  # 1.808 m/s
    q = p.replace(radius=0.3, drive_no_load_speed=5.0, shell_inertia_ratio=2.0)
    assert q.top_speed == pytest.approx(1.5, rel=1e-12) and q.shell_transverse_inertia == pytest.approx(
        0.1266, rel=1e-12
    )
    assert q.pendulum_mass == p.pendulum_mass  # replace changes only what it names


@pytest.mark.parametrize(
    "change, name",
    [
        ({"radius": 0.0}, "radius"),
        ({"radius": 11.0}, "radius"),
        ({"total_mass": -1.0}, "total_mass"),
        ({"shell_inertia_ratio": 0.49}, "shell_inertia_ratio"),
        ({"pendulum_mass": 5.1}, "pendulum_mass"),
        ({"pendulum_length": 0.226}, "pendulum_length"),
        ({"tilt_range": math.pi / 2}, "tilt_range"),
        ({"tilt_kp": float("nan")}, "tilt_kp"),
    ],
)
def test_impossible_robots_are_refused_by_name(change, name):
    with pytest.raises(ValueError, match=name):
        RobotParams(**change)


def test_limits_are_inclusive_where_a_real_body_can_sit_on_them():
    RobotParams(shell_inertia_ratio=0.5)  # a thin disc about its axis: I0 = 2 I
    RobotParams(pendulum_length=0.2259)  # just inside the shell
    RobotParams(tilt_range=math.pi / 2 - 1e-9)


def test_contact_model_numbers():
    point = ContactParams("point", friction=0.3)
    assert (point.condim, point.torsion_coefficient, point.impratio) == (3, 0.0, 1.0)
    patch = ContactParams("patch", friction=0.3, patch_diameter=0.012)
    # a uniform-pressure disc spinning in place: torque mu N d/3 (docs/physics.md eq. 33)
    assert patch.condim == 4 and patch.torsion_coefficient == pytest.approx(0.3 * 0.012 / 3, rel=1e-15)
    assert patch.impratio == 1e4
    assert patch.replace(model="point").torsion_coefficient == 0.0


def test_patch_below_mujocos_torsion_floor_is_refused_with_the_smallest_diameter():
    # d_min = 3 * 1e-5 / mu: at mu = 0.2, 0.15 mm
    d_min = 3 * MIN_TORSION_COEFFICIENT / 0.2
    ContactParams("patch", friction=0.2, patch_diameter=d_min * 1.001)
    with pytest.raises(ValueError, match=r"patch_diameter must be >= 0\.00015 m"):
        ContactParams("patch", friction=0.2, patch_diameter=d_min * 0.999)
    ContactParams("point", friction=0.2, patch_diameter=d_min * 0.5)  # a point contact ignores d


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"friction": 0.0}, "friction"),
        ({"friction": 10.5}, "friction"),
        ({"model": "soft"}, "contact_model"),
        ({"patch_diameter": 1.5}, "patch_diameter"),
        ({"patch_impratio": -1.0}, "patch_impratio"),
    ],
)
def test_bad_contact_is_refused_by_name(kwargs, name):
    with pytest.raises(ValueError, match=name):
        ContactParams(**kwargs)


def test_sim_settings():
    s = SimParams()
    assert (s.timestep, s.integrator, s.solref_factor) == (0.002, "RK4", 2.0)
    assert s.solref_timeconst == pytest.approx(0.004, rel=1e-15)
    assert SimParams(timestep=1e-5).timestep == 1e-5 and SimParams(timestep=0.01).timestep == 0.01  # bounds inclusive
    for kwargs, name in (
        ({"timestep": 9e-6}, "timestep"),
        ({"timestep": 0.011}, "timestep"),
        ({"solref_factor": 1.9}, "solref_factor"),
        ({"integrator": "RK45"}, "integrator"),
    ):
        with pytest.raises(ValueError, match=name):
            SimParams(**kwargs)
