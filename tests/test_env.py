"""GimBall-v0 against the Gymnasium / SB3 API and its documented behaviour."""

import os
import pickle
import subprocess
import sys

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.envs.mujoco.utils import check_mujoco_reset_state
from gymnasium.utils.env_checker import check_env
from gymnasium.utils.passive_env_checker import env_render_passive_checker

import gimball_env  # noqa: F401  (registers GimBall-v0)
from gimball_env.env import OBS_NAMES, REWARD_TERMS, GimBallEnv


def test_registered_with_time_limit_and_module_prefix():
    env = gym.make("gimball_env:GimBall-v0")
    assert env.spec.max_episode_steps == gimball_env.MAX_EPISODE_STEPS
    assert env.unwrapped.metadata["render_fps"] == round(1 / env.unwrapped.dt) == 20
    assert env.observation_space.shape == (len(OBS_NAMES),)
    assert env.action_space == gym.spaces.Box(-1, 1, (2,), np.float32)


@pytest.mark.parametrize("render_mode", [None, "rgb_array", "depth_array"])
def test_gymnasium_check_env(render_mode):
    """check_env in-process; its render check would also make a 'human' env,
    which needs a window, so that part runs in test_gymnasium_check_env_human_mode."""
    env = gym.make("GimBall-v0", render_mode=render_mode, width=64, height=64)
    check_env(env.unwrapped, skip_render_check=True)
    if render_mode is not None:
        env_render_passive_checker(env.unwrapped)
        env.reset(seed=0)
        frame = env.render()
        assert frame.shape[:2] == (64, 64) and np.isfinite(frame).all()
        assert frame.std() > 0  # the scene, not a blank buffer
    env.close()


HUMAN_CHECK = """
import gymnasium as gym, gimball_env
from gymnasium.utils.env_checker import check_env
from gymnasium.utils.passive_env_checker import env_render_passive_checker
env = gym.make("GimBall-v0", render_mode="human", width=64, height=64)
check_env(env.unwrapped)  # also makes and checks every mode in metadata["render_modes"]
env.close()
print("HUMAN_OK")
"""


def test_gymnasium_check_env_human_mode(on_a_window):
    """'human' opens a window: run it on the display, or under Xvfb when there is none
    (.ci/run installs xvfb).  A subprocess, because GLFW aborts without a display."""
    cmd = on_a_window([sys.executable, "-c", HUMAN_CHECK])
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env={**os.environ, "MUJOCO_GL": "egl"})
    assert "HUMAN_OK" in out.stdout, out.stderr[-2000:]


def test_sb3_check_env():
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    sb3_check_env(gym.make("GimBall-v0").unwrapped, warn=True)


def _rollout(env, seed, n=60):
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    traj = [obs]
    for _ in range(n):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        traj.append(np.concatenate([obs, [r]]))
        if term or trunc:
            break
    return traj


def test_same_seed_same_trajectory_and_different_seeds_differ():
    a = _rollout(gym.make("GimBall-v0"), 3)
    b = _rollout(gym.make("GimBall-v0"), 3)
    c = _rollout(gym.make("GimBall-v0"), 4)
    assert len(a) == len(b)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(a[0], c[0])


def test_reset_state_is_deterministic():
    check_mujoco_reset_state(gym.make("GimBall-v0").unwrapped)


def test_random_paths_differ_between_episodes_and_are_reproducible():
    env = gym.make("GimBall-v0").unwrapped
    env.reset(seed=0)
    p0 = env.path.points.copy()
    env.reset()
    p1 = env.path.points.copy()
    env.reset(seed=0)
    assert not np.allclose(p0[:1000], p1[:1000])
    np.testing.assert_array_equal(p0, env.path.points)
    assert np.abs(env.path.curvature).max() <= env.max_curvature + 1e-6


def test_reward_terms_sum_to_reward_and_observation_is_finite():
    env = gym.make("GimBall-v0")
    env.reset(seed=1)
    env.action_space.seed(1)
    for _ in range(50):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert np.isfinite(obs).all() and obs.dtype == np.float64
        assert r == pytest.approx(sum(info[f"reward_{t}"] for t in REWARD_TERMS), abs=1e-12)
        for k in ("slip_speed", "spin_slip", "cone_usage", "torsion_usage", "normal_force", "airborne"):
            assert k in info
        if term or trunc:
            break


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"contact_model": "patch", "friction": (0.05, 1.0)}, {"friction_zones": "random", "observe_friction": True}],
)
def test_step_returns_python_numbers_with_info_in_its_documented_order(kwargs):
    """The single env builds its step from Python floats (gimball_env.contact's elementwise
    helpers turn numpy's scalars into floats): the reward, flags and every info value are
    exactly the Python type the docs promise (a numpy scalar leaking in would be a float
    subclass but a bool_ is no bool, and both are slow), in INFO_FIELDS' order."""
    from gimball_env.scoring import INFO_FIELDS

    kinds = {"airborne": bool, "slipping": bool, "sim_unstable": bool, "friction_zone": int, "contact_model": str}
    env = gym.make("GimBall-v0", **kwargs)
    env.reset(seed=3)
    env.action_space.seed(3)
    for _ in range(40):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert (type(r), type(term), type(trunc)) == (float, bool, bool)
        assert tuple(info) == INFO_FIELDS
        assert {k: type(v) for k, v in info.items()} == {k: kinds.get(k, float) for k in INFO_FIELDS}
        if term or trunc:
            break


