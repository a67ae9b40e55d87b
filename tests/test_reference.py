"""The feasible speed profile (gimball_env/reference.py): closed forms, the env's report of it,
MuJoCo from both sides, the v1 reward's optimum, and the oracle that passes every cell."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import gimball_env  # noqa: F401
from gimball_env import analytic as an
from gimball_env import reference as ref
from gimball_env.params import GRAVITY, RobotParams
from gimball_env.paths import circle

ROBOT = RobotParams()
A_PEND = ref.ACCEL_MARGIN * ref.pendulum_acceleration_limit(ROBOT)


def straight(length):
    s = np.arange(0.0, length + 0.005, 0.01)
    return s, np.zeros_like(s)


def test_from_rest_on_a_straight_it_accelerates_at_the_smaller_limit_up_to_the_target():
    """v(s) = sqrt(2 a s) until the target, a = min(the pendulum's share, the friction's):
    at mu = 1 the pendulum binds (0.40 m/s^2), at mu = 0.02 friction does (0.8 x 0.02 g)."""
    s, k = straight(10.0)
    for mu, a in ((1.0, A_PEND), (0.02, ref.FRICTION_MARGIN * 0.02 * GRAVITY)):
        for contact in ("point", "patch"):  # (no curvature: no torque (27) for the patch)
            p = ref.speed_profile(s, k, mu, contact, ROBOT, 1.0, 0.01)
            want = np.minimum(np.sqrt(2 * a * s), 1.0)
            # (the end: the backward pass from a free end changes nothing on a straight)
            np.testing.assert_allclose(p.speed, want, rtol=1e-12, atol=1e-12)
            # its time from rest: t = sqrt(2 s / a) while it accelerates (the trapezoid in 1/v is
            # exact for v^2 linear in s)
            acc = want < 1.0
            np.testing.assert_allclose(p.time[acc], np.sqrt(2 * s[acc] / a), rtol=1e-9)
            # and distance_at inverts it
            np.testing.assert_allclose(p.distance_at(p.time[::37]), s[::37], atol=1e-9)


def test_on_a_circle_the_cap_is_the_friction_share_or_the_lean_the_pendulum_holds():
    """Steady on a circle of curvature kappa, v^2 kappa / g = 0.8 mu (29-31 at omega_dot = 0)
    where friction binds; where the lean binds, the steady lean at full tilt
    sin(beta) / (1 + v^2 / V0^2) equals the lean that turns on kappa: the kinematic (6) on a
    patch, the dynamic (17) on a point contact, both recomputed here from analytic.py."""
    kappa = 0.8
    path = circle(1.0 / kappa, 20.0)
    low = ref.path_profile(path, 0.02, "point", ROBOT, 1.0, 0.01)
    v = math.sqrt(ref.FRICTION_MARGIN * 0.02 * GRAVITY / kappa)
    assert low.speed[500:-500] == pytest.approx(v, rel=1e-9)
    # (29-31) with k the dynamic gain gives the same share: v Omega = v^2 kappa
    lean = ref.lean_for_curvature(kappa, "point", ROBOT)
    I, I0, Ipz = ROBOT.shell_transverse_inertia, ROBOT.shell_axial_inertia, ROBOT.pendulum_inertia
    r = an.dynamic_path_radius(lean, ROBOT.radius, I, I0, Ipz)
    assert r == pytest.approx(1.0 / kappa, rel=1e-6)  # the lean turns on the path (17)
    omega = v / (ROBOT.radius * math.cos(lean))
    k = an.precession_gain("dynamic", lean, I, I0, Ipz)
    assert an.lateral_friction_share(omega, 0.0, lean, ROBOT.radius, k=k) == pytest.approx(0.8 * 0.02, rel=1e-6)
    patch_lean = math.atan(ROBOT.radius * kappa)
    assert an.kinematic_path_radius(patch_lean, ROBOT.radius) == pytest.approx(1.0 / kappa, rel=1e-9)  # (6)
    for contact, want in (("point", lean), ("patch", patch_lean)):
        high = ref.path_profile(path, 1.0, contact, ROBOT, 1.8, 0.01)
        v = high.speed[1000]
        assert v < 1.8  # (the lean binds, not the target)
        assert ref.LEAN_MARGIN * ref.SIN_BETA_MAX / (1 + v * v / ref.V0_SQ) == pytest.approx(want, rel=1e-9)


def test_on_a_patch_the_turns_torque_takes_its_share_of_the_ellipse():
    """Accelerating on a circle on a patch, the profile's acceleration is the largest with
    (mu_a / 0.8 mu)^2 + (Tz / 0.8 Tz_max)^2 = 1: mu_a the forward-plus-centripetal share (29-31),
    Tz the torque (27) the precession's growth needs, Tz_max (33); both recomputed here from
    analytic.py at the profile's own speeds. On a point contact (no torsion) the same
    acceleration is larger. Dropping the torque from the profile fails this."""
    kappa, mu, d = 0.9, 0.05, 0.01
    path = circle(1.0 / kappa, 6.0)
    patch = ref.path_profile(path, mu, "patch", ROBOT, 1.0, d)
    point = ref.path_profile(path, mu, "point", ROBOT, 1.0, d)
    j = 50  # early on, well below the cap: the forward pass's acceleration there
    ds = path.s[j + 1] - path.s[j]
    for prof, contact in ((patch, "patch"), (point, "point")):
        v0, v1 = prof.speed[j], prof.speed[j + 1]
        a = (v1 * v1 - v0 * v0) / (2 * ds)
        theta = abs(ref.lean_for_curvature(kappa, contact, ROBOT))
        omega, omega_dot = v0 / (ROBOT.radius * math.cos(theta)), a / (ROBOT.radius * math.cos(theta))
        share = math.hypot(a, v0 * v0 * kappa) / GRAVITY  # (29-31): forward and centripetal
        if contact == "patch":
            k = math.sin(theta)
            assert share == pytest.approx(
                an.lateral_friction_share(omega, omega_dot, theta, ROBOT.radius, k=k), rel=1e-6
            )
            tz = an.needed_friction_torque(
                omega_dot, theta, ROBOT.shell_transverse_inertia, ROBOT.shell_axial_inertia, ROBOT.pendulum_inertia
            )
            tz_max = an.patch_torque_capacity(mu, ROBOT.total_mass, d)
            used = (share / (0.8 * mu)) ** 2 + (tz / (0.8 * tz_max)) ** 2
        else:
            used = (share / (0.8 * mu)) ** 2
        assert used == pytest.approx(1.0, rel=1e-6), contact
    assert patch.speed[j + 1] < point.speed[j + 1]


def test_the_backward_pass_brakes_before_a_low_friction_stretch():
    """A bend whose second half is ice: the profile reaches the ice at no more than the ice's cap,
    braking beforehand at no more than the floor's bound; without the backward pass it would arrive
    at the dry floor's speed."""
    kappa = 0.8
    path = circle(1.0 / kappa, 12.0)
    mu = np.where(path.s > 6.0, 0.03, 1.0)
    p = ref.path_profile(path, mu, "point", ROBOT, 1.0, 0.01)
    entry = int(np.searchsorted(path.s, 6.0, side="right"))
    ice_cap = math.sqrt(ref.FRICTION_MARGIN * 0.03 * GRAVITY / kappa)
    assert p.speed[entry] <= ice_cap * (1 + 1e-12)
    assert p.speed[entry - 300] > ice_cap + 0.2  # it was faster 3 m before
    dec = -np.diff(p.speed**2) / (2 * np.diff(path.s))
    assert dec.max() <= A_PEND * (1 + 1e-9)  # (braking on the dry floor: the pendulum binds)
    assert (p.speed <= p.cap + 1e-12).all()


