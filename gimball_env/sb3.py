"""GimBall's batched env as a stable-baselines3 ``VecEnv`` (SB3 does not take Gymnasium vector envs).

:class:`GimBallVecEnv` steps ``num_envs`` robots in one ``mujoco.batch.Batch``
(:class:`gimball_env.vector.GimBallBatch`) with SB3's conventions: an env whose
episode ends is reset in the same ``step``, its last observation in
``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]`` true
for a truncation that is not also a termination; ``reset()`` returns the
observations only (the reset infos are in ``reset_infos``); ``seed(s)`` seeds env i
with ``s + i`` at the next reset.  Wrap it in ``VecMonitor`` for episode returns
and in ``VecNormalize`` as any SB3 VecEnv (``train.py --vec-env batch`` does both).
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from gimball_env.scoring import INFO_FIELDS
from gimball_env.task import DEFAULT_EPISODE_STEPS, FIELDS
from gimball_env.vector import GimBallBatch


class GimBallVecEnv(VecEnv):
    """``num_envs`` GimBall-v0 robots in one batch, as an SB3 ``VecEnv``.

    ``GimBallVecEnv(8, nthread=0, max_episode_steps=600, **env_kwargs)``: the kwargs of
    ``GimBall-v0``, validated the same way; ``max_episode_steps`` is the TimeLimit
    ``gym.make`` would add (600 at the default dt).
    """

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
        self.obs_names = e.tasks.obs_names
        obs_space = spaces.Box(-np.inf, np.inf, (e.obs_dim,), np.float64)
        self.render_mode = e.task.render_mode
        super().__init__(e.num_envs, obs_space, spaces.Box(-1.0, 1.0, (2,), np.float32))
        self.metadata = {"render_modes": ["rgb_array", "depth_array"], "render_fps": int(round(1.0 / e.dt))}
        self._actions = None
        self._next_seeds = [None] * e.num_envs  # seed_next's

    @classmethod
    def make(cls, env_id: str, num_envs: int, nthread: int = 0, **env_kwargs) -> "GimBallVecEnv":
        """The batch ``gym.make(env_id, **env_kwargs)`` would give one env of: the id's registered
        kwargs under the user's, its TimeLimit (``max_episode_steps``, None meaning the
        registered one, as for gym.make), and gym.make's own wrapper kwargs dropped (a batch has
        no env checker)."""
        import gymnasium as gym

        from gimball_env.task import MAKE_KWARGS

        spec = gym.spec(env_id)
        kwargs = {**spec.kwargs, **env_kwargs}
        steps = kwargs.pop("max_episode_steps", None) or spec.max_episode_steps
        kwargs = {k: v for k, v in kwargs.items() if k not in MAKE_KWARGS}
        return cls(num_envs, nthread=nthread, max_episode_steps=steps, **kwargs)

    def seed_next(self, i: int, seed: int) -> None:
        """Seed env ``i`` with ``seed`` at its next reset, a ``reset()`` or the autoreset after
        its episode ends (SB3's ``seed`` seeds every env at the next ``reset()`` only): for an
        evaluation that plays given seeds (agents.rollout), each env taking the next one."""
        if not 0 <= i < self.num_envs:
            raise IndexError(f"seed_next: env index {i} is not in 0..{self.num_envs - 1}")
        self._next_seeds[i] = int(seed)

    def _apply_next_seeds(self, ids) -> None:
        for i in ids:
            if self._next_seeds[i] is not None:
                self.engine.seed(i, self._next_seeds[i])
                self._next_seeds[i] = None

    # -- VecEnv ----------------------------------------------------------------
    def reset(self) -> np.ndarray:
        e = self.engine
        if any(self._options):  # (set_options: the batch takes none; ignoring them would be silent)
            raise ValueError(f"reset options: GimBall's batched env takes none, got {self._options[0]!r}")
        for i, s in enumerate(self._seeds):
            if s is not None or e.rngs[i] is None:
                e.seed(i, s)
        ids = list(range(self.num_envs))
        self._apply_next_seeds(ids)
        obs = e.reset_envs(ids)
        self.reset_infos = [e.reset_info(i) for i in ids]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = self.engine.check_actions(actions)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        e = self.engine
        obs, rewards, terminated, truncated, info = e.step(self._actions)
        self._actions = None
        bad = info["sim_unstable"].tolist()
        columns = [info[k].tolist() for k in INFO_FIELDS]
        infos = [
            {"sim_unstable": True} if bad[i] else dict(zip(INFO_FIELDS, row)) for i, row in enumerate(zip(*columns))
        ]
        dones = terminated | truncated
        for info_i, limit in zip(infos, (truncated & ~terminated).tolist()):  # as DummyVecEnv, every step
            info_i["TimeLimit.truncated"] = limit
        done_ids = np.flatnonzero(dones).tolist()
        if done_ids:
            for i in done_ids:
                infos[i]["terminal_observation"] = obs[i].copy()
            self._apply_next_seeds(done_ids)
            obs[done_ids] = e.reset_envs(done_ids)
            for i in done_ids:
                self.reset_infos[i] = e.reset_info(i)
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.engine.close()

    def get_images(self):
        return [self.engine.render(i) for i in range(self.num_envs)]

    def render(self, mode: str | None = None):
        """A frame of env 0 (SB3's VecEnv.render tiles every env's; one batch draws one)."""
        if mode is not None and mode != self.render_mode:
            raise ValueError(f"render mode {mode!r}: this env was made with render_mode={self.render_mode!r}")
        return None if self.render_mode is None else self.engine.render(0)

    def get_attr(self, attr_name: str, indices=None) -> list:
        """The attribute of each env: its ``contact``, ``path`` or ``np_random`` (per env), or an
        attribute every env shares (``render_mode``, ``obs_names``, ``task``, ``dt``, and each
        ``GimBall-v0`` argument, e.g. ``target_speed``)."""
        ids = self._get_indices(indices)
        t = self.engine.tasks
        per_env = {"contact": t.floor.contacts, "path": t.tracking.paths, "np_random": self.engine.rngs}
        if attr_name in per_env:
            return [per_env[attr_name][i] for i in ids]
        shared = {
            "render_mode": self.render_mode,
            "obs_names": self.obs_names,
            "task": self.engine.task,
            "dt": self.engine.dt,
            "spec": None,
        }
        if attr_name in shared:
            return [shared[attr_name]] * len(ids)
        if attr_name in FIELDS:
            return [getattr(self.engine.task, attr_name)] * len(ids)
        raise AttributeError(
            f"GimBallVecEnv has no per-env attribute {attr_name!r}; it has {sorted([*per_env, *shared])}"
        )

    def set_attr(self, attr_name: str, value, indices=None) -> None:
        raise AttributeError(
            f"set_attr({attr_name!r}): the envs of a batch share one task definition and "
            "cannot be changed one by one; make a new GimBallVecEnv with the kwargs wanted"
        )

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list:
        raise AttributeError(
            f"env_method({method_name!r}): a GimBallVecEnv has no per-env env objects; use its own reset/step/render"
        )

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False] * len(self._get_indices(indices))