def test_overspeed_does_not_pay():
    """The progress term peaks at the target speed: going faster earns less
    (a prototype policy learnt to overspeed and steer by speed)."""
    env = GimBallEnv(path="circle", path_radius=100.0, target_speed=0.5)  # nearly straight
    rewards = {}
    for u in (0.28, 0.6):  # steady speeds ~0.5 and ~1.08 m/s along a straight start
        env.reset(seed=0)
        vals = []
        for i in range(60):
            _, _, _, _, info = env.step(np.array([u, 0.0]))
            if i >= 40:
                vals.append(info["reward_progress"])
        rewards[u] = np.mean(vals)
    # At the target speed (the ball reaches ~0.5 m/s by step 40) the progress term
    # is near its peak, its weight; 0.8 of it leaves room for the last of the
    # acceleration.  At ~1.08 m/s, 2.2x the target, progress_reward falls to
    # 1 - (1.08 - 0.5) / 0.5 < 0 (docs/environment.md), so overspeeding must lose
    # well over half of the weight (1.0) against the target speed.
    assert rewards[0.28] > 0.8 * env._weights["progress"]
    assert rewards[0.6] < rewards[0.28] - 0.5 * env._weights["progress"]


def test_nan_action_raises_and_leaves_state_untouched():
    env = gym.make("GimBall-v0").unwrapped
    env.reset(seed=0)
    env.step(np.array([0.5, 0.1]))
    before = (env.data.qpos.copy(), env.data.qvel.copy(), env.data.time)
    for bad in (np.array([np.nan, 0.0]), np.array([0.0, np.inf])):
        with pytest.raises(ValueError, match="finite"):
            env.step(bad)
    np.testing.assert_array_equal(env.data.qpos, before[0])
    np.testing.assert_array_equal(env.data.qvel, before[1])
    assert env.data.time == before[2]
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))


def test_out_of_range_actions_are_clipped():
    a, b = GimBallEnv(), GimBallEnv()
    a.reset(seed=5)
    b.reset(seed=5)
    oa = a.step(np.array([7.0, -3.0]))[0]
    ob = b.step(np.array([1.0, -1.0]))[0]
    np.testing.assert_array_equal(oa, ob)
    np.testing.assert_array_equal(a.data.ctrl, [1.0, -1.0])


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"friction": -0.1}, "friction"),
        ({"friction": float("nan")}, "friction"),
        ({"friction": 0.0}, "friction"),
        ({"friction": (0.5, 0.1)}, "friction"),
        ({"contact_model": "soft"}, "contact_model"),
        ({"contact_model": "patch", "patch_diameter": -0.01}, "patch_diameter"),
        ({"contact_model": "patch", "patch_diameter": 1e-5}, "patch_diameter"),
        ({"robot": {"radius": 0.0}}, "radius"),
        ({"robot": {"radius": -1.0}}, "radius"),
        ({"robot": {"total_mass": -5.0}}, "total_mass"),
        ({"robot": {"total_mass": 1.0}}, "total_mass"),
        ({"path": "spiral"}, "path"),
        ({"path_radius": 0}, "path_radius"),
        ({"target_speed": 5.0}, "target_speed"),
        ({"frame_skip": 0}, "frame_skip"),
        ({"integrator": "RK45"}, "integrator"),
        ({"timestep": -0.001}, "timestep"),
        ({"render_mode": "ascii"}, "render_mode"),
        ({"observe_friction": "yes"}, "observe_friction"),
    ],
)
def test_invalid_kwargs_raise_value_error_naming_the_parameter(kwargs, name):
    with pytest.raises((ValueError, TypeError), match=name):
        gym.make("GimBall-v0", **kwargs)