def test_a_grown_path_keeps_its_profile_where_the_robot_and_its_reference_are():
    """Tasks grows a path while the robot or its reference is within its grow_margin (the search
    margin and twice the braking distance at the task's lowest mu, at least 5 m) of its end: the profile of the longer path equals the shorter one's up to
    there, so growing is invisible in info."""
    env = gym.make("GimBallFast-v1", friction=0.05, contact_model="patch").unwrapped
    env.reset(seed=10**9 + 3)
    short = env.path
    long = short.extended(2 * short.length)
    a = ref.path_profile(short, 0.05, "patch", env.robot, 1.0, 0.01)
    b = ref.path_profile(long, 0.05, "patch", env.robot, 1.0, 0.01)
    keep = len(short.s) - env._tasks.tracking.grow_margin
    np.testing.assert_array_equal(a.speed[:keep], b.speed[:keep])
    np.testing.assert_array_equal(a.time[:keep], b.time[:keep])


def test_a_grown_profile_is_the_whole_recomputation_to_the_bit():
    """speed_profile(previous=) reuses the shorter path's caps, forward pass and, where the new
    backward pass meets it, its result: on 20 random paths, both contacts, a floor with low-mu
    stretches (so that braking reaches back), grown 10 -> 15 -> 22.5 -> 34 m as the env grows
    them, every sample's speed, cap and time equal a recomputation from scratch (a reuse one
    sample too far, or a stop before the passes agree, changes the last samples' numbers)."""
    from gimball_env.tracking import PATH_GROWTH
    from gimball_env.paths import make_path

    rng = np.random.default_rng(5)
    for trial in range(20):
        contact = ("point", "patch")[trial % 2]
        path = make_path("random", rng=rng, length=10.0, radius=2.0, max_curvature=float(rng.uniform(0.3, 1.5)))

        def floor(p, trial=trial):
            return np.where(np.sin(0.7 * p.s + trial) > 0.6, 0.05, 1.0)

        prof = ref.path_profile(path, floor(path), contact, ROBOT, 1.2, 0.02)
        for _ in range(3):
            path = path.extended(PATH_GROWTH * path.length)
            whole = ref.path_profile(path, floor(path), contact, ROBOT, 1.2, 0.02)
            prof = ref.path_profile(path, floor(path), contact, ROBOT, 1.2, 0.02, previous=prof)
            for field in ("speed", "cap", "time"):
                np.testing.assert_array_equal(getattr(prof, field), getattr(whole, field), err_msg=f"{trial} {field}")


