"""Each reward term against its formula, on states where it is far from zero.

The env builds its reward as the sum of ``info["reward_<term>"]``, so a test that
only compares the reward with that sum cannot fail on a wrong term. Here every
term is recomputed from the documented formula (the env docstring's Rewards
table) out of the measured quantities in ``info`` and the action, and each
weight is checked to scale its own term and nothing else.
"""

import math

import numpy as np
import pytest

from gimball_env.env import OBS_NAMES, REWARD_TERMS, GimBallEnv

WEIGHTS = {
    "cross_track": "cross_track_weight",
    "heading": "heading_weight",
    "progress": "progress_weight",
    "slip": "slip_weight",
    "spin": "spin_weight",
    "ctrl": "ctrl_cost_weight",
}
# the additive form's terms (v0-v2); "lag" and "termination" are 0 there at their default weights,
# and the v3 form's terms are tests/test_reward_v3.py's
ADDITIVE = tuple(WEIGHTS)


def _rollout(seed=3, steps=120, **kwargs):
    """A lively episode: a sinusoidal drive and tilt on a low-friction circle, so that the
    robot drifts off the path, turns against it and slides (every term well away from 0)."""
    env = GimBallEnv(path="circle", path_radius=3.0, friction=0.05, reset_noise_scale=0.05, **kwargs)
    env.reset(seed=seed)
    out = []
    for i in range(steps):
        a = np.array([0.9 * math.sin(0.11 * i) + 0.3, 0.8 * math.sin(0.07 * i + 1.0)])
        obs, r, term, trunc, info = env.step(a)
        out.append((a, r, info))
        if term or trunc:
            break
    return env, out


def test_each_term_is_its_formula():
    env, steps = _rollout()
    assert REWARD_TERMS[: len(ADDITIVE)] == ADDITIVE
    w = {t: getattr(env, "_weights")[t] for t in REWARD_TERMS}
    scale, v_t = env.tracking_scale, env.target_speed
    seen = {t: 0.0 for t in ADDITIVE}
    for a, r, info in steps:
        a = np.clip(a, -1, 1)
        expect = {
            "cross_track": w["cross_track"] * math.exp(-((info["cross_track_error"] / scale) ** 2)),
            "heading": w["heading"] * math.cos(info["heading_error"]),
            "progress": w["progress"] * min(1.0, max(-1.0, 1.0 - abs(info["path_speed"] - v_t) / v_t)),
            "slip": -w["slip"] * info["slip_speed"],
            "spin": -w["spin"] * abs(info["spin_slip"]),
            "ctrl": -w["ctrl"] * float(a @ a),
            "lag": 0.0,  # (weights 0 by default)
            "termination": 0.0,
        }
        for t in REWARD_TERMS:
            # rel 1e-12: the same double arithmetic in another order
            assert info[f"reward_{t}"] == pytest.approx(expect[t], rel=1e-12, abs=1e-15), t
            if t in seen:
                seen[t] = max(seen[t], abs(expect[t]))
        assert r == pytest.approx(sum(expect.values()), rel=1e-12, abs=1e-12)
    # the episode exercised every term: each reached a tenth of its weight's scale at least
    # (slip: 1 mm/s, spin: 0.1 rad/s, ctrl: a command of 0.3)
    floor = {"cross_track": 0.1, "heading": 0.05, "progress": 0.1, "slip": 0.01, "spin": 0.005, "ctrl": 0.002}
    for t in ADDITIVE:
        assert seen[t] > floor[t], (t, seen[t])
    # and the cross-track term was not always at its peak: the robot was off the path
    assert min(info["reward_cross_track"] for _, _, info in steps) < 0.9 * w["cross_track"]


@pytest.mark.parametrize("term", ADDITIVE)
def test_doubling_a_weight_doubles_its_term_and_nothing_else(term):
    base_env, base = _rollout(steps=60)
    kw = {WEIGHTS[term]: 2 * base_env._weights[term]}
    _, doubled = _rollout(steps=60, **kw)
    assert len(doubled) == len(base)
    for (_, r0, i0), (_, r1, i1) in zip(base, doubled):
        for t in REWARD_TERMS:
            factor = 2.0 if t == term else 1.0  # the weights do not change the physics: same states
            assert i1[f"reward_{t}"] == pytest.approx(factor * i0[f"reward_{t}"], rel=1e-12, abs=1e-15), t
        assert r1 - r0 == pytest.approx(i0[f"reward_{term}"], rel=1e-9, abs=1e-12)


