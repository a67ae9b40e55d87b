"""Friction zones: the floor-shell pair follows the floor under the contact point.

Checked against computations made here: which zone contains the ball's centre
(the contact is below it on the flat floor), MuJoCo stepped substep by substep
with the pair set by hand, and the braking deceleration measured on the run.
"""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import gimball_env  # noqa: F401
from gimball_env import model as mdl
from gimball_env.env import GimBallEnv
from gimball_env.params import ContactParams

STRAIGHT = dict(
    path="random", max_curvature=1e-6, max_path_error=50.0, max_lean=1.5, max_swing=3.1, reset_noise_scale=0.0
)


def _inside(x, y, zone):
    zx, zy, r, _ = zone
    return (x - zx) ** 2 + (y - zy) ** 2 < r * r


@pytest.mark.parametrize("contact_model", ["point", "patch"])
def test_the_pair_friction_switches_where_the_contact_point_crosses_a_zone_boundary(contact_model):
    """frame_skip=1: each env step is one substep, whose pair friction is decided by the
    position at its start. The pair (and the patch's torsion mu d / 3) is the zone's exactly
    when that position is inside the disc, the episode's floor otherwise."""
    zone = (0.12, 0.0, 0.06, 0.05)
    env = GimBallEnv(contact_model=contact_model, friction=0.8, frame_skip=1, friction_zones=[zone], **STRAIGHT)
    env.reset(seed=0)
    pid = env._pair
    inside_seen = outside_after = 0
    for _ in range(700):
        x, y = env.data.qpos[0], env.data.qpos[1]
        _, _, _, _, info = env.step(np.array([1.0, 0.0]))
        want = ContactParams(contact_model, 0.05 if _inside(x, y, zone) else 0.8, 0.01)
        np.testing.assert_array_equal(env.model.pair_friction[pid], mdl.pair_friction(want))
        assert info["floor_friction"] == want.friction and info["friction_zone"] == (0 if _inside(x, y, zone) else -1)
        inside_seen += _inside(x, y, zone)
        outside_after += inside_seen > 0 and not _inside(x, y, zone)
    assert inside_seen > 20 and outside_after > 20  # it rolled in and out again
    if contact_model == "patch":
        assert mdl.pair_friction(ContactParams("patch", 0.05, 0.01))[2] == pytest.approx(0.05 * 0.01 / 3)


def test_every_substep_of_an_env_step_uses_the_floor_under_it():
    """frame_skip 25, zone_update_substeps 1: the env step equals 25 mj_steps of a copy of
    the model with the pair set by hand before each from the zone containing the centre."""
    zones = [(0.0, 0.0, 0.05, 0.03), (0.25, 0.0, 0.1, 0.06)]
    env = GimBallEnv(contact_model="patch", friction=0.5, friction_zones=zones, **STRAIGHT)
    env.reset(seed=1)
    m, d = env.model, env.data
    ref_m, ref_d = mujoco.MjModel.from_xml_string(mdl.mjcf(env.robot, env.contact, env.sim)), mujoco.MjData(m)
    mdl.apply_contact(ref_m, env.contact)
    switched = 0
    for _ in range(30):
        mujoco.mj_copyData(ref_d, m, d)
        before = None
        for _ in range(25):
            x, y = ref_d.qpos[0], ref_d.qpos[1]
            hits = [z[3] for z in zones if _inside(x, y, z)]
            mu = min(hits) if hits else 0.5
            switched += before is not None and mu != before
            before = mu
            ref_m.pair_friction[0] = mdl.pair_friction(ContactParams("patch", mu, 0.01))
            ref_d.ctrl[:] = [1.0, 0.0]
            mujoco.mj_step(ref_m, ref_d)
        env.step(np.array([1.0, 0.0]))
        np.testing.assert_array_equal(d.qpos, ref_d.qpos)
        np.testing.assert_array_equal(d.qvel, ref_d.qvel)
    assert switched >= 2  # some env steps switched mid-step