@pytest.mark.parametrize("env_id", ["GimBall-v0", "GimBallFast-v1", "GimBallIce-v1"])
def test_the_env_reports_the_profile_under_the_robot_and_its_distance_since_the_reset(env_id):
    """info["reference_speed"] is the profile, recomputed here from the path, the floor's map
    (env.friction_at) and the contact, at the closest path sample; info["reference_distance"]
    the distance it covers in the steps' time from rest. Over a whole episode, across the path's
    growth, and the same in the batched env."""
    from agents.model_based import ModelBasedController

    env = gym.make(env_id, friction=0.05, contact_model="patch")
    u = env.unwrapped
    obs, _ = env.reset(seed=7)
    oracle, got = ModelBasedController(), []
    for k in range(1, 601):
        obs, _, term, trunc, info = env.step(oracle(obs, u))
        got.append((info["reference_speed"], info["reference_distance"], u.path_index, k * u.dt))
        if term or trunc:
            break
    path = u.path  # (grown: its samples so far unchanged)
    mu = u.friction_at(path.points)
    mine = ref.path_profile(path, mu, u.contact.model, u.robot, u.target_speed, u.contact.patch_diameter)
    for v, d, idx, t in got:
        assert v == mine.speed[idx]
        assert d == pytest.approx(mine.distance_at(t), abs=1e-9)
    assert len(got) == 600 and got[-1][1] > 5.0  # the whole episode, and it went somewhere
    assert path.length > 20.0  # (it grew from its first 20 m, or 26 m with zones)
    # the batched env reports the same numbers (one definition of the task)
    venv = gym.make_vec(
        env_id, num_envs=2, vectorization_mode="vector_entry_point", friction=0.05, contact_model="patch"
    )
    venv.reset(seed=7)
    env.reset(seed=7)
    rng = np.random.default_rng(1)
    for _ in range(100):
        a = rng.uniform(-1, 1, (2, 2)).astype(np.float32)
        a[:, 0] = np.abs(a[:, 0])
        _, _, _, _, vinfo = venv.step(a)
        _, _, term, trunc, info = env.step(a[0])
        assert vinfo["reference_speed"][0] == info["reference_speed"]
        assert vinfo["reference_distance"][0] == info["reference_distance"]
        if term or trunc:
            break


@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_on_mujoco_the_profile_is_the_limit_from_both_sides():
    """The oracle on the current fast task's (GimBallFast-v3, its 50/12 ms step) tight test paths
    (three of them), at mu = 0.05 (friction binds) and mu = 1 (the lean binds), on both contacts:
    at 1.0 x the profile no episode slides (> 5 % of its time slipping) or leaves the path
    (|cross-track| > 15 cm at some step); at 1.15 x every one does. Measured
    (docs/validation/reference_v3.md, 5 paths): at 1.0 x 0 % slipping and at most 11 cm (these
    three paths: 10 cm); at 1.15 x these three paths slip on 63-92 % of their time at mu = 0.05 and
    stray 21-44 cm at mu = 1, so both bounds have room for another CPU's rounding. A profile
    without its friction margin or its lean limit fails the first half; one 15 % too conservative
    the second. (The 2 ms step of v1-v2 has its record in docs/validation/reference.md: the same
    margins.)"""
    from agents import reference_check as rc
    from agents.protocol import held_out_set

    env_id = "GimBallFast-v3"
    seeds = held_out_set(env_id, {}, 4)["tight"][1:4]
    rows = rc.measure(len(seeds), (1.0, 1.15), seeds=seeds, env_id=env_id)
    for r in rows:
        failed = [rc.fails(e) for e in r["episodes"]]
        where = (
            r["contact"],
            r["mu"],
            r["scale"],
            [(round(e["slipping"], 3), round(e["max_cross_track"], 3)) for e in r["episodes"]],
        )
        if r["scale"] == 1.0:
            assert not any(failed), where
            assert all(e["reference_progress"] >= 0.9 for e in r["episodes"]), where
        else:
            assert all(failed), where


