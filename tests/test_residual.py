"""agents.residual: PPO as a residual over the model-based controller.

The wrapper's zero action is the controller itself: the batched env under the wrapper,
stepped with zeros, drives each robot exactly as the controller drives a single env of the
same seed (play's controller loop), every step to the bit. A tiny residual run trained by
train.py then plays the same episodes in a batch and one env at a time, and as the viewer
calls it: the controller is applied below VecNormalize by every reader, as in training.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml

import gimball_env  # noqa: F401
from agents.evaluate import SB3Policy, make_policy
from agents.residual import ModelBasedResidual
from agents.rollout import play
from gimball_env.sb3 import GimBallVecEnv
from tests.test_train import QUIET, SMALL

KW = {"friction": 0.3, "max_episode_seconds": 4.0}


def test_a_zero_residual_drives_exactly_as_the_controller():
    seeds = [11, 12, 13]
    venv = GimBallVecEnv.make("GimBallFast-v1", len(seeds), **KW)
    for i, s in enumerate(seeds):
        venv.seed_next(i, s)
    env = ModelBasedResidual(venv)
    env.reset()
    xte = [[] for _ in seeds]
    done_at = [None] * len(seeds)
    for step in range(80):
        _, _, dones, infos = env.step(np.zeros((len(seeds), 2), np.float32))
        for i, info in enumerate(infos):
            if done_at[i] is None:
                xte[i].append(info["cross_track_error"])
                if dones[i]:
                    done_at[i] = step
        if all(d is not None for d in done_at):
            break
    env.close()
    reference = play(make_policy("model-based"), "GimBallFast-v1", KW, seeds)
    for i, ep in enumerate(reference):
        assert xte[i] == ep.columns["cross_track_error"].tolist(), i
    assert len({round(x[-1], 12) for x in xte}) == len(seeds)  # three different episodes


@pytest.mark.slow  # (trains a tiny run)
def test_a_residual_run_plays_the_same_episodes_in_a_batch_one_env_and_the_viewer(tmp_path):
    import train

    entry = yaml.safe_load(open(train.HYPERPARAMS_DIR / "ppo_residual.yml"))["GimBallFast-v1"]
    hp = tmp_path / "residual.yml"
    hp.write_text(
        yaml.safe_dump({"GimBallFast-v1": {**SMALL["GimBall-v0"], "vec_env_wrapper": entry["vec_env_wrapper"]}})
    )
    run = train.main(
        [
            "--env-id",
            "GimBallFast-v1",
            "--hyperparams",
            str(hp),
            "--log-dir",
            str(tmp_path / "runs"),
            "--timesteps",
            "256",
            "--checkpoint-freq",
            "0",
            *QUIET,
            "--env-kwargs",
            "observe_friction=True",
        ]
    )
    policy = SB3Policy(run / "GimBallFast-v1.zip")
    assert policy.wrapper is ModelBasedResidual
    kw = {**policy.task, **KW}
    seeds = [21, 22, 23, 24]
    one = play(policy, "GimBallFast-v1", kw, seeds, n_envs=1)
    batch = play(policy, "GimBallFast-v1", kw, seeds, n_envs=3)
    assert [e.columns["cross_track_error"].tolist() for e in batch] == [
        e.columns["cross_track_error"].tolist() for e in one
    ]
    import gymnasium as gym

    env = gym.make("GimBallFast-v1", **kw)
    obs, _ = env.reset(seed=seeds[0])
    policy.reset(env.unwrapped)
    xte, done = [], False
    while not done:
        obs, _, term, trunc, info = env.step(policy(obs, env.unwrapped))
        xte.append(info["cross_track_error"])
        done = term or trunc
    assert xte == one[0].columns["cross_track_error"].tolist()
    # the residual is not the controller alone: a trained policy adds something
    alone = play(make_policy("model-based"), "GimBallFast-v1", kw, seeds[:1])[0]
    assert alone.columns["cross_track_error"].tolist() != xte


def test_the_small_residual_moves_the_command_by_a_tenth_of_its_action():
    """ModelBasedResidualSmall (SCALE 0.1): its action a drives the robot as ModelBasedResidual's
    action a / 10 does, to the bit, on the same episodes (the controller is the same; only the
    residual's authority differs)."""
    from agents.residual import ModelBasedResidualSmall, residual_action

    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (40, 2, 2))
    out = []
    for cls, scale in ((ModelBasedResidualSmall, 1.0), (ModelBasedResidual, 0.1)):
        venv = GimBallVecEnv.make("GimBallFast-v1", 2, **KW)
        for i, s in enumerate((21, 22)):
            venv.seed_next(i, s)
        env = cls(venv)
        obs = [env.reset()]
        for a in actions:
            obs.append(env.step(scale * a)[0])
        out.append(np.array(obs))
        env.close()
    np.testing.assert_array_equal(out[0], out[1])
    assert ModelBasedResidualSmall.SCALE == 0.1 and ModelBasedResidual.SCALE == 1.0
    assert residual_action([0.5, 0.0], [1.0, -1.0], 0.1).tolist() == [0.6, -0.1]