def test_progress_pays_most_at_the_target_speed_and_costs_going_backwards():
    """Driving backwards along the path gives a negative progress term; forwards near the
    target speed gives nearly the full weight."""
    env = GimBallEnv(path="circle", path_radius=50.0, reset_noise_scale=0.0)
    env.reset(seed=0)
    back = [env.step(np.array([-0.4, 0.0]))[4] for _ in range(60)]
    assert back[-1]["path_speed"] < -0.2 and back[-1]["reward_progress"] < -0.3
    env.reset(seed=0)
    u = env.target_speed / (env.robot.radius * env.robot.drive_no_load_speed)  # the command for v_t on the flat
    fwd = [env.step(np.array([u, 0.0]))[4] for _ in range(120)]
    assert abs(fwd[-1]["path_speed"] - env.target_speed) < 0.1 * env.target_speed
    assert fwd[-1]["reward_progress"] > 0.9 * env._weights["progress"]


# -- termination: each condition fires exactly where its limit is crossed ---------------------

SWING = 8  # obs index of pendulum_swing (env.OBS_NAMES)


def _trace(limit_kwargs, steps=60, side=1.0):
    env = GimBallEnv(path="circle", path_radius=3.0, friction=0.05, reset_noise_scale=0.05, **limit_kwargs)
    obs, _ = env.reset(seed=3)
    out = []
    for i in range(steps):
        a = side * np.array([0.9 * math.sin(0.11 * i) + 0.3, 0.8 * math.sin(0.07 * i + 1.0)])
        obs, r, term, trunc, info = env.step(a)
        out.append((term, abs(info["lean"]), abs(obs[SWING]), abs(info["cross_track_error"])))
        if term:
            break
    return out


LOOSE = {"max_lean": 1.5, "max_swing": 3.1, "max_path_error": 100.0}


@pytest.mark.parametrize("side", [1.0, -1.0], ids=["as is", "mirrored"])
@pytest.mark.parametrize("limit, column", [("max_lean", 1), ("max_swing", 2), ("max_path_error", 3)])
def test_termination_fires_exactly_past_its_limit(limit, column, side):
    """With the limit set below the largest value an episode reaches, the episode ends at the
    first step whose value exceeds it, and not a step earlier; a hair above that value, later.
    The mirrored commands (drive and tilt negated) swing and lean the other way: the limits
    bound the magnitude."""
    free = _trace(LOOSE, side=side)
    assert not any(t for t, *_ in free)
    values = [row[column] for row in free]
    peak = max(values)
    assert peak > 0.05  # the episode does lean, swing and leave the path
    cut = 0.8 * peak
    first = next(i for i, v in enumerate(values) if v > cut)
    ended = _trace({**LOOSE, limit: cut}, side=side)
    assert len(ended) == first + 1 and ended[-1][0]
    # the same limit a hair above that step's value: that step no longer ends it
    later = _trace({**LOOSE, limit: values[first] * (1 + 1e-9)}, side=side)
    assert len(later) > first + 1


@pytest.mark.parametrize("seconds, steps", [(2.0, 40), (2.01, 41), (0.05, 1)])
def test_max_episode_seconds_truncates_at_the_first_step_at_or_past_it(seconds, steps):
    """dt = 0.05 s: 2 s is 40 steps exactly, 2.01 s needs a 41st, 0.05 s one step.
    Truncated (a time limit), not terminated; the robot stands still meanwhile, so
    nothing else can end the episode."""
    import gymnasium as gym

    env = gym.make("GimBall-v0", path="circle", max_episode_seconds=seconds)
    env.reset(seed=0)
    for i in range(1, 100):
        _, _, term, trunc, _ = env.step(np.zeros(2))
        if term or trunc:
            break
    assert (i, term, trunc) == (steps, False, True)
    env.reset(seed=1)  # and again after a reset: the count starts anew
    n = 1
    while not any(env.step(np.zeros(2))[2:4]):
        n += 1
    assert n == steps


