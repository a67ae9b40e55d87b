"""The batched envs (gimball_env.vector, gimball_env.sb3) against N single GimBall-v0 envs.

The references are independent implementations of the vector conventions:
Gymnasium's ``SyncVectorEnv`` (next-step autoreset, info arrays with ``_key``
masks) and SB3's ``DummyVecEnv`` (same-step reset, ``terminal_observation``),
each over ``gym.make("GimBall-v0")`` envs, which step MuJoCo's ``mj_step`` on
their own ``MjData``.  The batched envs step ``mujoco.batch``.  No tolerance:
the same model values, the same ``mj_step`` and the same task code give the
same bits, so any difference is a bug (a wrong seed order, a contact row not
switched, an autoreset off by one step, a stale task state).
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import gimball_env
from gimball_env.scoring import INFO_FIELDS
from gimball_env.sb3 import GimBallVecEnv
from gimball_env.vector import GimBallVectorEnv

N = 5
# kwargs that make episodes end often (off the path within a few seconds of random
# driving, or the 60-step limit), so that every comparison crosses several autoresets
SHORT = dict(max_path_error=0.3)
CASES = {
    "point": dict(SHORT),
    "patch": dict(SHORT, contact_model="patch", friction=0.3),
    "mixed": dict(SHORT, contact_model=("point", "patch")),
    "friction_range": dict(SHORT, friction=(0.05, 1.0), observe_friction=True),
    "mixed_range_figure8": dict(SHORT, contact_model=("patch", "point"), friction=(0.1, 0.6), path="figure8"),
    # friction zones where the robots start and drive (switching mid-step), and random ones
    "zones": dict(
        SHORT,
        contact_model=("point", "patch"),
        friction_zones=[(0.0, 0.0, 0.15, 0.03), (0.3, 0.1, 0.3, 0.06)],
        observe_friction=True,
    ),
    "ice": dict(SHORT, contact_model=("point", "patch"), friction=(0.05, 1.0), friction_zones="random"),
    # the v2 reward (the schedule's speed), a latency drawn per episode, the sensor noise and pushes
    "schedule_latency": dict(
        SHORT, friction=(0.05, 1.0), reward_speed="schedule", action_latency=(0, 3), observation_noise=1.0, pushes=1.0
    ),
    # the v3 reward (progress the one income, the lag, the early end's charge) on the ice task's floors
    "v3_ice": dict(
        SHORT,
        **gimball_env.V3_REWARD,
        contact_model=("point", "patch"),
        friction=(0.05, 1.0),
        friction_zones="random",
        target_speed=1.0,
    ),
}


def _actions(steps: int, n: int = N, seed: int = 0):
    """Lively random commands: full drive and tilt swings, held for 5 steps each."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(-1.0, 1.0, (steps // 5 + 1, n, 2))
    return np.repeat(a, 5, axis=0)[:steps]


# rl_zoo3 (imported by other tests) patches Gymnasium's TimeLimit to add this key to
# the single envs' infos; it is the wrapper's, not the env's
_WRAPPER_KEYS = ("TimeLimit.truncated",)


@pytest.fixture(autouse=True)
def _gymnasiums_own_time_limit(monkeypatch):
    """The references use Gymnasium's TimeLimit. Importing rl_zoo3 (other tests do) replaces
    it process-wide by one that reports an episode ending by termination on its last step
    as not truncated; the batched envs follow Gymnasium (truncated whenever the limit is hit)."""
    own = next(c for c in gym.wrappers.TimeLimit.__mro__ if c.__module__ == "gymnasium.wrappers.common")
    monkeypatch.setattr(gym.wrappers, "TimeLimit", own)  # what gym.make wraps with


def _assert_info_equal(ours: dict, ref: dict, where: str):
    for key, value in ref.items():
        if key.startswith("_") or key in _WRAPPER_KEYS:
            continue
        mask = ref["_" + key]
        assert key in ours, f"{where}: info lacks {key!r}"
        np.testing.assert_array_equal(ours["_" + key], mask, err_msg=f"{where}: mask of {key!r}")
        np.testing.assert_array_equal(ours[key][mask], value[mask], err_msg=f"{where}: info[{key!r}]")
    for key in ours:  # nothing present that the reference lacks
        if not key.startswith("_") and ours["_" + key].any():
            assert key in ref and np.array_equal(ours["_" + key], ref["_" + key]), f"{where}: extra info {key!r}"


