"""Physics sanity of the MuJoCo model (open loop, no env)."""

import math

import mujoco
import numpy as np
import pytest

from gimball_env.model import build_model, mjcf
from gimball_env.params import V3_SIM, ContactParams, RobotParams, SimParams
from gimball_env.validation import lean_limit_speed, open_loop

R = RobotParams().radius
# the open-loop checks run at each step a task uses: the default 2 ms (GimBall-v0..v2) and the
# v3 tasks' 4.17 ms (gimball_env.params.V3_SIM), with the same tolerances
TASK_STEPS = pytest.mark.parametrize("sim", [SimParams(), V3_SIM], ids=["2ms", "v3"])


def test_model_masses_and_inertia_come_from_params():
    p = RobotParams()
    m = build_model(p)
    shell = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "shell")
    # subtree of the shell is the whole robot: exactly the paper's 5.1 kg
    assert m.body_subtreemass[shell] == pytest.approx(p.total_mass, rel=1e-12)
    # I0 on the axle (local y), I = 1.18 I0 about the other axes
    np.testing.assert_allclose(m.body_inertia[shell], [1.18 * 0.0633, 0.0633, 1.18 * 0.0633], rtol=1e-12)
    # drive torque cap near the pendulum's m g l = 1.14 N m: a full command swings
    # the pendulum far forward without flipping it over the top (docs/physics.md)
    assert p.pendulum_gravity_torque == pytest.approx(1.795 * 9.81 * 0.065)
    assert 1.0 < p.drive_torque_limit / p.pendulum_gravity_torque < 1.2
    pend = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "pendulum")
    assert m.body_mass[pend] == pytest.approx(1.795)
    np.testing.assert_allclose(m.body_ipos[pend], [0, 0, -0.065])


def test_single_friction_pair_and_no_geom_contacts():
    """mu lives in one <pair>; geom contacts are off so a default cannot override it."""
    m = build_model(contact=ContactParams(friction=0.2))
    assert m.npair == 1
    assert np.all(m.geom_contype == 0) and np.all(m.geom_conaffinity == 0)
    assert m.pair_friction[0, 0] == pytest.approx(0.2)
    assert m.pair_dim[0] == 3
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    patch = build_model(contact=ContactParams("patch", friction=0.2, patch_diameter=0.012))
    assert patch.pair_dim[0] == 4
    assert patch.pair_friction[0, 2] == pytest.approx(0.2 * 0.012 / 3)
    assert patch.opt.impratio == pytest.approx(1e4)
    assert 'condim="6"' not in mjcf(contact=ContactParams("patch"))


@TASK_STEPS
def test_rests_still(sim):
    """Released at rest with the pendulum hanging, the ball stays put (no creep)."""
    r = open_loop(0.0, 0.0, 5.0, window=5.0, sim=sim)
    # Soft contact settles by solref-limited penetration (well under 0.1 mm);
    # 1e-5 m horizontal drift is two orders below anything the env reports.
    assert abs(r["qpos"][0]) < 1e-5 and abs(r["qpos"][1]) < 1e-5
    assert abs(r["qpos"][2] - R) < 1e-4
    # at rest MuJoCo's residual velocities are ~1e-12 (measured 6e-13); 1e-4 (m/s,
    # rad/s) is the creep floor of docs/physics.md, so a model that creeps fails
    assert np.max(np.abs(r["qvel"])) < 1e-4
    assert r["warnings"] == 0


@TASK_STEPS
def test_constant_drive_rolls_straight_forward_at_back_emf_speed(sim):
    """Positive drive rolls forward (+x); with no rolling resistance the motor's
    back-EMF sets the steady speed u * R * omega0."""
    r = open_loop(0.5, 0.0, 8.0, window=2.0, sim=sim)
    # 8 s towards 0.9 m/s with a ~1 s motor time constant: about 6.3 m (measured
    # 6.29); > 3 m is forward and at the right order (a wrong sign gives < 0)
    assert r["qpos"][0] > 3.0
    assert abs(r["qpos"][1]) < 1e-4  # straight: symmetric model, no tilt
    # steady state reached within 1 % (the motor time constant is ~1 s)
    assert r["speed"] == pytest.approx(0.5 * RobotParams().top_speed, rel=0.01)
    back = open_loop(-0.5, 0.0, 4.0, window=1.0, sim=sim)
    assert back["qpos"][0] < -1.0  # 4 s backwards: -2.68 m measured; any forward roll fails