REWARD_CASES = [
    ("GimBallFast-v1", "point", 0.05),
    ("GimBallFast-v1", "patch", 0.05),
    ("GimBallFast-v1", "point", 1.0),
    ("GimBallFast-v1", "patch", 1.0),
    ("GimBallIce-v1", "point", 1.0),
    ("GimBallIce-v1", "patch", 1.0),
]


@pytest.mark.parametrize("env_id,contact,mu", REWARD_CASES)
@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_the_v1_rewards_optimum_is_driving_the_reference(env_id, contact, mu):
    """On one tight test path (with its ice layout on GimBallIce-v1), the oracle at 1.0 x the
    profile earns a higher v1 return than the same controller creeping (0.6 x) or overspeeding
    (1.2 x, which slides or strays). Margins measured (benchmarks/results/reward_order_v1.md, 24 rows):
    the 1.0 x return leads both by at least 170 over 600 steps (creeping costs 0.4 v_ref / v_t a
    step), far beyond rounding. The v0 reward orders these three the same way on these paths; it
    charges the profile's own slow-downs, which v1 does not (the table)."""
    from agents import reference_check as rc
    from agents.protocol import held_out_set

    seed = held_out_set(env_id, {}, 1)["tight"][0]
    env = gym.make(env_id, friction=mu, contact_model=contact)
    got = {scale: rc.oracle_episode(env, seed, scale) for scale in (0.6, 1.0, 1.2)}
    assert got[1.0]["env"] == pytest.approx(got[1.0]["v1"], rel=1e-9)  # (the v1 env pays the v1 reward)
    assert got[1.0]["v1"] > got[0.6]["v1"] and got[1.0]["v1"] > got[1.2]["v1"], {k: v["v1"] for k, v in got.items()}


# GimBall-v0 at the 2 ms step of every task before v3 (v1 and v2 step the same physics and share
# its rule; their oracle's records pass every cell too), and the current tasks on the v3 step. The
# margin to the rule on v3 (the oracle's records, every test episode): at most 4.05 cm mean
# cross-track, 2.5 % of the time slipping, 0.98 of the reference distance, against 5 cm, 5 % and
# 0.9: far wider than the spread a closed loop's rounding gives from one CPU to another
@pytest.mark.parametrize("env_id", ["GimBall-v0", "GimBallFast-v3", "GimBallIce-v3"])
@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_the_oracle_succeeds_in_every_cell(env_id):
    """The benchmark's calibration: the model-based controller, given mu and the map through the
    profile, meets protocol v2's rule in every cell (curvature x mu x contact) of the task's test
    set, on the first two test paths of each bucket here (the full table, 5 paths a cell, is on
    the results page's records: every cell 100 %). A profile that asked for more than the floor
    gives, a rule stricter than physics allows, or a step too coarse for the profile, fails here."""
    from agents.model_based import ModelBasedController
    from agents.protocol import run_protocol

    cells = run_protocol([ModelBasedController()], env_id, {}, 2)
    assert len(cells) == (12 if env_id == "GimBall-v0" else 18)
    bad = [
        (
            c.curvature,
            c.friction,
            c.contact_model,
            {m: c.per_run[m][0].tolist() for m in ("cross_track", "reference_progress", "slipping", "terminated")},
        )
        for c in cells
        if (c.per_run["success"][0] != 1.0).any()
    ]
    assert not bad


def test_observe_floor_ahead_shows_the_floors_mu_at_the_preview_points():
    """observe_floor_ahead=True appends the floor's mu at the four preview points (0.5-2 m ahead of
    the closest sample), as env.friction_at (the map, zones included) gives it there: over an ice
    episode that meets a zone, so the values change; off, the observation is as before."""
    from agents.model_based import ModelBasedController
    from gimball_env.observables import FLOOR_AHEAD_NAMES, OBS_NAMES
    from gimball_env.tracking import PREVIEW_DISTANCES

    env = gym.make("GimBallIce-v1", friction=0.2, contact_model="point", observe_floor_ahead=True)
    u = env.unwrapped
    assert u.obs_names[-4:] == FLOOR_AHEAD_NAMES and env.observation_space.shape == (len(OBS_NAMES) + 4,)
    assert gym.make("GimBallIce-v1").observation_space.shape == (len(OBS_NAMES),)
    obs, _ = env.reset(seed=10**9 + 3)
    oracle, seen = ModelBasedController(), set()
    offsets = [int(round(d / 0.01)) for d in PREVIEW_DISTANCES]
    for _ in range(400):
        obs, _, term, trunc, _ = env.step(oracle(obs[: len(OBS_NAMES)], u))
        last = len(u.path.s) - 1
        pts = u.path.points[[min(u.path_index + o, last) for o in offsets]]
        np.testing.assert_array_equal(obs[-4:], u.friction_at(pts))
        seen.update(obs[-4:].tolist())
        if term or trunc:
            break
    assert 0.2 in seen and min(seen) < 0.1  # the floor and a zone both came into view
