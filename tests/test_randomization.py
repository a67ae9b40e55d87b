"""Randomised robots (``robot_randomization``): the nominal robot kept exactly, the drawn robot
written into MuJoCo as its compiler would build it, the batch drawing as single envs do, the
draws inside their ranges, impossible ranges refused, and the rig's closed forms holding on
drawn robots.

The independent references: MuJoCo's own compiler (a model compiled from the drawn robot's MJCF
must step exactly as the nominal model with the robot written into it), the numbers of a pinned
episode recorded with the code before randomisation existed (commit 3dd874b), a robot rolling
straight without slipping (the slip measure must use the drawn radius), and the analytic models
of docs/physics.md on the lean rig.
"""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import gimball_env  # noqa: F401
from gimball_env import model as mdl
from gimball_env import randomization as rz
from gimball_env import validation as val
from gimball_env.params import ContactParams, RobotParams
from gimball_env.sb3 import GimBallVecEnv
from gimball_env.task import TaskParams
from gimball_env.vector import GimBallVectorEnv

NOMINAL = RobotParams()
KW = dict(contact_model=("point", "patch"), friction=(0.1, 0.8))  # floors drawn too: every draw in one reset


def _drawn(preset, seeds, **kw):
    env = gym.make("GimBall-v0", robot_randomization=preset, **kw)
    out = []
    for s in seeds:
        _, info = env.reset(seed=s)
        out.append((env.unwrapped.robot, info))
    return out


# -- the nominal robot -----------------------------------------------------------------------

# The pinned episode: GimBallFast-v2 from the first test seed (10^9) under fixed commands
# (drive 0.6, tilt 0.25 for 50 steps, then -0.3): x, y, lean, speed after 100 steps and the
# return, recorded with commit 3dd874b (before robot randomisation). A 1-ulp change of the start
# moves them by at most 4e-14 (measured; open loop over 5 s), so 1e-9 leaves six orders for
# another CPU's rounding, while any change of the robot, its model or the seed's draws moves
# them by far more.
PINNED = [3.726387079842091, 2.145186652652777, -0.0873269689994237, 1.081800176604333, 112.89741743962003]


def _pinned_episode(**kw):
    env = gym.make("GimBallFast-v2", **kw)
    env.reset(seed=10**9)
    actions = np.array([[0.6, 0.25]] * 100, np.float32)
    actions[50:, 1] = -0.3
    total = 0.0
    for a in actions:
        _, r, _, _, info = env.step(a)
        total += r
    return [info["x_position"], info["y_position"], info["lean"], info["speed"], total], env


@pytest.mark.parametrize("none", [None, "none", {}])
def test_none_is_todays_robot_bit_for_bit(none):
    assert TaskParams(robot_randomization=none).robot_randomization is None
    got, env = _pinned_episode(robot_randomization=none)
    np.testing.assert_allclose(got, PINNED, rtol=0, atol=1e-9)
    default, _ = _pinned_episode()
    assert got == default  # the same code path: the same bits
    assert env.unwrapped.robot == NOMINAL and "robot" not in env.reset(seed=1)[1]


# -- the drawn robot in MuJoCo ---------------------------------------------------------------


@pytest.mark.parametrize("contact", [ContactParams("point", 0.5), ContactParams("patch", 0.5, 0.01)])
def test_a_written_robot_steps_as_the_compiler_builds_it(contact):
    """The nominal model with a drawn robot written in (model.RobotFields) and mj_setConst run
    steps exactly as the model MuJoCo compiles from that robot's MJCF: 2000 steps of random
    commands, every coordinate equal to the bit. A field written wrong, or a derived constant
    left at the nominal robot's (subtree mass, inverse weights), shows at the first step."""
    spec = rz.check("hard", NOMINAL)
    for seed in range(3):
        robot = rz.draw(NOMINAL, spec, np.random.default_rng(seed))
        compiled, written = mdl.build_model(robot, contact), mdl.build_model(NOMINAL, contact)
        fields = mdl.RobotFields(written)
        fields.write(fields.of_model(written), robot)
        mujoco.mj_setConst(written, mujoco.MjData(written))
        for name in ("body_subtreemass", "body_invweight0", "dof_invweight0", "actuator_acc0"):
            assert getattr(written, name).tobytes() == getattr(compiled, name).tobytes(), name
        datas = [mujoco.MjData(m) for m in (compiled, written)]
        rng = np.random.default_rng(seed)
        for _ in range(400):
            u = rng.uniform(-1, 1, 2)
            for m, d in zip((compiled, written), datas):
                d.ctrl[:] = u
                mujoco.mj_step(m, d, 5)
        assert datas[0].qpos.tobytes() == datas[1].qpos.tobytes()
        assert datas[0].qvel.tobytes() == datas[1].qvel.tobytes()