def test_a_time_limit_shorter_than_max_episode_seconds_is_refused():
    """The registered TimeLimit (600 steps = 30 s) would end a 60 s episode at 30 s:
    the CLIs' check refuses the combination, naming the steps it needs."""
    from gimball_env.task import check_env_kwargs

    with pytest.raises(ValueError, match="max_episode_steps=1200"):
        check_env_kwargs({"max_episode_seconds": 60.0})
    check_env_kwargs({"max_episode_seconds": 60.0, "max_episode_steps": 1200})
    check_env_kwargs({"max_episode_seconds": 30.0})  # exactly 600 steps


@pytest.mark.parametrize("beyond", [0.03, -0.03])
def test_path_end_terminates_two_metres_before_the_last_sample(beyond):
    """A fixed-length path (max_episode_seconds) ends the episode once the closest
    point is within the preview's 2 m of its end, so the preview never runs off it.
    The robot is placed by hand on the path 2 m +- 3 cm before the end (3 cm is
    three 1 cm samples: the ball rolls < 1 mm in the step from rest)."""
    env = GimBallEnv(path="circle", max_episode_seconds=5.0, reset_noise_scale=0.0)
    env.reset(seed=0)
    p = env.path
    j = int(np.searchsorted(p.s, p.length - 2.0 + beyond))
    env.data.qpos[:2] = p.points[j]
    env._hint = j  # the closest-point search starts near the robot, as it would have got there
    obs, _, term, trunc, info = env.step(np.zeros(2))
    assert info["progress"] == pytest.approx(p.s[j], abs=2e-3)
    assert term is (beyond > 0) and not trunc
    if beyond > 0:  # the 2 m preview has reached the end: it shows the last sample (robot heading +x)
        o = dict(zip(OBS_NAMES, obs))
        x, y = env.data.qpos[0], env.data.qpos[1]
        assert (o["preview_x_2m"], o["preview_y_2m"]) == (
            pytest.approx(p.xs[-1] - x, abs=1e-6),
            pytest.approx(p.ys[-1] - y, abs=1e-6),
        )


def test_reset_draws_noise_within_its_scale_and_observes_the_state_it_set():
    """reset_model: position, yaw, both hinges and every velocity get uniform noise of
    +-reset_noise_scale; the returned observation is that state's (the path starts at
    the origin heading +x, so cross-track = y and heading error = -yaw to first order)."""
    from gimball_env.env import OBS_NAMES

    env = GimBallEnv(path="circle", path_radius=50.0, reset_noise_scale=0.05)
    seen = []
    for seed in range(30):
        obs, _ = env.reset(seed=seed)
        q, v = env.data.qpos, env.data.qvel
        yaw = 2 * math.atan2(q[6], q[3])
        assert abs(q[0]) <= 0.05 and abs(q[1]) <= 0.05 and abs(yaw) <= 0.05 + 1e-12
        assert q[4] == q[5] == 0.0 and math.hypot(q[3], q[6]) == pytest.approx(1.0, abs=1e-12)  # a pure yaw
        assert np.all(np.abs(v) <= 0.05) and abs(q[env._qd]) <= 0.05 and abs(q[env._qt]) <= 0.05
        o = dict(zip(OBS_NAMES, obs))
        # 50 m circle: its bend over 5 cm moves the path by < 3e-5 m
        assert o["cross_track_error"] == pytest.approx(q[1], abs=1e-4)
        assert math.atan2(o["sin_heading_error"], o["cos_heading_error"]) == pytest.approx(-yaw, abs=2e-3)
        assert o["previous_drive"] == o["previous_tilt"] == 0.0
        seen.append((q[0], q[1], yaw, q[env._qd], q[env._qt], v[0]))
    seen = np.array(seen)
    # uniform on +-0.05: 30 draws spread over most of it in every coordinate
    assert np.all(seen.max(axis=0) > 0.03) and np.all(seen.min(axis=0) < -0.03)
    calm = GimBallEnv(path="circle", reset_noise_scale=0.0)
    calm.reset(seed=0)
    np.testing.assert_array_equal(calm.data.qpos, calm.init_qpos)
    np.testing.assert_array_equal(calm.data.qvel, 0.0)


