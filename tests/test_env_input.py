"""Every constructor argument and every action, valid or not (property-based, with hypothesis).

The documented behaviour (gimball_env.task, gimball_env.checks): an invalid
argument raises TypeError (wrong kind) or ValueError (out of range) whose
message names the parameter, before MuJoCo is touched; a valid one gives an
env whose steps return finite observations and rewards, or truncate with
info["sim_unstable"].
"""

import math
import re
import os

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import gimball_env  # noqa: F401
from gimball_env.env import GimBallEnv
from gimball_env.task import check_env_kwargs

# -- valid values: each chosen so that any combination of them is valid too
# (dt <= 50 * 5 ms, torsion mu d / 3 >= 0.01 * 5 mm / 3 > 1e-5 m, target speed
# below the slowest robot's top speed 0.15 m * 8 rad/s)
VALID = {
    "contact_model": st.sampled_from(["point", "patch", ("point", "patch"), ["patch"]]),
    "friction": st.one_of(
        st.floats(0.01, 5.0), st.tuples(st.floats(0.01, 0.1), st.floats(0.1, 5.0)), st.integers(1, 3)
    ),
    "patch_diameter": st.floats(0.005, 0.05),
    "path": st.sampled_from(["random", "circle", "figure8"]),
    "path_radius": st.floats(0.5, 100.0),
    "max_curvature": st.floats(0.05, 2.0),
    "target_speed": st.floats(0.05, 1.0),
    "cross_track_weight": st.floats(0.0, 100.0),
    "heading_weight": st.floats(0.0, 100.0),
    "progress_weight": st.floats(0.0, 100.0),
    "slip_weight": st.floats(0.0, 1000.0),
    "spin_weight": st.floats(0.0, 10.0),
    "ctrl_cost_weight": st.floats(0.0, 10.0),
    "tracking_scale": st.floats(0.01, 10.0),
    "max_path_error": st.floats(0.1, 10.0),
    "max_lean": st.floats(0.1, 1.5),
    "max_swing": st.floats(0.5, 3.1),
    "reset_noise_scale": st.floats(0.0, 0.2),
    "frame_skip": st.integers(1, 50),
    "timestep": st.floats(1e-4, 0.005),
    "integrator": st.sampled_from(["Euler", "implicitfast", "RK4"]),
    "robot": st.one_of(
        st.none(),
        st.fixed_dictionaries(
            {},
            optional={
                "radius": st.floats(0.15, 0.4),
                "shell_inertia_ratio": st.floats(0.6, 3.0),
                "pendulum_mass": st.floats(0.5, 2.5),
                "drive_no_load_speed": st.floats(8.0, 20.0),
            },
        ),
    ),
    "max_episode_seconds": st.one_of(st.none(), st.floats(0.5, 60.0)),
    "observe_friction": st.booleans(),
    "observe_floor_ahead": st.booleans(),
    "reward_speed": st.sampled_from(["target", "reference", "schedule"]),
    "action_latency": st.one_of(st.integers(0, 4), st.tuples(st.integers(0, 2), st.integers(2, 5))),
    "observation_noise": st.floats(0.0, 3.0),
    "pushes": st.one_of(
        st.none(),
        st.floats(0.0, 3.0),
        st.fixed_dictionaries({"rate": st.floats(0.0, 2.0)}, optional={"impulse": st.just((0.1, 1.0))}),
    ),
    "camera_id": st.sampled_from([None, -1, 0]),
    "friction_zones": st.sampled_from(
        [None, "random", [(1.0, 0.0, 0.5, 0.05)], [(0.0, 0.0, 0.3, 0.1), (2.0, 1.0, 1.0, 0.03)]]
    ),  # (mu d / 3 >= 5e-5 m)
}
# GimBall-v0 and the variants built on it: every table here runs against each, with their
# registered kwargs under the drawn ones (GimBallIce-v0: mu ranges, both contacts, random zones)
ENV_IDS = ["GimBall-v0", "GimBallIce-v0", "GimBallIce-v1"]

NOT_A_NUMBER = ["0.2", None, True, 1j, [0.2], b"1"]
NON_FINITE = [math.nan, math.inf, -math.inf, 10**400]


# benchmarks/fuzz_inputs.py runs these property tests with many more examples
SCALE = int(os.environ.get("GIMBALL_FUZZ_SCALE", "1"))