# the point and v3 cases in the fast tier, the others (1.5-3 s each) in the slow one (docs/testing.md)
@pytest.mark.parametrize(
    "case", [c if c in ("point", "v3_ice") else pytest.param(c, marks=pytest.mark.slow) for c in sorted(CASES)]
)
def test_gymnasium_vector_env_equals_sync_vector_env_of_single_envs(case):
    kwargs = CASES[case]
    ours = gym.make_vec(
        "GimBall-v0", num_envs=N, vectorization_mode="vector_entry_point", max_episode_steps=60, nthread=2, **kwargs
    )
    ref = gym.make_vec("GimBall-v0", num_envs=N, vectorization_mode="sync", max_episode_steps=60, **kwargs)
    assert isinstance(ours.unwrapped, GimBallVectorEnv)
    o1, i1 = ours.reset(seed=11)
    o2, i2 = ref.reset(seed=11)
    np.testing.assert_array_equal(o1, o2)
    _assert_info_equal(i1, i2, "reset")
    ends = 0
    zones_seen = set()
    for t, a in enumerate(_actions(240)):
        o1, r1, te1, tr1, i1 = ours.step(a)
        o2, r2, te2, tr2, i2 = ref.step(a)
        where = f"{case}, step {t}"
        np.testing.assert_array_equal(o1, o2, err_msg=where)
        np.testing.assert_array_equal(r1, r2, err_msg=where)
        np.testing.assert_array_equal(te1, te2, err_msg=where)
        np.testing.assert_array_equal(tr1, tr2, err_msg=where)
        _assert_info_equal(i1, i2, where)
        ends += int(te1.sum() + tr1.sum())
        zones_seen |= set(i1["friction_zone"][i1["_friction_zone"]].tolist())
    # the comparison crossed both kinds of episode end in several envs
    assert ends >= 2 * N, ends
    if case == "zones":  # and the robots rolled on and off both zones
        assert zones_seen == {-1, 0, 1}, zones_seen
    if "friction" in kwargs and isinstance(kwargs["friction"], tuple):
        assert len(set(np.round(o1[:, -1], 12))) > 1  # (observe_friction: the envs drew different floors)
    ours.close()
    ref.close()


def test_both_kinds_of_end_occur_in_the_comparison():
    """The comparison above is only as good as the events it crosses: with these kwargs a
    run of 240 steps has terminations (off the path) and truncations (the 60-step limit)."""
    env = gym.make_vec(
        "GimBall-v0", num_envs=N, vectorization_mode="vector_entry_point", max_episode_steps=60, **CASES["point"]
    )
    env.reset(seed=11)
    te_n = tr_n = 0
    for a in _actions(240):
        _, _, te, tr, _ = env.step(a)
        te_n, tr_n = te_n + int(te.sum()), tr_n + int(tr.sum())
    assert te_n >= 3 and tr_n >= 3, (te_n, tr_n)


@pytest.mark.parametrize("case", ["point", "mixed_range_figure8"])
def test_sb3_vec_env_equals_dummy_vec_env_of_single_envs(case):
    from stable_baselines3.common.vec_env import DummyVecEnv

    kwargs = CASES[case]
    ours = GimBallVecEnv(N, nthread=2, max_episode_steps=60, **kwargs)
    ref = DummyVecEnv([lambda: gym.make("GimBall-v0", max_episode_steps=60, **kwargs) for _ in range(N)])
    ours.seed(5)
    ref.seed(5)
    np.testing.assert_array_equal(ours.reset(), ref.reset())
    assert ours.reset_infos == ref.reset_infos
    dones_seen = 0
    for t, a in enumerate(_actions(200, seed=1)):
        o1, r1, d1, i1 = ours.step(a)
        o2, r2, d2, i2 = ref.step(a)
        np.testing.assert_array_equal(o1, o2, err_msg=f"step {t}")
        np.testing.assert_array_equal(r1, r2, err_msg=f"step {t}")
        assert r1.dtype == r2.dtype == np.float32
        np.testing.assert_array_equal(d1, d2, err_msg=f"step {t}")
        for k in range(N):
            a_info, b_info = dict(i1[k]), dict(i2[k])
            if "terminal_observation" in b_info:
                np.testing.assert_array_equal(a_info.pop("terminal_observation"), b_info.pop("terminal_observation"))
            assert a_info == b_info, f"step {t}, env {k}"
        assert ours.reset_infos == ref.reset_infos
        dones_seen += int(d1.sum())
    assert dones_seen >= N