def test_friction_range_is_drawn_log_uniformly():
    """mu ~ exp(U(log lo, log hi)): over 200 resets on (0.05, 1) the mean of log mu is
    log(0.05) / 2 = -1.50, with a sampling error of 0.87 / sqrt(200) = 0.061 (the
    standard deviation of a uniform on a width of 3.0, over sqrt(n)); 0.18 is 3 of
    those, while a uniform draw of mu itself would give -0.84 (11 away)."""
    env = GimBallEnv(friction=(0.05, 1.0), path="circle")
    mus = [env.reset(seed=s)[1]["friction"] for s in range(200)]
    assert min(mus) >= 0.05 and max(mus) <= 1.0
    assert np.mean(np.log(mus)) == pytest.approx(0.5 * math.log(0.05), abs=0.18)


@pytest.mark.parametrize("side", [1.0, -1.0], ids=["as is", "mirrored"])
@pytest.mark.parametrize("limit, column", [("max_lean", 1), ("max_swing", 2), ("max_path_error", 3)])
def test_a_value_exactly_at_its_limit_does_not_end_the_episode(limit, column, side):
    """The limits are strict ("farther than", "|lean| > max_lean"): with the limit set to
    exactly the value a step reaches, that step does not end the episode."""
    free = _trace(LOOSE, side=side)
    values = [row[column] for row in free]
    first = next(i for i, v in enumerate(values) if v > 0.8 * max(values))
    at = _trace({**LOOSE, limit: values[first]}, side=side)
    assert len(at) > first + 1 and not at[first][0]


def test_progress_reward_clips_at_minus_one_going_backwards_fast():
    from gimball_env.env import progress_reward

    assert progress_reward(-0.5, 0.5) == -1.0  # 1 - 1.0 / 0.5 = -1: at the clip
    assert progress_reward(-1.0, 0.5) == -1.0  # 1 - 1.5 / 0.5 = -2: clipped to -1
    assert progress_reward(0.25, 0.5) == 0.5 and progress_reward(0.75, 0.5) == 0.5


def test_actions_are_clipped_to_the_box_on_both_sides():
    a, b = GimBallEnv(), GimBallEnv()
    a.reset(seed=5)
    b.reset(seed=5)
    oa = a.step(np.array([-3.0, 7.0]))[0]
    ob = b.step(np.array([-1.0, 1.0]))[0]
    np.testing.assert_array_equal(oa, ob)
    np.testing.assert_array_equal(a.data.ctrl, [-1.0, 1.0])


def test_an_unstable_step_truncates_with_zero_reward_and_the_last_finite_observation():
    env = GimBallEnv()
    env.reset(seed=0)
    obs, *_ = env.step(np.array([0.3, 0.1]))
    env.data.qvel[3:6] = 1e12  # an absurd spin: MuJoCo flags bad acceleration
    obs2, r, term, trunc, info = env.step(np.zeros(2))
    assert info == {"sim_unstable": True} and r == 0.0 and trunc and not term
    np.testing.assert_array_equal(obs2, obs)


def test_the_target_marker_follows_the_closest_path_point():
    env = GimBallEnv(path="circle")
    env.reset(seed=0)
    mocap = env.model.body_mocapid[env.model.body("target").id]
    for _ in range(30):
        _, _, _, _, info = env.step(np.array([0.5, 0.2]))
    i = env._hint
    np.testing.assert_array_equal(env.data.mocap_pos[mocap, :2], env.path.points[i])
    assert info["path_curvature"] == env.path.curvature[i]