def test_the_slip_measure_uses_the_drawn_radius():
    """A ball 30 % larger than nominal rolling straight on a grippy floor does not slip: its
    slip speed stays at the soft contact's creep (measured below 2e-3 m/s). A measure with the
    nominal radius would read the 30 % of the speed the wrong R omega leaves (about 0.2 m/s)."""
    env = gym.make(
        "GimBall-v0", robot_randomization={"radius": (1.3, 1.3)}, friction=1.0, path="circle", path_radius=1000.0
    )
    env.reset(seed=0)
    assert env.unwrapped.robot.radius == pytest.approx(1.3 * NOMINAL.radius, rel=1e-12)
    assert env.unwrapped.data.qpos[2] == env.unwrapped.robot.radius  # it starts resting on the floor
    for t in range(80):
        _, _, _, _, info = env.step(np.array([0.5, 0.0], np.float32))
    assert info["speed"] > 0.5
    assert info["slip_speed"] < 0.01


# -- the draws ---------------------------------------------------------------------------------


def _factors(robot: RobotParams) -> dict:
    n = NOMINAL
    return {
        "radius": robot.radius / n.radius,
        "shell_mass": robot.shell_mass / n.shell_mass,
        "shell_axial_inertia": robot.shell_axial_inertia / n.shell_axial_inertia,
        "shell_inertia_ratio": robot.shell_inertia_ratio / n.shell_inertia_ratio,
        "pendulum_mass": robot.pendulum_mass / n.pendulum_mass,
        "pendulum_length": robot.pendulum_length / n.pendulum_length,
        "pendulum_inertia": robot.pendulum_inertia / n.pendulum_inertia,
        "yoke_mass": robot.yoke_mass / n.yoke_mass,
        "drive_stall_torque": robot.drive_stall_torque / n.drive_stall_torque,
        "drive_no_load_speed": robot.drive_no_load_speed / n.drive_no_load_speed,
        "tilt_kp": robot.tilt_kp / n.tilt_kp,
        "tilt_kv": robot.tilt_kv / n.tilt_kv,
    }


@pytest.mark.parametrize("preset", ["mild", "hard"])
def test_the_drawn_robot_lies_within_its_ranges_and_changes_with_the_seed(preset):
    ranges = {name: (lo, hi) for name, lo, hi in rz.check(preset, NOMINAL)}
    drawn = _drawn(preset, range(40))
    for robot, info in drawn:
        assert RobotParams(**info["robot"]) == robot  # the reset info rebuilds the robot
        for name, f in _factors(robot).items():
            lo, hi = ranges[name]
            # 1e-12: the masses are drawn as factors on the shell, pendulum and yoke and summed
            # into the total: a few roundings of the factor
            assert lo - 1e-12 <= f <= hi + 1e-12, (name, f)
        lo, hi = ranges["pendulum_offset"]
        for off in (robot.pendulum_offset_x, robot.pendulum_offset_y):
            assert lo * robot.pendulum_length <= off <= hi * robot.pendulum_length
        lo, hi = ranges["joint_friction"]
        assert lo * NOMINAL.drive_torque_limit <= robot.drive_friction <= hi * NOMINAL.drive_torque_limit
        assert lo * NOMINAL.tilt_torque_limit <= robot.tilt_friction <= hi * NOMINAL.tilt_torque_limit
        # the unranged numbers stay the nominal robot's exactly
        assert (robot.drive_torque_limit, robot.tilt_range, robot.tilt_torque_limit) == (
            NOMINAL.drive_torque_limit,
            NOMINAL.tilt_range,
            NOMINAL.tilt_torque_limit,
        )
    robots = [r for r, _ in drawn]
    assert len(set(robots)) == len(robots)  # every seed its own robot
    assert robots[:5] == [r for r, _ in _drawn(preset, range(5))]  # the same seed, the same robot
    # the draws spread over the ranges: each factor's draws cover most of its range (40 uniform
    # draws leave an uncovered end of more than 20 % with probability 2 * 0.8^40 = 3e-4)
    for name, (lo, hi) in ranges.items():
        if name in ("pendulum_offset", "joint_friction"):
            continue
        fs = [_factors(r)[name] for r in robots]
        assert max(fs) - min(fs) >= 0.6 * (hi - lo), name


