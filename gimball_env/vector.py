"""Batched GimBall: N robots stepped together in one ``mujoco.batch.Batch``.

:class:`GimBallBatch` is the engine: one compiled model, a ``Batch`` of ``num_envs``
simulations stepped on ``nthread`` C threads, and the task of
:class:`gimball_env.core.Tasks` (the same observation, reward, termination and
reset draws as ``GimBall-v0``, which is a batch of one).  Two front ends:

- :class:`GimBallVectorEnv`, a ``gymnasium.vector.VectorEnv``:
  ``gym.make_vec("GimBall-v0", num_envs=N, vectorization_mode="vector_entry_point", **env_kwargs)``;
  Gymnasium's next-step autoreset (an episode's last step returns its final
  observation; the next ``step`` resets that env, ignores its action and returns
  the first observation with reward 0).
- :class:`gimball_env.sb3.GimBallVecEnv`, a stable-baselines3 ``VecEnv`` (same-step
  reset, ``terminal_observation`` and ``TimeLimit.truncated`` in the infos).

Env i, seeded with ``seed + i``, gives the numbers N single ``GimBall-v0`` envs
seeded ``seed``, ``seed + 1``, ... give for the same actions, bit for bit
(``tests/test_vector.py``): MuJoCo's batch runs the same ``mj_step`` on the same
model values, and the task code is the same.
"""

from __future__ import annotations

import dataclasses
import math
import os

import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from mujoco.batch import Batch

from gimball_env import model as mdl
from gimball_env.checks import describe, integer, optional
from gimball_env.simulators import BatchSim
from gimball_env.core import SENTINEL, Tasks, unstable
from gimball_env.scoring import INFO_FIELDS
from gimball_env.params import ContactParams, SimParams
from gimball_env.task import DEFAULT_EPISODE_STEPS, MAKE_KWARGS, check_env_kwargs, episode_steps_for

MAX_NUM_ENVS = 1_000_000
MAX_NTHREAD = 4096
RENDER_MODES = ("rgb_array", "depth_array")  # a window per batch makes no sense: "human" is refused
RESET_INFO = ("friction", "contact_model", "path")
_BOOL_INFO = ("airborne", "slipping", "sim_unstable")
_INT_INFO = ("friction_zone",)