def test_an_unstable_simulation_truncates_that_env_only_and_is_reset():
    """One simulation forced unstable (an absurd spin, which makes MuJoCo reset its data
    mid-step): that env is truncated with sim_unstable, reward 0 and its last finite
    observation; the others step exactly as in an unperturbed twin; the next step resets it."""
    kw = dict(num_envs=3, vectorization_mode="vector_entry_point", nthread=2)
    env, twin = gym.make_vec("GimBall-v0", **kw), gym.make_vec("GimBall-v0", **kw)
    env.reset(seed=0)
    twin.reset(seed=0)
    a = np.full((3, 2), 0.3)
    for _ in range(5):
        last, *_ = env.step(a)
        twin.step(a)
    env.unwrapped.engine._qvel[1, 3:6] = 1e12
    obs, r, te, tr, info = env.step(a)
    o2, r2, te2, tr2, _ = twin.step(a)
    np.testing.assert_array_equal(info["sim_unstable"], [False, True, False])
    assert tr[1] and not te[1] and r[1] == 0.0
    np.testing.assert_array_equal(obs[1], last[1])
    assert not info["_slip_speed"][1] and info["_slip_speed"][[0, 2]].all()
    for i in (0, 2):
        np.testing.assert_array_equal(obs[i], o2[i])
        assert r[i] == r2[i] and tr[i] == tr2[i]
    obs, r, te, tr, info = env.step(a)  # env 1 starts a new episode; the others go on
    o2, r2, *_ = twin.step(a)
    assert np.isfinite(obs).all() and r[1] == 0.0 and not tr[1] and info["_path"][1]
    np.testing.assert_array_equal(obs[[0, 2]], o2[[0, 2]])
    # the others' task state (path progress, reference cursor, lag potential) was kept through the
    # unstable step: their rewards, which read the progress made since it, are the twin's
    np.testing.assert_array_equal(r[[0, 2]], r2[[0, 2]])
    obs, r, te, tr, info = env.step(a)
    o2, r2, *_ = twin.step(a)
    assert not info["sim_unstable"].any() and np.isfinite(obs).all()
    np.testing.assert_array_equal(r[[0, 2]], r2[[0, 2]])


def test_the_sb3_vec_env_resets_an_unstable_env_in_the_same_step():
    env = GimBallVecEnv(2, nthread=1)
    env.seed(0)
    env.reset()
    env.step(np.zeros((2, 2)))
    env.engine._qvel[0, 3:6] = 1e12
    obs, r, done, infos = env.step(np.zeros((2, 2)))
    assert done.tolist() == [True, False] and infos[0]["sim_unstable"] is True
    assert infos[0]["TimeLimit.truncated"] is True and np.isfinite(infos[0]["terminal_observation"]).all()
    assert np.isfinite(obs).all() and set(infos[1]) == {*INFO_FIELDS, "TimeLimit.truncated"}


def test_reset_seeds_each_env_as_gymnasium_does():
    env = GimBallVectorEnv(3)
    o_int, _ = env.reset(seed=4)
    o_list, _ = env.reset(seed=[4, 5, 6])
    np.testing.assert_array_equal(o_int, o_list)
    single = gym.make("GimBall-v0")
    np.testing.assert_array_equal(o_int[2], single.reset(seed=6)[0])
    o_none, _ = env.reset()  # unseeded: each env's generator goes on
    assert not np.array_equal(o_none, o_int)
    with pytest.raises(ValueError, match="one per env"):
        env.reset(seed=[1, 2])
    with pytest.raises(TypeError, match="seed"):
        env.reset(seed=1.5)
    with pytest.raises(ValueError, match="options"):
        env.reset(seed=0, options={"reset_mask": [True] * 3})