def test_hard_keeps_every_number_within_half_of_nominal():
    for robot, _ in _drawn("hard", range(40)):
        for f in dataclasses.fields(RobotParams):
            nominal, value = getattr(NOMINAL, f.name), getattr(robot, f.name)
            if nominal != 0:
                assert 0.5 <= value / nominal <= 1.5, f.name
    assert all(
        hi <= 1.5 and lo >= 0.5 for name, lo, hi in rz.check("hard", NOMINAL) if rz.PARAMETERS[name][0] == rz.RELATIVE
    )


def test_the_reference_profile_is_the_drawn_robots():
    """The feasible speed profile (the v1/v2 schedule) is planned for the robot that drives it:
    a robot with a weaker pendulum (m_p l down 30 %) gets a lower acceleration bound, so its
    profile climbs from rest more slowly than the nominal robot's on the same path."""
    weak = gym.make("GimBallFast-v2", robot_randomization={"pendulum_mass": (0.7, 0.7)})
    nominal = gym.make("GimBallFast-v2")
    weak.reset(seed=3), nominal.reset(seed=3)
    assert np.array_equal(weak.unwrapped.path.points, nominal.unwrapped.path.points)  # the seed's path
    t = 2.0  # s: still accelerating from rest
    assert weak.unwrapped.reference_distance_at(t) < 0.9 * nominal.unwrapped.reference_distance_at(t)


# -- one definition for every env ---------------------------------------------------------------


@pytest.mark.parametrize("preset", ["mild", "hard", {"radius": 0.05, "joint_friction": (0.02, 0.05)}])
def test_the_batch_draws_and_steps_each_robot_as_single_envs(preset):
    """The SB3 batch (with its same-step resets) against one gym.make env per seed, over three
    episodes of 1 s each: the same robots in the reset infos and the same observations, to the bit."""
    kw = dict(robot_randomization=preset, max_episode_seconds=1.0, **KW)
    seeds = [11, 12, 13]
    venv = GimBallVecEnv.make("GimBall-v0", len(seeds), nthread=1, **kw)
    for i, s in enumerate(seeds):
        venv.seed_next(i, s)
    obs = venv.reset()
    singles = [gym.make("GimBall-v0", **kw) for _ in seeds]
    for i, (e, s) in enumerate(zip(singles, seeds)):
        o, info = e.reset(seed=s)
        assert np.array_equal(o, obs[i]) and info["robot"] == venv.reset_infos[i]["robot"]
    rng = np.random.default_rng(0)
    resets = 0
    for _ in range(60):  # 20 steps per episode: two resets each
        act = (rng.uniform(-1, 1, (len(seeds), 2)) * 0.5).astype(np.float32)
        obs, _, dones, _ = venv.step(act)
        for i, e in enumerate(singles):
            o, _, te, tr, _ = e.step(act[i])
            if te or tr:
                assert dones[i]
                o, info = e.reset()  # the batch's next episode comes from the same generator
                assert info["robot"] == venv.reset_infos[i]["robot"]
                resets += 1
            assert np.array_equal(o, obs[i])
    assert resets >= 6