class GimBallBatch:
    """``num_envs`` GimBalls in one ``mujoco.batch.Batch``, with the task of :mod:`gimball_env.core`.

    ``nthread``: C threads stepping the batch (0: one per CPU). ``max_episode_steps``: the
    time limit (truncation) in steps, as ``gym.make``'s TimeLimit; None for none. Every other
    keyword is a ``GimBall-v0`` argument, validated by the same code
    (:func:`gimball_env.task.check_env_kwargs`) before anything is built.
    """

    def __init__(
        self,
        num_envs: int = 1,
        *,
        nthread: int = 0,
        max_episode_steps: int | None = DEFAULT_EPISODE_STEPS,
        **env_kwargs,
    ):
        self.num_envs = integer("num_envs", num_envs, lo=1, hi=MAX_NUM_ENVS)
        self.nthread = integer("nthread", nthread, lo=0, hi=MAX_NTHREAD)
        for key in env_kwargs:
            if key in MAKE_KWARGS:
                raise TypeError(f"{key!r} is a gym.make argument, not one of the batched env (max_episode_steps is)")
        task = check_env_kwargs({**env_kwargs, "max_episode_steps": max_episode_steps})
        self.max_episode_steps = optional(integer, "max_episode_steps", max_episode_steps, lo=1)
        if task.render_mode is not None and task.render_mode not in RENDER_MODES:
            raise ValueError(
                f"render_mode of a batched env must be None or one of {RENDER_MODES} (it renders "
                f"env 0 on request), got {task.render_mode!r}"
            )
        self.task = task
        self.dt = task.dt
        limit = self.max_episode_steps
        if task.max_episode_seconds is not None:
            seconds = episode_steps_for(task.max_episode_seconds, self.dt)
            limit = seconds if limit is None else min(limit, seconds)
        lo, hi = task.friction_range or (task.friction, task.friction)
        first = ContactParams(task.contact_model[0], math.sqrt(lo * hi), task.patch_diameter)
        sim = SimParams(timestep=task.timestep, integrator=task.integrator)
        self.model = mdl.build_model(task.robot, first, sim, offwidth=task.width, offheight=task.height)
        self.tasks = Tasks(task, self.model, self.num_envs, time_limit_steps=limit)
        self.batch = Batch(self.model, self.num_envs, nthread=self.nthread or (os.cpu_count() or 1))
        b = self.batch
        self._ctrl, self._qpos, self._qvel = b.bind("ctrl"), b.bind("qpos"), b.bind("qvel")
        self._userdata, self._mocap = b.bind("userdata"), b.bind("mocap_pos")
        self._sensordata = b.bind("sensordata")
        self._xfrc = b.bind("xfrc_applied")
        self._pair = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_PAIR, mdl.PAIR)
        self._pair_dim, self._pair_friction = b.expand("pair_dim"), b.expand("pair_friction")
        self._impratio = b.expand("opt.impratio")
        self._sim = BatchSim(b, self._qpos, self._ctrl, self._xfrc, self._pair_friction, self._pair, self.tasks.shell)
        # robot randomisation: the model fields a drawn robot sets, per simulation (model.RobotFields)
        self._robot_fields = mdl.RobotFields(self.model) if self.tasks.robots.randomized else None
        self._robot_arrays = (
            {name: b.expand(name) for name in mdl.RobotFields.FIELDS} if self.tasks.robots.randomized else None
        )
        self.init_qpos = self.model.qpos0.copy()
        self.init_qvel = np.zeros(self.model.nv)
        self.rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._renderer = None
        self._render_data = None

    @property
    def obs_dim(self) -> int:
        return len(self.tasks.obs_names)

    def seed(self, i: int, seed: int | None) -> None:
        """Seed env i's generator as ``Env.reset(seed=seed)`` does a single env's."""
        self.rngs[i], _ = seeding.np_random(seed)

    def reset_envs(self, ids: list[int]) -> np.ndarray:
        """Start a new episode in envs ``ids``; their first observations (len(ids), obs)."""
        starts = []
        for i in ids:
            if self.rngs[i] is None:
                self.seed(i, None)
            contact, qpos, qvel = self.tasks.deal(i, self.rngs[i], self.init_qpos, self.init_qvel)
            if contact is not None:
                self._pair_dim[i, self._pair], self._pair_friction[i, self._pair], self._impratio[i] = (
                    mdl.contact_fields(contact)
                )
            if self._robot_fields is not None:
                self._robot_fields.write(
                    {name: a[i] for name, a in self._robot_arrays.items()}, self.tasks.robots.params[i]
                )
            starts.append((qpos, qvel))
        if self._robot_fields is not None:  # MuJoCo's constants derived from the drawn robots (before
            self.batch.set_const(ids)  # the reset: the episode's data starts as the single env's)
        self.batch.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE)
        for i, (qpos, qvel) in zip(ids, starts):
            self._qpos[i] = qpos
            self._qvel[i] = qvel
        self._userdata[ids, 0] = SENTINEL
        self.batch.forward(ids)
        obs = self.tasks.begin(ids, self._qpos[ids], self._qvel[ids])
        self._mocap[ids, self.tasks.mocap, :2] = self.tasks.tracking.targets[ids]
        return obs

    def reset_info(self, i: int) -> dict:
        c = self.tasks.floor.contacts[i]
        info = {"friction": c.friction, "contact_model": c.model, "path": self.task.path}
        if self.tasks.robots.randomized:  # as the single env's: RobotParams(**info["robot"]) rebuilds the drawn robot
            info["robot"] = dataclasses.asdict(self.tasks.robots.params[i])
        return info

    def check_actions(self, actions) -> np.ndarray:
        """(num_envs, 2) finite real numbers, clipped to [-1, 1]; else TypeError/ValueError."""
        a = np.asarray(actions)
        if a.dtype.kind not in "iuf":
            raise TypeError(f"actions must be real numbers, got dtype {a.dtype} ({describe(actions)})")
        if a.shape != (self.num_envs, 2):
            raise ValueError(f"actions must have shape (num_envs, 2) = ({self.num_envs}, 2), got {a.shape}")
        a = a.astype(np.float64)
        if not np.isfinite(a).all():
            bad = np.flatnonzero(~np.isfinite(a).all(axis=1)).tolist()
            raise ValueError(f"actions must be finite; envs {bad[:10]} got {a[bad[:3]].tolist()}")
        return np.clip(a, -1.0, 1.0)

    def step(self, actions: np.ndarray, ids: list[int] | None = None):
        """Step envs ``ids`` (None: all) with their rows of ``actions`` (checked, clipped);
        returns what :meth:`gimball_env.core.Tasks.step` returns, over ``ids``."""
        tasks = self.tasks
        sel = slice(None) if ids is None else ids
        if ids is not None:
            actions = actions[ids]
        rows = tasks._all if ids is None else ids
        tasks.physics(self._sim, rows, sel, ids, actions, rows)
        if ids is None:
            qpos, qvel, userdata, sensordata = self._qpos, self._qvel, self._userdata, self._sensordata
        else:
            qpos, qvel, userdata, sensordata = (
                self._qpos[ids],
                self._qvel[ids],
                self._userdata[ids],
                self._sensordata[ids],
            )
        bad = unstable(userdata, qpos, qvel)
        out = tasks.step(ids, actions, qpos, qvel, sensordata, bad)
        self._mocap[sel, self.tasks.mocap, :2] = self.tasks.tracking.targets[sel]
        return out

    def render(self, i: int = 0):
        """A frame of env ``i`` (the task's render_mode, camera and size), its path drawn."""
        from gymnasium.envs.mujoco.mujoco_rendering import MujocoRenderer

        from gimball_env.env import draw_path

        task = self.task
        if task.render_mode is None:
            raise ValueError("render needs render_mode='rgb_array' or 'depth_array' when the env is made")
        if self._renderer is None:
            self._render_model = mdl.build_model(
                task.robot,
                self.tasks.floor.contacts[0],
                SimParams(timestep=task.timestep, integrator=task.integrator),
                offwidth=task.width,
                offheight=task.height,
            )
            self._render_data = mujoco.MjData(self._render_model)
            camera_name = task.camera_name if task.camera_name or task.camera_id is not None else mdl.CAMERA
            self._renderer = MujocoRenderer(
                self._render_model,
                self._render_data,
                task.default_camera_config,
                task.width,
                task.height,
                camera_id=task.camera_id,
                camera_name=camera_name,
            )
        m, d = self._render_model, self._render_data
        mdl.apply_contact(m, self.tasks.floor.contacts[i])
        if self._robot_fields is not None:  # env i's drawn robot (its shell's size)
            self._robot_fields.write(self._robot_fields.of_model(m), self.tasks.robots.params[i])
        d.qpos[:], d.qvel[:], d.mocap_pos[:] = self._qpos[i], self._qvel[i], self._mocap[i]
        mujoco.mj_forward(m, d)
        if self.tasks.tracking.paths[i] is not None:
            draw_path(
                self._renderer._get_viewer(task.render_mode),
                self.tasks.tracking.paths[i],
                self.tasks.tracking.hint[i],
                self.tasks.floor.zones[i] if self.tasks.floor.zoned else None,
            )
        return self._renderer.render(task.render_mode)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def _info_arrays(n: int, ids, info: dict, bad: np.ndarray) -> dict:
    """Gymnasium's vector info from the task's arrays over ``ids``: ``info[key]`` (n,) and the
    mask ``info["_" + key]`` of the envs that have it (an unstable step has only sim_unstable)."""
    out = {}
    rows = np.arange(n) if ids is None else np.asarray(ids, dtype=np.int64)
    have = np.zeros(n, dtype=bool)
    have[rows] = ~bad
    stepped = np.zeros(n, dtype=bool)
    stepped[rows] = True
    for key in INFO_FIELDS:
        value = info[key]
        full = np.zeros(
            n,
            dtype=bool
            if key in _BOOL_INFO
            else np.int64
            if key in _INT_INFO
            else object
            if key == "contact_model"
            else np.float64,
        )
        full[rows] = value
        out[key] = full
        out["_" + key] = (stepped if key == "sim_unstable" else have).copy()
    return out