def _reals(lo_bad, hi_bad=()):
    return st.sampled_from(NOT_A_NUMBER + NON_FINITE + list(lo_bad) + list(hi_bad))


INVALID = {
    "contact_model": st.sampled_from([3, None, "points", (), ("point", 3), {"point"}, True]),
    "friction": st.one_of(
        _reals([0.0, -0.1], [11.0, 1e308]),
        st.sampled_from([(0.5, 0.1), (0.1,), (0.1, "1"), (0.0, 1.0), (0.1, math.nan)]),
    ),
    "patch_diameter": _reals([0.0, -0.01], [5.0, 1e308]),
    "path": st.sampled_from(["spiral", 1, None, "Random"]),
    "path_radius": _reals([0.0, -2.0, 0.01], [1e5, 1e308]),
    "max_curvature": _reals([0.0, -1.0], [11.0, 1e308]),
    "target_speed": _reals([0.0, -0.5], [9.0, 1e308]),  # (above every VALID robot's top speed: 0.4 m x 20 rad/s)
    "cross_track_weight": _reals([-1.0], [1e7, 1e308]),
    "slip_weight": _reals([-0.1], [1e308]),
    "tracking_scale": _reals([0.0, 5e-324, -1.0], [1e308]),
    "max_path_error": _reals([0.0, -1.0], [1e308]),
    "max_lean": _reals([0.0], [2.0, 1e308]),
    "max_swing": _reals([0.0], [4.0]),
    "reset_noise_scale": _reals([-0.01], [1e308, 2.0]),
    "frame_skip": st.sampled_from([0, -1, 2.5, 25.0, True, "25", None, math.nan, math.inf, 10**400]),
    "timestep": _reals([0.0, -0.001, 5e-324], [5.0, 0.2]),
    "integrator": st.sampled_from(["RK45", "rk4", 4, None]),
    "robot": st.sampled_from(
        [
            {"shell_inertia_ratio": 0.3},
            {"radius": 1e6},
            {"radius": "0.2"},
            {"mass": 5.0},
            {"total_mass": 1.0},
            {"pendulum_length": 0.3},
            "gimball",
            3,
            {"radius": True},
        ]
    ),
    "render_mode": st.sampled_from(["ascii", "rgb", 1, True]),
    "width": st.sampled_from([0, -1, 10**6, "x", 1.5, None, True]),
    "height": st.sampled_from([0, -1, 10**6, "64", 64.0]),
    "camera_name": st.sampled_from(["nope", 3, "Track"]),
    "camera_id": st.sampled_from([99, 1, -2, 0.0, "0", True]),
    "default_camera_config": st.sampled_from(
        [{"distance": -1.0}, {"zoom": 2}, "far", {"lookat": [0, 0]}, {"azimuth": "90"}]
    ),
    "max_episode_seconds": st.sampled_from([math.nan, math.inf, -10.0, 0.0, "30", 1e6, True]),
    "observe_friction": st.sampled_from(["yes", 1, 0, None, "False"]),
    "observe_floor_ahead": st.sampled_from(["yes", 1, 0, None, "True"]),
    "reward_speed": st.sampled_from(["profile", "Reference", "reference ", 1, None, True, ""]),
    "action_latency": st.sampled_from([-1, 21, 1.5, "2", (3, 1), (0, 1, 2), True, None, math.nan]),
    "observation_noise": st.sampled_from([-0.1, 11.0, math.nan, math.inf, "1", True, None]),
    "pushes": st.sampled_from(
        [-1.0, 11.0, math.nan, "often", {"force": 1}, {"rate": 1, "impulse": (2, 1)}, {"rate": 1, "impulse": 1.0}, True]
    ),
    "friction_zones": st.sampled_from(
        [
            "ice",
            [],
            [(0.0, 0.0, 1.0)],
            [(0.0, 0.0, -1.0, 0.1)],
            [(0.0, 0.0, 1.0, 0.0)],
            3,
            [(0.0, math.nan, 1.0, 0.1)],
            [(0.0, 0.0, 1.0, "0.1")],
        ]
    ),
    "zone_update_substeps": st.sampled_from([0, -1, 2.5, True, "1", None, math.nan, 10**400]),
}