@pytest.mark.parametrize(
    "bad, exc, match",
    [
        (dict(num_envs=0), ValueError, "num_envs"),
        (dict(num_envs=-2), ValueError, "num_envs"),
        (dict(num_envs=2.0), TypeError, "num_envs must be an integer"),
        (dict(num_envs=True), TypeError, "num_envs must be an integer"),
        (dict(nthread=-1), ValueError, "nthread"),
        (dict(nthread=1.5), TypeError, "nthread must be an integer"),
        (dict(max_episode_steps=0), ValueError, "max_episode_steps"),
        (dict(render_mode="human"), ValueError, "render_mode of a batched env"),
        (dict(disable_env_checker=True), TypeError, "gym.make argument"),
    ],
)
def test_bad_batch_arguments_are_refused_naming_them(bad, exc, match):
    kwargs = {"num_envs": 2, **bad}
    with pytest.raises(exc, match=match):
        GimBallVectorEnv(**kwargs)
    with pytest.raises(exc, match=match):
        GimBallVecEnv(**kwargs)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(friction=-0.1),
        dict(friction=(0.5, 0.1)),
        dict(contact_model="ice"),
        dict(frame_skip=0),
        dict(target_speed=9.0),
        dict(tracking_scale="big"),
        dict(robot={"radius": -1.0}),
    ],
)
def test_env_kwargs_are_refused_with_the_single_envs_error(kwargs):
    """One validation (gimball_env.task.TaskParams): the batched env refuses what
    GimBallEnv refuses, with the same exception and message."""
    from gimball_env.env import GimBallEnv

    with pytest.raises((TypeError, ValueError)) as single:
        GimBallEnv(**kwargs)
    with pytest.raises(type(single.value)) as batched:
        gym.make_vec("GimBall-v0", num_envs=2, vectorization_mode="vector_entry_point", **kwargs)
    assert str(batched.value) == str(single.value)
    with pytest.raises(type(single.value)) as sb3:
        GimBallVecEnv(2, **kwargs)
    assert str(sb3.value) == str(single.value)


def test_unknown_kwargs_and_a_too_short_time_limit_are_refused():
    with pytest.raises(TypeError, match="unknown env kwarg 'frictoin' \\(did you mean 'friction'\\?\\)"):
        GimBallVectorEnv(2, frictoin=0.2)
    # 40 s episodes need 800 steps: the default 600-step limit would cut them at 30 s
    with pytest.raises(ValueError, match="max_episode_steps=800"):
        gym.make_vec("GimBall-v0", num_envs=2, vectorization_mode="vector_entry_point", max_episode_seconds=40.0)
    env = GimBallVectorEnv(2, max_episode_seconds=40.0, max_episode_steps=800)
    assert env.engine.tasks.time_limit_steps == 800


def test_bad_actions_are_refused_before_the_batch_steps():
    env = GimBallVectorEnv(2)
    env.reset(seed=0)
    qpos = env.engine._qpos.copy()
    for actions, exc in [
        (np.zeros((3, 2)), ValueError),
        (np.zeros(4), ValueError),
        ([[0, np.nan], [0, 0]], ValueError),
        (np.array([["a", "b"], ["c", "d"]]), TypeError),
    ]:
        with pytest.raises(exc, match="actions"):
            env.step(actions)
    np.testing.assert_array_equal(env.engine._qpos, qpos)
    obs, *_ = env.step(np.array([[5.0, -5.0], [0.0, 0.0]]))  # out of range: clipped, as the single env does
    np.testing.assert_array_equal(obs[0, 24:26], [1.0, -1.0])


def test_time_limit_and_episode_seconds_truncate_as_the_single_env():
    env = GimBallVectorEnv(2, max_episode_steps=None, max_episode_seconds=1.0, max_path_error=5.0)
    env.reset(seed=0)
    for step in range(1, 21):
        _, _, te, tr, _ = env.step(np.zeros((2, 2)))
        assert tr.all() == (step == 20) and not te.any()
    env = GimBallVectorEnv(1, max_episode_steps=7)
    env.reset(seed=0)
    trunc = [env.step(np.zeros((1, 2)))[3][0] for _ in range(8)]
    assert trunc == [False] * 6 + [True, False]  # the 8th step is the autoreset


def test_render_shows_env_0_as_the_single_env_renders_it():
    ours = GimBallVectorEnv(2, render_mode="rgb_array", width=96, height=96, path="circle")
    single = gym.make("GimBall-v0", render_mode="rgb_array", width=96, height=96, path="circle")
    ours.reset(seed=3)
    single.reset(seed=3)
    for _ in range(10):
        ours.step(np.full((2, 2), 0.5))
        single.step(np.full(2, 0.5))
    frame = ours.render()
    assert frame.shape == (96, 96, 3) and frame.std() > 0
    # The single env draws MuJoCo's kinematics of its last mj_step, which are one substep
    # (2 ms) old; the batch recomputes them at the state (mj_forward). At the same kinematics
    # the frames are the same pixels.
    import mujoco

    mujoco.mj_forward(single.unwrapped.model, single.unwrapped.data)
    np.testing.assert_array_equal(frame, single.render())
    ours.close()
    single.close()