class GimBallVectorEnv(VectorEnv):
    """``GimBall-v0`` as a Gymnasium vector env on ``mujoco.batch`` (see the module doc).

    ``gym.make_vec("GimBall-v0", num_envs=N, vectorization_mode="vector_entry_point",
    nthread=0, **env_kwargs)``; ``reset(seed=s)`` seeds env i with ``s + i`` (a list seeds
    each), ``info`` is a dict of arrays with Gymnasium's ``_key`` masks, ``render()`` draws env 0.
    """

    metadata = {"render_modes": list(RENDER_MODES), "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        *,
        nthread: int = 0,
        max_episode_steps: int | None = DEFAULT_EPISODE_STEPS,
        **env_kwargs,
    ):
        self.engine = GimBallBatch(num_envs, nthread=nthread, max_episode_steps=max_episode_steps, **env_kwargs)
        e = self.engine
        self.num_envs = e.num_envs
        self.obs_names = e.tasks.obs_names
        self.single_observation_space = spaces.Box(-np.inf, np.inf, (e.obs_dim,), np.float64)
        self.single_action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = e.task.render_mode
        self.metadata = dict(self.metadata, render_fps=int(round(1.0 / e.dt)))
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._started = False

    def reset(self, *, seed: int | list | None = None, options: dict | None = None):
        seeds = _seeds(seed, self.num_envs)
        super().reset(seed=seed if not isinstance(seed, (list, tuple)) else None)  # the vector env's own np_random
        if options:
            raise ValueError(f"options: GimBall's batched env takes none, got {options!r}")
        for i, s in enumerate(seeds):
            if s is not None or self.engine.rngs[i] is None:
                self.engine.seed(i, s)
        ids = list(range(self.num_envs))
        obs = self.engine.reset_envs(ids)
        self._autoreset[:] = False
        self._started = True
        return obs, self._reset_infos(ids, np.ones(self.num_envs, dtype=bool))

    def step(self, actions):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        e, n = self.engine, self.num_envs
        actions = e.check_actions(actions)
        resetting = self._autoreset
        obs = np.empty((n, e.obs_dim))
        rewards = np.zeros(n)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        if not resetting.any():
            obs[:], rewards[:], terminated[:], truncated[:], info = e.step(actions)
            infos = _info_arrays(n, None, info, info["sim_unstable"])
        else:
            ids = np.flatnonzero(~resetting).tolist()
            back = np.flatnonzero(resetting).tolist()
            if ids:
                o, r, te, tr, info = e.step(actions, ids)
                obs[ids], rewards[ids], terminated[ids], truncated[ids] = o, r, te, tr
                infos = _info_arrays(n, ids, info, info["sim_unstable"])
            else:
                infos = {}
            obs[back] = e.reset_envs(back)
            for key, value in self._reset_infos(back, resetting).items():
                if key in infos and not key.startswith("_"):  # friction, contact_model: rows of both
                    infos[key][back] = value[back]
                    infos["_" + key] |= resetting
                elif not key.startswith("_"):
                    infos[key], infos["_" + key] = value, resetting.copy()
        self._autoreset = terminated | truncated
        return obs, rewards, terminated, truncated, infos

    def _reset_infos(self, ids, mask) -> dict:
        n = self.num_envs
        out = {}
        rows = [self.engine.reset_info(i) for i in ids]
        for key in RESET_INFO + (("robot",) if self.engine.tasks.robots.randomized else ()):
            full = np.zeros(n, dtype=np.float64 if key == "friction" else object)
            full[ids] = [r[key] for r in rows]
            out[key] = full
            out["_" + key] = mask.copy()
        return out

    def render(self):
        return None if self.render_mode is None else self.engine.render(0)

    def close_extras(self, **kwargs):
        engine = getattr(self, "engine", None)  # (none when the constructor refused its arguments)
        if engine is not None:
            engine.close()


def _seeds(seed, n: int) -> list:
    """Per-env seeds from ``reset(seed=...)``: an int gives seed + i, a list one each, None none."""
    if seed is None:
        return [None] * n
    if isinstance(seed, (list, tuple)):
        if len(seed) != n:
            raise ValueError(f"seed: a list of seeds must have one per env ({n}), got {len(seed)}")
        return [optional(integer, f"seed[{i}]", s, lo=0) for i, s in enumerate(seed)]
    seed = integer("seed", seed, lo=0)
    return [seed + i for i in range(n)]