def _expect_named(kwargs, name, make=GimBallEnv):
    with pytest.raises((TypeError, ValueError)) as err:
        make(**kwargs)
    assert name in str(err.value), (name, kwargs, str(err.value))
    return err.value


ACTIONS = st.one_of(
    st.tuples(st.floats(-5, 5), st.floats(-5, 5)).map(np.array),
    st.tuples(st.floats(-1, 1), st.floats(-1, 1)).map(lambda a: np.array(a, np.float32)),
    st.tuples(st.integers(-2, 2), st.integers(-2, 2)).map(list),
)


# GimBall-v0 in the fast tier, the variants (2.6 s each) in the slow one (docs/testing.md)
@pytest.mark.parametrize(
    "env_id", [e if e == "GimBall-v0" else pytest.param(e, marks=pytest.mark.slow) for e in ENV_IDS]
)
@settings(max_examples=40 * SCALE, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(kwargs=st.fixed_dictionaries({}, optional=VALID), actions=st.lists(ACTIONS, min_size=50, max_size=50))
def test_valid_kwargs_step_finite_or_truncate_unstable(env_id, kwargs, actions):
    env = gym.make(env_id, **kwargs)
    obs, info = env.reset(seed=0)
    assert np.isfinite(obs).all() and env.observation_space.contains(obs)
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        if info["sim_unstable"]:
            assert trunc and not term and np.isfinite(obs).all()
            break
        assert np.isfinite(obs).all() and math.isfinite(r)
        if term or trunc:
            obs, info = env.reset()
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
@settings(max_examples=150 * SCALE, deadline=None)
@given(base=st.fixed_dictionaries({}, optional=VALID), data=st.data())
def test_any_invalid_kwarg_raises_naming_it(env_id, base, data):
    name = data.draw(st.sampled_from(sorted(INVALID)))
    bad = data.draw(INVALID[name])
    kwargs = {**base, name: bad}
    if name == "camera_name":
        kwargs.pop("camera_id", None)  # both given is its own error
    # (the env itself, under the id's registered kwargs: gym.make trips on a non-string
    # render_mode in its own code before the env is built)
    _expect_named(kwargs, name, make=lambda **kw: GimBallEnv(**{**gym.spec(env_id).kwargs, **kw}))
    # the CLIs' edge check says the same without building anything
    with pytest.raises((TypeError, ValueError)) as err:
        check_env_kwargs({**gym.spec(env_id).kwargs, **kwargs})
    assert name in str(err.value)


@settings(max_examples=60 * SCALE, deadline=None)
@given(
    bad=st.one_of(
        st.sampled_from(
            [
                "ab",
                b"xy",
                None,
                [None, 0],
                [1j, 0],
                np.array([1 + 1j, 0]),
                np.array(["1", "0"]),
                [10**400, 0],
                [0.0],
                [[0.0, 0.0]],
                [0, 0, 0],
                np.ma.array([0.1, 0.2]),
                [True, False],
                {"drive": 0},
                np.zeros((2, 1)),
            ]
        ),
        st.tuples(st.sampled_from([math.nan, math.inf, -math.inf]), st.floats(-1, 1)).map(np.array),
    )
)
def test_invalid_action_raises_and_leaves_the_simulation_untouched(bad):
    env = GimBallEnv()
    env.reset(seed=1)
    before = (env.data.qpos.copy(), env.data.qvel.copy(), env.data.time)
    with pytest.raises((TypeError, ValueError), match="action"):
        env.step(bad)
    np.testing.assert_array_equal(env.data.qpos, before[0])
    np.testing.assert_array_equal(env.data.qvel, before[1])
    assert env.data.time == before[2]


# Inputs that once went wrong (the workflows issue's list), kept as explicit cases.
ONCE_FAILED = [
    ({"target_speed": "fast"}, "target_speed"),
    ({"target_speed": None}, "target_speed"),
    ({"timestep": "0.2"}, "timestep"),
    ({"frame_skip": math.nan}, "frame_skip"),
    ({"contact_model": 3}, "contact_model"),
    ({"width": "x"}, "width"),
    ({"robot": {"shell_inertia_ratio": 0.3}}, "shell_inertia_ratio"),
    ({"max_episode_seconds": math.nan}, "max_episode_seconds"),
    ({"max_episode_seconds": math.inf}, "max_episode_seconds"),
    ({"max_episode_seconds": -10}, "max_episode_seconds"),
    ({"max_episode_seconds": -1}, "max_episode_seconds"),
    ({"frame_skip": math.inf}, "frame_skip"),
    ({"timestep": 5e-324}, "timestep"),
    ({"reset_noise_scale": 1e308}, "reset_noise_scale"),
    ({"timestep": 5.0}, "timestep"),
    ({"robot": {"radius": 1e6}}, "radius"),
    ({"width": 0}, "width"),
    ({"width": -1}, "width"),
    ({"height": 10**6}, "height"),
    ({"camera_id": 99}, "camera_id"),
    ({"camera_name": "nope"}, "camera_name"),
    ({"frame_skip": True}, "frame_skip"),
    ({"friction": "0.2"}, "friction"),
    ({"slip_weight": True}, "slip_weight"),
    ({"frame_skip": 400, "timestep": 0.005}, "frame_skip * timestep"),
    ({"max_episode_seconds": 1000.0}, "max_episode_seconds"),
]


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("kwargs,name", ONCE_FAILED, ids=[f"{k}" for k, _ in ONCE_FAILED])
def test_inputs_that_once_went_wrong(kwargs, name, env_id):
    _expect_named(kwargs, name, make=lambda **kw: gym.make(env_id, **kw))


def test_path_memory_follows_the_episode_and_is_capped():
    """The path starts START_PATH_LENGTH beyond its growth margin (not as long as 600 steps
    need at top speed) and grows by PATH_GROWTH as the robot nears its end, with the samples it
    had unchanged; at MAX_PATH_LENGTH it stops and the episode ends there. An env with
    dt = 0.5 s no longer allocates its 300 s path up front."""
    from gimball_env import task
    from gimball_env.tracking import PATH_GROWTH, SAMPLE_SPACING

    env = gym.make("GimBall-v0", path="circle").unwrapped
    env.reset(seed=0)
    from gimball_env.tracking import START_PATH_LENGTH

    start = START_PATH_LENGTH + (env._tasks.tracking.grow_margin + 1) * SAMPLE_SPACING
    assert env.path.length == pytest.approx(start, abs=0.02)  # not the 70 m 600 steps at top speed need
    # (nearly straight and a far termination distance: the straight drive stays on it)
    # (and max_swing near pi: at dt = 0.5 s the pendulum swings far between commands)
    slow = GimBallEnv(
        path="random",
        max_curvature=0.01,
        max_path_error=1e3,
        max_swing=3.1,
        frame_skip=100,
        timestep=0.005,
        reset_noise_scale=0.0,
    )
    slow.reset(seed=3)
    first = slow.path
    assert first.length == pytest.approx(
        START_PATH_LENGTH + (slow._tasks.tracking.grow_margin + 1) * SAMPLE_SPACING, abs=0.02
    )
    short = GimBallEnv(frame_skip=1)  # 600 steps of 2 ms at top speed need less than the start length
    short.reset(seed=0)
    assert short.path.length == pytest.approx(short.robot.top_speed * 1.2 * 1.2 + 5.0, abs=0.02)
    n = len(first.s) - 2  # the last two samples' heading/curvature use one-sided differences
    steps = 0
    while slow.path is first:
        obs, r, term, trunc, info = slow.step(np.array([1.0, 0.0]))
        steps += 1
        assert not term, info
    np.testing.assert_array_equal(slow.path.points[:n], first.points[:n])
    np.testing.assert_array_equal(slow.path.curvature[:n], first.curvature[:n])
    assert slow.path.length == pytest.approx(PATH_GROWTH * first.length, abs=0.02)
    # the growth stops at the cap, and the path then ends the episode
    old = task.MAX_PATH_LENGTH
    try:
        import gimball_env.tracking as envmod  # the task's path memory lives there

        envmod.MAX_PATH_LENGTH = 30.0
        capped = GimBallEnv(path="random", max_curvature=0.01, max_path_error=1e3, reset_noise_scale=0.0)
        capped.reset(seed=0)
        for _ in range(2000):
            obs, r, term, trunc, info = capped.step(np.array([0.6, 0.0]))
            if term:
                break
        assert term and capped.path.length == pytest.approx(30.0, abs=0.02)
        assert info["progress"] >= 30.0 - 2.0 - 0.1
    finally:
        envmod.MAX_PATH_LENGTH = old
    with pytest.raises(ValueError, match="max_episode_seconds.*cap"):
        GimBallEnv(max_episode_seconds=600.0)


def test_unknown_env_kwarg_is_named_with_a_suggestion():
    with pytest.raises(TypeError, match="'frictoin'.*did you mean 'friction'"):
        check_env_kwargs({"frictoin": 0.1})
    with pytest.raises(ValueError, match="max_episode_steps"):
        check_env_kwargs({"max_episode_steps": 0})


@pytest.mark.parametrize(
    "bad, kind, message",
    [
        (np.ma.array([0.1, 0.2]), TypeError, "action must be a plain array of 2 real numbers, got a masked array"),
        ("0.1 0.2", TypeError, "action must be 2 real numbers, got str"),
        (b"ab", TypeError, "action must be 2 real numbers, got bytes"),
        ([0.1, "x"], TypeError, r"action must be 2 real numbers, got dtype <U32 \(\[0.1, 'x'\]\)"),
        ([0.1, None], TypeError, r"action must be 2 real numbers, got \[0.1, None\]"),
        ([10**400, 0], ValueError, r"action must be finite, got \[1000+\.\.\."),  # the description is cut short
        (
            np.array([True, False]),
            TypeError,
            r"action must be 2 real numbers, got dtype bool \(array\(\[ True, False\]\)\)",
        ),
        ([True, 0.5], TypeError, r"action must be 2 real numbers, not booleans, got \[True, 0.5\]"),
        (
            [[0.1, 0.2], 0.3],
            ValueError,
            r"action must be 2 finite real numbers, got \[\[0.1, 0.2\], 0.3\] \(setting an "
            r"array element with a sequence.*\)",
        ),
        ([0.1, 0.2, 0.3], ValueError, r"action must have shape \(2,\), got \(3,\)"),
        (np.array([np.nan, 0.0]), ValueError, r"action must be finite, got array\(\[nan,  0\.\]\)"),
        ([0.0, math.inf], ValueError, r"action must be finite, got \[0.0, inf\]"),
    ],
)
def test_each_bad_action_gets_its_own_message(bad, kind, message):
    """The whole message, naming what was given (re.fullmatch, not a substring)."""
    env = GimBallEnv()
    env.reset(seed=0)
    with pytest.raises(kind) as e:
        env.step(bad)
    assert re.fullmatch(message, str(e.value), flags=re.S), str(e.value)


@pytest.mark.parametrize(
    "action",
    [
        [0.4, -0.3],
        (0.4, -0.3),
        np.array([0.4, -0.3], np.float32),
        [0.4, -0.3],
        np.array([0.4, -0.3]),
        [np.float64(0.4), -0.3],
    ],
)
def test_any_form_of_two_real_numbers_acts_like_the_float_array(action):
    """Lists, tuples, float32 and float64 arrays: the same step as the documented float
    array (float32 rounding of 0.4 and -0.3 aside, 1e-7)."""
    ref, env = GimBallEnv(), GimBallEnv()
    ref.reset(seed=2)
    env.reset(seed=2)
    o_ref = ref.step(np.array([0.4, -0.3]))[0]
    o = env.step(action)[0]
    np.testing.assert_allclose(o, o_ref, rtol=0, atol=1e-6)
    np.testing.assert_allclose(env.data.ctrl, [0.4, -0.3], atol=1e-7)
    ints = GimBallEnv()
    ints.reset(seed=2)
    ints.step([1, 0])  # integers are real numbers too
    np.testing.assert_array_equal(ints.data.ctrl, [1.0, 0.0])
    ints.step([2**64, -3])  # even beyond int64 (an object array): clipped like any number
    np.testing.assert_array_equal(ints.data.ctrl, [1.0, -1.0])


def test_a_path_that_starts_at_the_cap_does_not_grow(monkeypatch):
    """A cap below the start length: the path starts at the cap (MAX_PATH_LENGTH) and is
    not extended; the episode ends where it runs out."""
    import gimball_env.tracking as core

    monkeypatch.setattr(core, "MAX_PATH_LENGTH", 10.0)
    env = GimBallEnv(path="circle", path_radius=50.0)
    env.reset(seed=0)
    assert env.path.length == pytest.approx(10.0, abs=0.02) and env._path_grows is False