def test_unstable_marks_exactly_the_rows_mujoco_reset_or_that_left_sane_values():
    """gimball_env.core.unstable on hand-made rows: the sentinel zeroed (MuJoCo reset the
    data), a NaN or a value beyond 1e10 (mjMAXVAL) in qpos or in qvel alone; 1e10 itself is sane."""
    from gimball_env.core import SENTINEL, unstable

    qpos, qvel, user = np.zeros((7, 9)), np.zeros((7, 8)), np.full((7, 1), SENTINEL)
    user[1] = 0.0
    qpos[2, 4] = np.nan
    qvel[3, 7] = np.inf
    qpos[4, 0] = -1.0001e10
    qvel[5, 2] = 1.0001e10
    qpos[6, 1] = qvel[6, 1] = -1e10  # at the bound: sane
    np.testing.assert_array_equal(unstable(user, qpos, qvel), [False, True, True, True, True, True, False])


def test_the_single_envs_check_is_the_batchs_rule():
    """unstable_one (MuJoCo's mj_checkPos/mj_checkVel, what the single env asks) flags exactly
    the states unstable flags in numpy (what a batch asks): NaN, inf, beyond 1e10 in qpos or
    qvel, a zeroed sentinel; 1e10 itself is sane."""
    import mujoco

    from gimball_env.core import SENTINEL, unstable, unstable_one
    from gimball_env.model import build_model

    m = build_model()
    d = mujoco.MjData(m)
    cases = [
        ("qpos", 4, np.nan),
        ("qvel", 7, np.inf),
        ("qpos", 0, -1.0001e10),
        ("qvel", 2, 1.0001e10),
        ("qpos", 1, -1e10),
        ("qvel", 1, 1e10),
        ("userdata", 0, 0.0),
        (None, 0, 0.0),
    ]
    for field, j, value in cases:
        mujoco.mj_resetData(m, d)
        d.userdata[0] = SENTINEL
        if field is not None:
            getattr(d, field)[j] = value
        want = bool(unstable(d.userdata[None], d.qpos[None], d.qvel[None])[0])
        assert unstable_one(m, d) == want, (field, j, value)
        assert want is (field is not None and abs(value) != 1e10), (field, j, value)


def test_the_kinematics_of_a_batch_are_each_robots_and_mujocos_frame():
    """gimball_env.observables.kinematics on a batch's arrays equals it on each robot's floats bit for
    bit (the single env's and the batch's one definition), and its heading, lean and rates
    match a computation from MuJoCo's own rotation (mju_quat2Mat) and angular velocity, on
    random states with leans up to 80 deg (rel 1e-12: a different but exact formula, rounding
    only; a wrong axis, sign or frame is off by order 1)."""
    import mujoco

    from gimball_env.observables import kinematics

    tasks = GimBallVectorEnv(1).engine.tasks
    idx = (tasks.qd, tasks.vd, tasks.qt, tasks.vt)
    rng = np.random.default_rng(3)
    n = 9
    qpos, qvel = rng.normal(size=(n, 9)), rng.normal(size=(n, 8))
    qpos[:, 3:7] /= np.linalg.norm(qpos[:, 3:7], axis=1, keepdims=True)
    k = kinematics(qpos.T, qvel.T, *idx)
    keys = [key for key in k if key != "w"]
    for i in range(n):
        one = kinematics(qpos[i].tolist(), qvel[i].tolist(), *idx)
        assert [float(one[key]) for key in keys] == [float(k[key][i]) for key in keys], i
        assert [float(x) for x in one["w"]] == [float(x[i]) for x in k["w"]], i
        mat = np.empty(9)
        mujoco.mju_quat2Mat(mat, qpos[i, 3:7])
        rot = mat.reshape(3, 3)
        a, w = rot[:, 1], rot @ qvel[i, 3:6]  # the axle (shell y); w in world
        adot = np.cross(w, a)
        h = math.hypot(a[0], a[1])
        want = {
            "heading": math.atan2(-a[0], a[1]),
            "lean": -math.asin(a[2]),
            "lean_rate": -adot[2] / h,
            "yaw_rate": (a[0] * adot[1] - a[1] * adot[0]) / h**2,
            "rolling_rate": w @ a,
            "spin": w[2],
        }
        for key, value in want.items():
            assert k[key][i] == pytest.approx(value, rel=1e-12, abs=1e-14), (i, key)
    assert np.abs(k["lean"]).max() > 0.8  # the draw covered large leans, where 1 / cos(lean)^2 matters