def test_a_coarser_update_rate_is_a_documented_approximation():
    """zone_update_substeps=25 switches once per env step: the run differs from the
    per-substep one (it is an approximation), and both stay finite."""
    zones = [(0.3, 0.0, 0.15, 0.03)]
    fine = GimBallEnv(friction=0.5, friction_zones=zones, **STRAIGHT)
    coarse = GimBallEnv(friction=0.5, friction_zones=zones, zone_update_substeps=25, **STRAIGHT)
    fine.reset(seed=0)
    coarse.reset(seed=0)
    for _ in range(40):
        a, *_ = fine.step(np.array([1.0, 0.0]))
        b, *_ = coarse.step(np.array([1.0, 0.0]))
    assert np.isfinite(a).all() and np.isfinite(b).all() and not np.array_equal(a, b)


def _brake_run(contact_model, zones):
    """Drive straight (command 0.5), brake (-0.5) from x = 0.8 m; per step: speed, slipping,
    zone, braking; until x = 2.2 m, the ball nearly stops or the pendulum swings over."""
    env = GimBallEnv(contact_model=contact_model, friction=1.0, friction_zones=zones, **STRAIGHT)
    env.reset(seed=0)
    rows = []
    for _ in range(200):
        brake = env.data.qpos[0] > 0.8
        _, _, term, _, info = env.step(np.array([-0.5 if brake else 0.5, 0.0]))
        rows.append((info["speed"], info["slipping"], info["friction_zone"], brake))
        if info["x_position"] > 2.2 or term or (brake and info["speed"] < 0.1):
            break
    return env.dt, [np.array(c) for c in zip(*rows)]


@pytest.mark.parametrize("contact_model", ["point", "patch"])
def test_braking_onto_ice_slides_on_the_ice_and_not_before(contact_model):
    """The braking deceleration a, measured on a run without ice, lies between mu_ice g and
    the floor's mu g: the same run across a mu = 0.02 disc rolls without sliding up to the
    disc and slides on it."""
    g, mu_ice = 9.81, 0.02
    dt, (speed, _, _, braking) = _brake_run(contact_model, None)
    start = int(np.argmax(braking))
    dv = -np.diff(speed[start:])
    a = dv[: max(int(np.argmax(speed[start + 1 :] < 0.15)), 3)].mean() / dt  # while it still rolls on
    assert mu_ice * g < a < 1.0 * g, a
    _, (speed, slipping, zone, braking) = _brake_run(contact_model, [(1.3, 0.0, 0.4, mu_ice)])
    on_ice = zone == 0
    reached = np.cumsum(on_ice) > 0
    assert on_ice.sum() >= 3 and braking[on_ice].all()
    assert not slipping[~reached].any()  # rolled without sliding up to the ice, braking included
    assert slipping[on_ice].mean() > 0.5  # and slides on it


def test_random_zones_lie_near_the_path_within_the_documented_ranges():
    from gimball_env.task import RANDOM_ZONES

    env = gym.make("GimBallIce-v0").unwrapped
    counts = set()
    for seed in range(20):
        env.reset(seed=seed)
        z = env._tasks.floor.zones[0]
        live = z[z[:, 2] > 0]
        counts.add(len(live))
        lo, hi = RANDOM_ZONES["radius"]
        assert ((live[:, 2] >= lo) & (live[:, 2] <= hi)).all()
        lo, hi = RANDOM_ZONES["friction"]
        assert ((live[:, 3] >= lo) & (live[:, 3] <= hi)).all()
        for x, y, r, _ in live:  # centre within offset * r of the path, 3-25 m along it
            pp = env.path.locate((x, y), 0, back=0, ahead=len(env.path.s))
            assert abs(pp.cross_track) <= RANDOM_ZONES["offset"] * r + 0.01
            assert 3.0 - 0.02 <= pp.progress <= 25.0 + 0.02
    assert counts == {1, 2, 3}


def test_gimball_ice_passes_the_env_checkers_and_is_deterministic():
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    check_env(gym.make("GimBallIce-v0").unwrapped, skip_render_check=True)  # (its "human" check needs a window)
    sb3_check_env(gym.make("GimBallIce-v0"))
    a, b = gym.make("GimBallIce-v0"), gym.make("GimBallIce-v0")
    oa, _ = a.reset(seed=5)
    ob, _ = b.reset(seed=5)
    np.testing.assert_array_equal(oa, ob)
    rng = np.random.default_rng(0)
    for _ in range(50):
        act = rng.uniform(-1, 1, 2)
        ra, rb = a.step(act), b.step(act)
        np.testing.assert_array_equal(ra[0], rb[0])
        assert ra[1:4] == rb[1:4]


