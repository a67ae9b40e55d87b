"""Playing a policy's episodes on given seeds: the one loop every evaluator runs.

:func:`play` returns one :class:`gimball_env.episodes.Episode` per seed, recorded by the one
:class:`~gimball_env.episodes.EpisodeRecorder`.

- A trained policy (:class:`agents.evaluate.SB3Policy`) runs as SB3 trained it: its VecEnv
  wrapped in SB3's own ``VecNormalize`` (its saved statistics, frozen, rewards raw) and
  ``VecFrameStack``, its LSTM state carried per env with ``episode_start``.  With
  ``n_envs > 1`` the episodes run side by side in one :class:`gimball_env.sb3.GimBallVecEnv`
  (``mujoco.batch``), each env taking the next seed as its episode ends
  (``GimBallVecEnv.seed_next``); with ``n_envs=1``, one after another in SB3's
  ``DummyVecEnv`` of ``gym.make`` (the reference loop).
- A controller that reads the env (the model-based one, "zero", "random") plays one
  ``gym.make`` env per episode.

The same seed gives the same episode either way, to the bit (``tests/test_rollout.py``):
the network is evaluated one row at a time (``rowwise=True``, the default), as one env alone
has it evaluated.  ``rowwise=False`` puts a batch's rows through the network together, which
is faster (1.8x over row by row for a shipped policy's whole protocol here:
benchmarks/results/protocol_speed.md); MKL's matrix product then rounds some outputs
in their last bit differently from a single row (a batch of 64 against 64 batches of one: up
to 1e-7 in the actions), and a closed-loop episode carries that on, so each episode is then
reproducible for the same ``n_envs`` but equals the one-env loop's only within its
closed-loop spread.
"""

from __future__ import annotations

from collections import deque

import gymnasium as gym
import numpy as np

from gimball_env.episodes import EpisodeRecorder

DEFAULT_ENVS = 64  # episodes run side by side (at most as many as there are seeds)


def play(
    policy, env_id: str, env_kwargs: dict, seeds, n_envs: int = DEFAULT_ENVS, rowwise: bool = True, nthread: int = 0
) -> list:
    """The episodes of ``policy`` on ``env_id`` with ``env_kwargs``, one per seed of ``seeds``
    (in their order), deterministic actions."""
    seeds = [int(s) for s in seeds]
    if not seeds:
        return []
    if not hasattr(policy, "wrap"):  # a controller of the env itself
        return [_controller_episode(policy, env_id, env_kwargs, s) for s in seeds]
    if n_envs <= 1:
        return _vec_episodes(policy, _dummy(env_id, env_kwargs), seeds, True, rowwise)
    from gimball_env.sb3 import GimBallVecEnv

    venv = GimBallVecEnv.make(env_id, min(int(n_envs), len(seeds)), nthread=nthread, **env_kwargs)
    return _vec_episodes(policy, venv, seeds, False, rowwise)


def _dummy(env_id, env_kwargs):
    from stable_baselines3.common.vec_env import DummyVecEnv

    return DummyVecEnv([lambda: gym.make(env_id, **env_kwargs)])


def _vec_episodes(policy, venv, seeds, one_by_one: bool, rowwise: bool) -> list:
    """Every seed's episode on ``venv`` (a GimBallVecEnv, or a DummyVecEnv of one env played
    one episode per reset), through the policy's SB3 wrappers."""
    base, n = venv, venv.num_envs
    wrapped = policy.wrap(venv)
    profiles = [None] * n  # each env's speed profile before the step (for an unstable last step)
    out = []
    try:
        if one_by_one:
            u = base.envs[0].unwrapped
            rec = EpisodeRecorder(1, u.dt, u.target_speed, reference_at=lambda i, t: profiles[0].distance_at(t))
            for s in seeds:
                base.seed(s)
                obs = wrapped.reset()
                rec.begin(0, u.path_progress, s)
                state, start = None, np.ones(1, bool)
                while rec.active(0):
                    profiles[0] = u.reference
                    actions, state = policy.act(obs, state, start, rowwise)
                    obs, _, start, infos = wrapped.step(actions)
                    ep = _step(rec, 0, bool(start[0]), infos[0])
                    if ep is not None:
                        out.append(ep)
            return out
        tasks = base.engine.tasks
        rec = EpisodeRecorder(
            n, tasks.dt, tasks.task.target_speed, reference_at=lambda i, t: profiles[i].distance_at(t)
        )
        queue = deque(enumerate(seeds))  # (place in the answer, seed): a seed may come more than once
        out = [None] * len(seeds)
        playing = [None] * n  # the place of the episode each env plays (None: idle)
        pending = [None] * n  # (place, seed) of the episode each env's next reset starts
        for i in range(n):
            k, s = queue.popleft()
            base.seed_next(i, s)
            playing[i] = (k, s)
        obs = wrapped.reset()
        for i in range(n):
            rec.begin(i, float(tasks.tracking.progress[i]), playing[i][1])
            pending[i] = _arm(base, i, queue)
        state, start, left = None, np.ones(n, bool), len(seeds)
        while left:
            profiles[:] = tasks.tracking.profiles
            actions, state = policy.act(obs, state, start, rowwise)
            obs, _, start, infos = wrapped.step(actions)
            for i, done in enumerate(start.tolist()):
                ep = _step(rec, i, done, infos[i])
                if ep is not None:
                    out[playing[i][0]] = ep
                    left -= 1
                    playing[i] = None
                if done and pending[i] is not None:  # reset with its next seed: that episode starts
                    playing[i] = pending[i]
                    rec.begin(i, float(tasks.tracking.progress[i]), playing[i][1])
                    pending[i] = _arm(base, i, queue)
        return out
    finally:
        wrapped.close()


def _arm(venv, i: int, queue: deque):
    """Give env i the next (place, seed) for its next reset (None when none is left)."""
    if not queue:
        return None
    k, seed = queue.popleft()
    venv.seed_next(i, seed)
    return k, seed


def _step(rec: EpisodeRecorder, i: int, done: bool, info: dict):
    """An SB3 VecEnv's step of env i into the recorder: terminated unless SB3 marked the end a
    truncation (the time limit, or an unstable simulation)."""
    limit = bool(info.get("TimeLimit.truncated", False))
    return rec.step(i, done and not limit, done and limit, info)


def _controller_episode(policy, env_id: str, env_kwargs: dict, seed: int):
    """One episode of a controller that reads the env (``policy(obs, env.unwrapped)``)."""
    env = gym.make(env_id, **env_kwargs)
    try:
        u = env.unwrapped
        obs, _ = env.reset(seed=seed)
        policy.reset(u)
        rec = EpisodeRecorder(1, u.dt, u.target_speed, reference_at=lambda i, t: u.reference_distance_at(t))
        rec.begin(0, u.path_progress, seed)
        while True:
            obs, _, term, trunc, info = env.step(policy(obs, u))
            ep = rec.step(0, term, trunc, info)
            if ep is not None:
                return ep
    finally:
        env.close()