def test_observe_friction_appends_this_episodes_mu():
    env = gym.make("GimBall-v0", friction=(0.05, 1.0), observe_friction=True)
    u = env.unwrapped
    assert env.observation_space.shape == (len(OBS_NAMES) + 1,) and u.obs_names[-1] == "friction"
    seen = set()
    for seed in range(4):
        obs, info = env.reset(seed=seed)
        # the drawn mu, exactly as MuJoCo's floor pair holds it
        assert obs[-1] == info["friction"] == u.model.pair_friction[0, 0]
        obs, *_ = env.step(np.zeros(2))
        assert obs[-1] == u.model.pair_friction[0, 0]
        seen.add(obs[-1])
    assert len(seen) == 4  # drawn anew each episode
    # the other 26 entries are the default observation, unchanged
    plain = gym.make("GimBall-v0", friction=(0.05, 1.0))
    np.testing.assert_array_equal(plain.reset(seed=3)[0], env.reset(seed=3)[0][:-1])


def test_unstable_simulation_truncates_with_finite_observation():
    env = gym.make("GimBall-v0").unwrapped
    obs0, _ = env.reset(seed=0)
    env.data.qvel[3:6] = 1e12  # an absurd spin: MuJoCo flags bad acceleration
    obs, r, term, trunc, info = env.step(np.zeros(2))
    assert info["sim_unstable"] is True
    assert trunc and not term
    assert np.isfinite(obs).all()


def test_pickles_and_runs_in_a_subprocess_vector_env():
    env = GimBallEnv(contact_model="patch", friction=0.3, path="figure8")
    clone = pickle.loads(pickle.dumps(env))
    assert clone.contact == env.contact and clone.path_kind == "figure8"
    venv = gym.vector.AsyncVectorEnv([lambda: gym.make("GimBall-v0", path="circle")] * 2)
    obs, _ = venv.reset(seed=0)
    obs, r, term, trunc, info = venv.step(np.zeros((2, 2), np.float32))
    assert obs.shape == (2, len(OBS_NAMES)) and np.isfinite(obs).all()
    venv.close()


def test_friction_range_draws_per_episode_within_bounds():
    env = gym.make("GimBall-v0", friction=(0.05, 1.0)).unwrapped
    seen = []
    for s in range(8):
        _, info = env.reset(seed=s)
        assert 0.05 <= info["friction"] <= 1.0
        assert env.model.pair_friction[0, 0] == pytest.approx(info["friction"])
        seen.append(info["friction"])
    # 8 seeded uniform draws over a range of 0.95 span more than 0.1 (a draw that
    # ignored the seed or the range would give one value or leave the range)
    assert np.ptp(seen) > 0.1


def test_terminates_when_far_from_path():
    env = gym.make("GimBall-v0", path="circle", max_path_error=0.3)
    env.reset(seed=0)
    for i in range(400):
        _, _, term, trunc, info = env.step(np.array([0.6, 0.0]))  # straight off the circle
        if term:
            break
    assert term and abs(info["cross_track_error"]) > 0.3


def test_cross_track_sign_and_preview_frame():
    """+ cross-track = robot left of path; the preview of a CCW circle bends left (+y)."""
    env = GimBallEnv(path="circle", reset_noise_scale=0.0)
    obs, _ = env.reset(seed=0)
    r = env.path_radius
    # The robot starts on the path, facing along it: no cross-track error (the
    # path's first sample is the start, so only rounding remains).
    assert obs[OBS_NAMES.index("cross_track_error")] == pytest.approx(0.0, abs=1e-9)
    # The circle's point s ahead, seen from its start facing +x: (r sin(s/r), r (1 - cos(s/r))).
    # 1e-4 m: at the start the closest sample is the start itself, so only the path's
    # 1 cm resampling (chord vs arc, ~1e-6 m) separates the two.
    assert obs[OBS_NAMES.index("preview_y_2m")] == pytest.approx(r * (1 - np.cos(2 / r)), abs=1e-4)
    assert obs[OBS_NAMES.index("preview_x_0.5m")] == pytest.approx(r * np.sin(0.5 / r), abs=1e-4)
    # curvature from the resampled path's finite differences: 1e-3 relative
    assert obs[OBS_NAMES.index("path_curvature")] == pytest.approx(1 / r, rel=1e-3)
    env.data.qpos[1] = 0.2  # move the ball 0.2 m to the left (+y) of the start, toward the centre
    obs = env.step(np.zeros(2))[0]
    # At rest with zero action the ball moves < 1 um in one 50 ms step; the circle
    # is r - 0.2 from it along the radius: cross-track +0.2 m (left), to 1e-4 m.
    assert obs[0] == pytest.approx(0.2, abs=1e-4)