@TASK_STEPS
def test_tilt_leans_the_axle_and_turns_left(sim):
    """Positive tilt leans the ball left (+ lean) and turns it counter-clockwise."""
    r = open_loop(0.5, 0.5, 16.0, sim=sim)
    # half tilt at 0.9 m/s: lean 0.153 rad and yaw rate 0.46 rad/s measured; the
    # thresholds, a third and a fifth of those, fix the signs with room for
    # changes of the drive or servo tuning
    assert r["lean"] > 0.05
    assert r["yaw_rate"] > 0.1
    right = open_loop(0.5, -0.5, 16.0, sim=sim)
    # mirror symmetry of the model: same turn to the right within 1 %
    assert right["lean"] == pytest.approx(-r["lean"], rel=0.01)
    assert right["yaw_rate"] == pytest.approx(-r["yaw_rate"], rel=0.01)


@pytest.fixture(scope="module")
def lean_limit():
    return lean_limit_speed()


def test_top_speed_on_a_02_rad_lean_circle_is_limited_by_the_pendulum(lean_limit):
    """At full tilt the steady lean falls with speed (the pendulum's m g l can
    hold less gyroscopic lean); it drops through 0.2 rad near the paper's
    1.05 m/s.  Tolerance 5 %: the paper's figure is read off its plot (to about
    0.03 m/s) and its pendulum geometry is only partly specified (docs/physics.md);
    linear interpolation between commands 0.1 apart adds well under 1 % (the
    steady lean is smooth in speed).  Measured 1.074 m/s, +2.2 %."""
    v, rows = lean_limit
    leans = [r["lean"] for r in rows]
    assert all(a > b for a, b in zip(leans, leans[1:]))  # the lean falls with speed
    assert v == pytest.approx(1.05, rel=0.05)


def test_documented_lean_limit_is_what_the_validation_command_gives(lean_limit):
    """docs/environment.md quotes the crossing speed; docs/validation/results.json
    (written by `python -m gimball_env.validation`) holds it; both must be this
    model's (rounded to the two decimals the docs print)."""
    import json
    import re
    from pathlib import Path

    docs = Path(__file__).resolve().parents[1] / "docs"
    stored = json.loads((docs / "validation" / "results.json").read_text())["lean_limit"]["speed"]
    quoted = re.search(r"falls through 0\.2 rad at about ([0-9.]+) m/s", (docs / "environment.md").read_text())
    assert quoted and float(quoted.group(1)) == round(stored, 2)
    assert lean_limit[0] == pytest.approx(stored, abs=5e-4)  # the stored run is this code's


@TASK_STEPS
@pytest.mark.parametrize("drive, tilt", [(0.5, 0.5), (0.6, 1.0)])
def test_point_contact_turns_wider_than_kinematic_patch_matches_it(drive, tilt, sim):
    """Point contact: dynamic model, steady radius > R / tan(lean) (eq. 17 vs 6).
    Patch: kinematic model, radius = R / tan(lean); the convergence study
    measured -0.07 % at h = 2 ms, so 1 % leaves room for the residual
    nutation in the 5 s averaging window."""
    point = open_loop(drive, tilt, 16.0, contact=ContactParams("point", friction=0.5), sim=sim)
    patch = open_loop(drive, tilt, 16.0, contact=ContactParams("patch", friction=0.5, patch_diameter=0.02), sim=sim)
    # (18): r_dyn / r_kin = J / I0 >= (I/I0) cos^2 + sin^2 = 1.17 for the shell alone at
    # these leans, and the pendulum only adds to J (measured 1.31-1.37); 1.15 is
    # that shell-only bound less 2 % for the averaging window's nutation
    assert point["radius"] > 1.15 * R / math.tan(point["lean"])
    assert patch["radius"] == pytest.approx(R / math.tan(patch["lean"]), rel=0.01)


@TASK_STEPS
def test_slip_grows_as_friction_falls(sim):
    """Full drive for 5 s, then full reverse: at mu = 0.5 the ball rolls (slip
    stays at the soft-contact floor, < 1 mm/s on average); at mu = 0.05 the
    needed force exceeds the cone and the shell slides for a large share of
    the run."""

    def drive(t):
        return 1.0 if t < 5.0 else -1.0

    hi = open_loop(drive, 0.0, 10.0, contact=ContactParams(friction=0.5), sim=sim)
    lo = open_loop(drive, 0.0, 10.0, contact=ContactParams(friction=0.05), sim=sim)
    assert hi["slips"].mean() < 1e-3
    assert lo["slips"].mean() > 50 * hi["slips"].mean()
    assert np.mean(lo["slips"] > 5e-3) > 0.2