def test_sb3_reset_options_are_refused_not_ignored():
    env = GimBallVecEnv(2)
    env.set_options({"reset_mask": [True, False]})
    with pytest.raises(ValueError, match="reset options"):
        env.reset()


def test_the_batchs_path_lookups_are_each_paths_own_across_growth_and_resets():
    """PathTable.locate/ahead/advance over 64 robots (the batch's numpy lookups) against each
    robot's Path.locate, its path's lists and SpeedProfile.advance (the single env's), to the bit,
    at random points near and far from each path (windows cut by the path's start and end
    included), as the paths grow and as robots are dealt new episodes (their slots reused or
    moved in the table)."""
    from gimball_env.tracking import (
        PREVIEW_OFFSETS as _PREVIEW_OFFSETS,
        PREVIEW_OFFSETS_ARRAY as _PREVIEW_OFFSETS_ARRAY,
    )

    env = GimBallVectorEnv(64, friction_zones="random", contact_model=("point", "patch"))
    env.reset(seed=1)
    e = env.engine
    tasks, table = e.tasks, e.tasks.tracking.table
    rng = np.random.default_rng(2)
    rows = np.arange(64)
    for round_ in range(6):
        if round_ in (2, 4):  # some robots' paths grow, others are dealt a new episode
            for i in rng.choice(64, 20, replace=False).tolist():
                tasks.tracking.extend_path(i, 0.0)
            e.reset_envs(sorted(rng.choice(64, 10, replace=False).tolist()))
        n = table.length.copy()
        hint = rng.integers(0, n)  # any sample, the first and last ones included
        hint[:4] = [0, 3, n[2] - 1, n[3] - 20]
        base = np.array([tasks.tracking.paths[i].points[h] for i, h in enumerate(hint.tolist())])
        x, y = (base + rng.normal(0.0, [[0.02], [0.3], [3.0], [0.1]][round_ % 4], base.shape)).T
        index, progress, cross, heading, kappa, flat = table.locate(rows, x, y, hint, 15, tasks.tracking.locate_ahead)
        t = rng.uniform(0.0, 40.0, 64)
        cursor = np.array([tasks.tracking.profiles[i].cursor_at(max(0.0, ti - 1.0)) for i, ti in enumerate(t.tolist())])
        c_new, dist = table.advance(rows, cursor, t)
        ahead_x, mu_ahead = table.row(("x", "mu"), table.ahead(rows, index, _PREVIEW_OFFSETS_ARRAY))
        for i in range(64):
            path = tasks.tracking.paths[i]
            pp = path.locate((float(x[i]), float(y[i])), int(hint[i]), ahead=tasks.tracking.locate_ahead)
            assert (int(index[i]), float(progress[i]), float(cross[i]), float(heading[i]), float(kappa[i])) == tuple(
                pp
            ), i
            c, d = tasks.tracking.profiles[i].advance(int(cursor[i]), float(t[i]))
            assert (int(c_new[i]), float(dist[i])) == (c, d), i
            assert float(table.row("speed", flat[i])) == tasks.tracking.profiles[i].speeds[pp.index]
            last = len(path.xs) - 1
            assert ahead_x[i].tolist() == [path.xs[min(pp.index + o, last)] for o in _PREVIEW_OFFSETS], i
            assert mu_ahead[i].tolist() == [
                tasks.tracking.floor_mu[i][min(pp.index + o, last)] for o in _PREVIEW_OFFSETS
            ], i


def test_the_batch_of_an_env_id_is_what_gym_make_gives_one_env_of():
    """GimBallVecEnv.make(env_id, n, **kw): the id's registered kwargs under the user's, the
    TimeLimit gym.make would wrap with (max_episode_steps=None meaning the registered one) and
    gym.make's own wrapper kwargs dropped; its envs equal gym.make's envs of the same seeds."""
    kw = dict(max_episode_steps=None, disable_env_checker=True, friction=0.3)
    venv = GimBallVecEnv.make("GimBallIce-v1", 2, **kw)
    single = gym.make("GimBallIce-v1", **kw)
    assert (
        venv.engine.task == single.unwrapped.task
        and venv.engine.tasks.time_limit_steps == single.spec.max_episode_steps
    )
    short = GimBallVecEnv.make("GimBall-v0", 1, max_episode_steps=7)
    assert short.engine.tasks.time_limit_steps == 7
    venv.seed(3)
    obs = venv.reset()
    o0, _ = single.reset(seed=3)
    np.testing.assert_array_equal(obs[0], o0)