def test_human_mode_renders_every_step(monkeypatch):
    """render_mode='human' draws each step (Gymnasium's convention); the window itself is
    tested in a subprocess (tests/test_env.py), here the call is counted."""
    env = GimBallEnv()
    env.reset(seed=0)
    calls = []
    monkeypatch.setattr(env, "render", lambda: calls.append(1))
    env.render_mode = "human"
    for _ in range(3):
        env.step(np.zeros(2))
    assert len(calls) == 3
    env.render_mode = None
    env.step(np.zeros(2))
    assert len(calls) == 3


def test_the_closest_point_is_found_however_far_one_step_goes():
    """With dt = 0.5 s (frame_skip 250) the ball rolls ~0.62 m per step at drive 0.7, more
    than the default search window of 40 samples (0.4 m): the window grows with the step
    (2 x top speed x dt), so on a 10 m circle (the ball runs straight, off it) progress
    and cross-track stay the closed-form ones, to 1 cm (measured 0.6 mm; a fixed
    40-sample window lags and is 6 and 5 cm off after 8 steps)."""
    r = 10.0
    env = GimBallEnv(path="circle", path_radius=r, frame_skip=250, reset_noise_scale=0.0, max_path_error=50.0)
    env.reset(seed=0)
    for _ in range(8):
        _, _, term, _, info = env.step(np.array([0.7, 0.0]))
        assert not term
    x, y = env.data.qpos[0], env.data.qpos[1]
    assert info["progress"] > 3.0  # it did go far
    assert info["progress"] == pytest.approx(r * math.atan2(x, r - y), abs=0.01)
    assert info["cross_track_error"] == pytest.approx(r - math.hypot(x, y - r), abs=0.01)


def test_a_sequence_of_contact_models_alone_is_drawn_per_episode():
    """contact_model=("point", "patch") with one mu: the model is drawn each episode (both
    appear over 12 seeds), MuJoCo's pair follows it (condim 3 / 4), mu stays as given."""
    env = GimBallEnv(contact_model=("point", "patch"), friction=0.3, path="circle")
    seen = set()
    for seed in range(12):
        _, info = env.reset(seed=seed)
        seen.add(info["contact_model"])
        assert env.model.pair_dim[0] == (3 if info["contact_model"] == "point" else 4)
        assert info["friction"] == 0.3 == env.model.pair_friction[0, 0]
    assert seen == {"point", "patch"}


def _episode_return(env_id: str, seed: int, scale: float | None) -> float:
    """One whole episode's return on μ = 0.3, point contact: the model-based controller at
    ``scale`` times the profile, or standing still (None)."""
    import gymnasium as gym

    from agents.model_based import ModelBasedController

    env = gym.make(env_id, friction=0.3, contact_model="point")
    obs, _ = env.reset(seed=seed)
    u = env.unwrapped
    policy = None if scale is None else ModelBasedController(speed_scale=scale)
    if policy is not None:
        policy.reset(u)
    total, done = 0.0, False
    while not done:
        obs, r, term, trunc, _ = env.step(np.zeros(2, np.float32) if policy is None else policy(obs, u))
        total, done = total + r, term or trunc
    return total


@pytest.mark.parametrize("seed", [3, pytest.param(4, marks=pytest.mark.slow)])  # (the second path in the slow tier)
def test_v2_pays_the_oracle_above_standing_still_and_creeping_where_v1_pays_standing_still(seed):
    """Under the robot the from-rest profile is 0 at the path's start, so on v1 a robot that
    never moves is paid the whole progress term (1491-1499 of 1500 measured on seeds 3-5,
    above the oracle's 1427-1479): the v1 PPO runs learnt to stand still. v2 pays the speed of
    the profile's reference point at the episode's time instead: standing still earns the
    tracking and heading terms only (923-924 measured), creeping at 0.6x the profile less than
    the oracle (1187-1245 against 1427-1478). Margins of 100 are far above the spread of
    these returns across seeds (about 50)."""
    still_v1, oracle_v1 = _episode_return("GimBallFast-v1", seed, None), _episode_return("GimBallFast-v1", seed, 1.0)
    assert still_v1 > oracle_v1  # the defect v2 removes
    still, creep, oracle = (_episode_return("GimBallFast-v2", seed, s) for s in (None, 0.6, 1.0))
    assert oracle > creep + 100 and oracle > still + 400