def test_the_registered_variants_are_the_documented_tasks():
    fast, ice = gym.make("GimBallFast-v0").unwrapped, gym.make("GimBallIce-v0").unwrapped
    for env in (fast, ice):
        t = env.task
        assert t.target_speed == 1.0 and t.max_curvature == 1.0 and t.friction == (0.05, 1.0)
        assert t.contact_model == ("point", "patch") and t.observe_friction is False
    assert fast.task.friction_zones is None and ice.task.friction_zones == "random"
    assert gym.make("GimBall-v0").unwrapped.task.friction_zones is None


@pytest.mark.parametrize(
    "zones, exc, match",
    [
        ("ice", ValueError, "friction_zones"),
        ([], TypeError, "friction_zones"),
        ([(0.0, 0.0, 1.0)], TypeError, r"friction_zones\[0\] must be \(x, y, radius, mu\)"),
        ([(0.0, 0.0, -1.0, 0.1)], ValueError, r"friction_zones\[0\] radius"),
        ([(0.0, 0.0, 1.0, 0.0)], ValueError, r"friction_zones\[0\] mu"),
        ([(0.0, float("nan"), 1.0, 0.1)], ValueError, r"friction_zones\[0\] y"),
        ([(0.0, 0.0, 1.0, 1e-4)], ValueError, "patch_diameter"),  # torsion mu d / 3 below MuJoCo's floor
    ],
)
def test_bad_zones_are_refused_naming_them(zones, exc, match):
    with pytest.raises(exc, match=match):
        GimBallEnv(contact_model="patch", friction_zones=zones)


def test_a_bad_update_rate_is_refused():
    for bad in (0, 26):
        with pytest.raises(ValueError, match="zone_update_substeps"):
            GimBallEnv(friction_zones="random", zone_update_substeps=bad)


def test_random_zones_on_a_short_fixed_path_lie_along_it():
    """max_episode_seconds fixes a path shorter than the 3-25 m placement range: the zones are
    drawn along the path there is, not piled at its end."""
    env = GimBallEnv(friction_zones="random", max_episode_seconds=2.0)  # a 9.4 m path
    for seed in range(10):
        env.reset(seed=seed)
        live = env._tasks.floor.zones[0][env._tasks.floor.zones[0][:, 2] > 0]
        for x, y, r, _ in live:
            pp = env.path.locate((x, y), 0, back=0, ahead=len(env.path.s))
            assert 3.0 - 0.02 <= pp.progress <= env.path.length - 0.01
        ends = [env.path.locate((x, y), 0, back=0, ahead=len(env.path.s)).index for x, y, _, _ in live]
        assert len(set(ends)) == len(ends)  # (not all at the last sample)


def test_friction_at_is_the_friction_the_contact_meets_there():
    """env.friction_at (the floor's map, which the model-based controller reads) gives, at the
    ball's own contact point, the friction info["floor_friction"] reports after each step
    (locate_floor: the env's own switching), on a run across two overlapping zones."""
    zones = [(0.4, 0.0, 0.3, 0.03), (0.7, 0.0, 0.3, 0.06), (-5.0, -5.0, 1.0, 0.5)]
    env = GimBallEnv(friction_zones=zones, friction=0.4, path="circle", path_radius=3.0)
    env.reset(seed=0)
    seen = set()
    for _ in range(60):
        _, _, term, trunc, info = env.step(np.array([0.6, 0.0]))
        here = env.friction_at([(info["x_position"], info["y_position"])])
        assert here[0] == info["floor_friction"], (info["x_position"], here, info["floor_friction"])
        seen.add(info["floor_friction"])
        if term or trunc:
            break
    assert {0.4, 0.03} <= seen  # it crossed from the floor onto the zones
    # the lowest mu where zones overlap; the floor elsewhere
    np.testing.assert_array_equal(
        env.friction_at([(0.55, 0.0), (0.9, 0.0), (-5.0, -5.0), (2.0, 2.0)]), [0.03, 0.06, 0.5, 0.4]
    )
    assert GimBallEnv().friction_at([(0.0, 0.0)])[0] == 0.2  # no zones: the floor