def test_contact_model_drawn_per_episode_matches_a_fixed_model():
    """A sequence of contact models draws one per episode, and the switched pair
    behaves exactly like an env built with that model (same seed, same steps)."""
    mixed = GimBallEnv(contact_model=("point", "patch"), friction=(0.1, 0.1 + 1e-12))
    seen = set()
    for seed in range(12):
        _, info = mixed.reset(seed=seed)
        seen.add(info["contact_model"])
        if info["contact_model"] == "patch":
            patch_seed = seed
    assert seen == {"point", "patch"}
    mixed.reset(seed=patch_seed)
    fixed = GimBallEnv(contact_model="patch", friction=(0.1, 0.1 + 1e-12))
    fixed.reset(seed=patch_seed)
    assert mixed.model.pair_dim[0] == 4 and mixed.model.opt.impratio == fixed.model.opt.impratio
    np.testing.assert_allclose(mixed.model.pair_friction, fixed.model.pair_friction, rtol=1e-12)
    # the draw consumes the RNG differently: give both the same state and path
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(mixed.model, spec))
    mujoco.mj_getState(mixed.model, mixed.data, state, spec)
    mujoco.mj_setState(fixed.model, fixed.data, state, spec)
    fixed.path, fixed._progress, fixed._hint = mixed.path, mixed._progress, mixed._hint
    for _ in range(40):
        a = np.array([0.8, 0.5])
        oa, ob = mixed.step(a)[0], fixed.step(a)[0]
    # identical models and states step identically (to rounding)
    np.testing.assert_allclose(oa, ob, rtol=0, atol=1e-9)


def test_progress_reward_peaks_at_target_and_penalises_overspeed():
    from gimball_env.env import progress_reward

    v_t = 0.5
    speeds = np.linspace(-0.5, 1.5, 201)
    r = np.array([progress_reward(v, v_t) for v in speeds])
    assert progress_reward(v_t, v_t) == 1.0 and r.max() == 1.0
    faster = speeds > v_t
    assert np.all(np.diff(r[faster]) <= 0)  # every extra m/s above the target costs
    assert progress_reward(2 * v_t, v_t) == 0.0 < progress_reward(0.75 * v_t, v_t)


def test_friction_zones_are_drawn_as_flat_discs_of_their_radius():
    """The rendered scene holds each zone as a cylinder geom of the zone's radius and at most
    1 mm high, centred on the zone: MuJoCo's own scene geometry (the render scale of each
    mjvGeom) after a render, not the code's arguments. (Passing the size as (r, r, h), which
    mjv_initGeom reads as radius r and half-height r, drew a 1 m tall pillar per zone.)"""
    import mujoco

    zones = [(1.0, 0.0, 0.5, 0.05), (3.0, -1.0, 0.8, 0.03)]
    env = gym.make("GimBall-v0", render_mode="rgb_array", width=64, height=64, friction_zones=zones)
    env.reset(seed=0)
    env.render()
    scn = env.unwrapped.mujoco_renderer._get_viewer("rgb_array").scn
    cyl = [
        g
        for g in (scn.geoms[i] for i in range(scn.ngeom))  # markers, not the model's own geoms
        if g.type == mujoco.mjtGeom.mjGEOM_CYLINDER and g.objtype != mujoco.mjtObj.mjOBJ_GEOM
    ]
    assert len(cyl) == len(zones)
    for g, (x, y, r, _) in zip(cyl, zones):
        # size is the rendered half-extent along the geom's axes: (r, r, half-height)
        assert g.size[0] == pytest.approx(r) and g.size[1] == pytest.approx(r)
        assert 0 < g.size[2] <= 0.0005 + 1e-12
        assert g.pos[:2] == pytest.approx([x, y]) and abs(g.pos[2]) <= 0.001
    env.close()


def test_the_arguments_defaults_are_taskparams_and_the_docs_table_says_them():
    """GimBallEnv's signature is made from TaskParams (the one place the defaults are
    written): the same names in the same order, the same defaults; positional arguments
    bind in that order and pickling keeps them. The class docstring's Arguments table (the
    prose a reader sees in help()) gives the same defaults: parsed here, each compared with
    the field's."""
    import ast
    import dataclasses
    import inspect
    import re

    from gimball_env import model as mdl
    from gimball_env.task import TaskParams

    fields = {f.name: f.default for f in dataclasses.fields(TaskParams)}
    params = list(inspect.signature(GimBallEnv).parameters.values())
    assert [p.name for p in params] == list(fields)
    assert {p.name: p.default for p in params} == fields
    env = GimBallEnv("patch", 0.3)
    assert env.task.contact_model == ("patch",) and env.task.friction == 0.3
    assert pickle.loads(pickle.dumps(env)).task == env.task
    table = {}
    arguments = GimBallEnv.__doc__.split("## Arguments")[1].split("##")[0]
    for line in arguments.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 3 and cells[0].startswith("`"):
            names = re.findall(r"`(\w+)`", cells[0])
            values = [v.strip().strip("`") for v in cells[1].split(",")]
            table.update(zip(names, values))
    assert set(table) == set(fields)
    documented = {k: ast.literal_eval(v) for k, v in table.items()}
    assert documented.pop("camera_name") == mdl.CAMERA and fields.pop("camera_name") is None  # None: the model's camera
    assert documented == {k: v for k, v in fields.items() if k != "camera_name"}