def test_the_gymnasium_vector_env_reports_each_drawn_robot():
    env = GimBallVectorEnv(2, robot_randomization="hard")
    _, info = env.reset(seed=4)
    single = gym.make("GimBall-v0", robot_randomization="hard")
    for i in range(2):
        assert info["robot"][i] == single.reset(seed=4 + i)[1]["robot"]
    assert info["_robot"].all()


def test_gymnasiums_env_checker_passes_on_randomised_robots():
    """Gymnasium's checker (seeded resets deterministic, spaces, API) on a "hard" env with the
    hardware kwargs on too: the robot, noise and pushes all come from the seeded generator."""
    from gymnasium.utils.env_checker import check_env

    env = gym.make(
        "GimBall-v0",
        robot_randomization="hard",
        observation_noise=1.0,
        pushes=0.5,
        action_latency=(0, 2),
        actuator_lag=(0.02, 0.2),
    ).unwrapped
    check_env(env, skip_render_check=True)


# -- domain_randomization: the four hardware kwargs as one preset ---------------------------------

# what each preset stands for, written out by hand (docs/environment.md): "hard" is the manifest's
# fast_v2_floor_ahead_hard training set
BY_HAND = {
    "mild": dict(robot_randomization="mild", observation_noise=0.5, action_latency=(0, 1), pushes=0.1),
    "hard": dict(robot_randomization="hard", observation_noise=1.0, action_latency=(0, 2), pushes=0.2),
}


@pytest.mark.parametrize("preset", ["mild", "hard"])
def test_domain_randomization_is_its_four_kwargs_given_by_hand(preset):
    """The same episodes, to the bit (observations, rewards, the drawn robot), single env and
    batch: the preset sets exactly the four values it documents, nothing else, in every env.
    Against "none" the episode differs (the preset does something)."""
    rng = np.random.default_rng(1)
    acts = (rng.uniform(-1, 1, (80, 2)) * 0.6).astype(np.float32)

    def episode(**kw):
        env = gym.make("GimBallFast-v2", max_episode_seconds=4.0, **kw)
        obs, info = env.reset(seed=21)
        out, robot = [obs], info.get("robot")
        for a in acts:
            obs, r, te, tr, _ = env.step(a)
            out += [obs, np.float64(r)]
            if te or tr:
                break
        return np.concatenate([np.ravel(x) for x in out]), robot

    (a, ra), (b, rb) = episode(domain_randomization=preset), episode(**BY_HAND[preset])
    assert np.array_equal(a, b) and ra == rb
    c, _ = episode()
    assert a.shape != c.shape or not np.array_equal(a, c)
    kw = dict(max_episode_seconds=1.0, **KW)
    venv = GimBallVecEnv.make("GimBall-v0", 2, nthread=1, domain_randomization=preset, **kw)
    by_hand = GimBallVecEnv.make("GimBall-v0", 2, nthread=1, **BY_HAND[preset], **kw)
    for v in (venv, by_hand):
        v.seed(5)
    assert np.array_equal(venv.reset(), by_hand.reset())
    for a in acts[:30]:
        assert np.array_equal(venv.step(np.stack([a, -a]))[0], by_hand.step(np.stack([a, -a]))[0])


@pytest.mark.parametrize(
    "kw, words",
    [
        (dict(domain_randomization="hrad"), "did you mean 'hard'"),
        (dict(domain_randomization=2), "domain_randomization must be one of ('none', 'mild', 'hard')"),
        (
            dict(domain_randomization="hard", observation_noise=0.3),
            "give either it or them, not both (got observation_noise=0.3)",
        ),
        (dict(domain_randomization="mild", robot_randomization="hard"), "not both (got robot_randomization='hard')"),
        (dict(domain_randomization="mild", action_latency=3), "not both (got action_latency=3)"),
    ],
)
def test_domain_randomization_never_overrides_a_kwarg_given_beside_it(kw, words):
    with pytest.raises((TypeError, ValueError)) as e:
        TaskParams(**kw)
    msg = str(e.value)
    assert words in msg and "\n" not in msg, msg


def test_domain_randomization_beside_its_own_values_or_defaults_is_the_preset():
    """Given with one of its own values, or a kwarg at its default, the preset stands; "none"
    changes nothing."""
    hard = TaskParams(domain_randomization="hard")
    assert TaskParams(domain_randomization="hard", observation_noise=1.0, pushes=0.2) == hard
    assert TaskParams(domain_randomization="hard", action_latency=0) == hard
    assert TaskParams(domain_randomization="none") == TaskParams(domain_randomization=None)
    assert dataclasses.replace(TaskParams(domain_randomization="none"), domain_randomization=None) == TaskParams()


# -- refusals ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "bad, words",
    [
        ("harsh", "one of ('none', 'mild', 'hard')"),
        ({"radious": 0.1}, "did you mean 'radius'"),
        ({"shell_mass": -0.1}, "robot_randomization['shell_mass'] must be in [0, 1)"),
        ({"shell_mass": 1.0}, "[0, 1)"),
        ({"pendulum_mass": (1.2, 0.8)}, "lo <= hi"),
        ({"pendulum_mass": (0.0, 1.2)}, "(0, 5]"),
        ({"tilt_kp": (0.5, 1.0, 2.0)}, "a number or a pair"),
        ({"shell_inertia_ratio": (0.4, 1.0)}, "I0 <= 2 I"),
        ({"pendulum_length": (3.0, 3.5)}, "pendulum_length must be < radius"),
        ({"pendulum_offset": 0.99, "pendulum_length": (2.5, 3.0)}, "inside the shell"),
        ({"drive_no_load_speed": (0.2, 1.0)}, "top speed of the slowest robot"),
        (3, "a preset name"),
    ],
)
def test_bad_ranges_are_refused_with_one_clear_line(bad, words):
    with pytest.raises((TypeError, ValueError)) as e:
        gym.make("GimBall-v0", robot_randomization=bad, target_speed=1.0)
    msg = str(e.value)
    assert words in msg and "\n" not in msg and "robot_randomization" in msg, msg


# -- the physics on drawn robots -------------------------------------------------------------------


@pytest.mark.slow
def test_the_rig_checks_hold_on_five_hard_robots():
    """The lean rig's closed-form checks (tests/test_validation.py) on the first five robots
    "hard" draws, with the nominal robot's tolerances: the radius ratio (18) to 1e-4, the
    kinematic precession on a 20 mm patch to 1e-4, the slip onset within 1 % of the elliptic
    boundary. Where the elliptic onset lies below MuJoCo's torsion floor (a shell with I close to
    I0 needs almost no friction torque, eq. 27), the prediction is that no representable patch
    slips, and the rig must not slip at the floor."""
    from gimball_env.params import MIN_TORSION_COEFFICIENT

    for robot, _ in _drawn("hard", range(5)):
        for row in val.radius_ratio_table(
            ratios=(None,), ipzs=(0.0, robot.pendulum_vertical_inertia), thetas=(0.2,), duration=3.0, robot=robot
        ):
            assert abs(row["rel_diff"]) <= 1e-4
        rows, ks = val.patch_to_kinematic(diameters=(0.02,), duration=1.5, robot=robot)
        assert abs(rows[0]["Omega/omega @1s"] / ks["k_kinematic"] - 1) <= 1e-4
        mu = 0.2
        row = val.slip_onset_table(mus=(mu,), rtol=2e-3, robot=robot)[0]
        floor_mm = 1e3 * 3 * MIN_TORSION_COEFFICIENT / mu
        if row["elliptic_mm"] > 1.5 * floor_mm:
            assert abs(row["vs_elliptic"]) <= 0.01, row
        else:
            assert row["measured_mm"] == pytest.approx(floor_mm, rel=1e-3), row
