"""agents.action_filter: a low-pass filter between the policy and the robot.

Checked against a hand computation: a constant action u from rest reaches the robot as
u (1 - (1 - ALPHA)^k) after k steps, as the env's own record of the command it got (its
"previous action" observation entries) shows; a new episode starts from rest; the filter
state is the env's previous action to the bit, so the filtered task stays Markov.
"""

from __future__ import annotations

import numpy as np
import pytest

import gimball_env  # noqa: F401
from agents.action_filter import LowPassAction, low_pass
from gimball_env.observables import OBS_NAMES
from gimball_env.sb3 import GimBallVecEnv

KW = {"friction": 0.3, "max_episode_seconds": 1.0}  # 20 steps an episode
PREV = [OBS_NAMES.index("previous_drive"), OBS_NAMES.index("previous_tilt")]


def test_a_constant_action_reaches_the_robot_as_the_first_order_step_response():
    venv = GimBallVecEnv.make("GimBallFast-v3", 2, **KW)
    env = LowPassAction(venv)
    env.reset()
    u = np.array([[0.8, -0.4], [-1.0, 0.2]], np.float32)
    a = LowPassAction.ALPHA
    for k in range(1, 8):
        obs, _, dones, _ = env.step(u)
        assert not dones.any()
        want = u.astype(np.float64) * (1.0 - (1.0 - a) ** k)
        # float32 commands: each step rounds to 2^-24 relative, a few ulps over 7 steps
        np.testing.assert_allclose(obs[:, PREV], want, rtol=0, atol=1e-6)
        # the filter's state is what the env got, to the bit (the observation stays Markov)
        np.testing.assert_array_equal(obs[:, PREV], env.command.astype(obs.dtype))
    env.close()


def test_out_of_box_actions_are_clipped_and_an_episode_starts_from_rest():
    venv = GimBallVecEnv.make("GimBallFast-v3", 1, **KW)
    env = LowPassAction(venv)
    env.reset()
    a = LowPassAction.ALPHA
    obs, *_ = env.step(np.array([[5.0, -5.0]], np.float32))
    np.testing.assert_allclose(obs[0, PREV], [a, -a], atol=1e-7)  # clipped to +-1 first
    for _ in range(40):  # past the 20-step episode's end
        obs, _, dones, _ = env.step(np.array([[1.0, -1.0]], np.float32))
        if dones[0]:
            break
    assert dones[0]
    # SB3 gives the new episode's first observation at the end: the robot has got nothing yet
    np.testing.assert_array_equal(obs[0, PREV], [0.0, 0.0])
    np.testing.assert_array_equal(env.command, [[0.0, 0.0]])
    obs, *_ = env.step(np.array([[1.0, -1.0]], np.float32))
    np.testing.assert_allclose(obs[0, PREV], [a, -a], atol=1e-7)
    env.close()


@pytest.mark.parametrize("alpha", [0.0, 0.25, 1.0])
def test_low_pass_is_the_convex_combination(alpha):
    p, u = np.array([0.2, -0.6]), np.array([2.0, 0.4])
    np.testing.assert_allclose(low_pass(p, u, alpha), (1 - alpha) * p + alpha * np.clip(u, -1, 1), rtol=1e-15)


def test_the_lowpass_entry_is_the_ladders_ppo_entry_with_the_filter_and_readers_wrap_it():
    """agents/hyperparams/ppo_lowpass.yml changes nothing of the ladder's PPO entry but the
    filter (so the experiment measures the filter alone), and every reader of such a run
    (load_agent, the protocol, the viewer: agents.runs.vec_env_wrapper) wraps its envs in it."""
    import yaml

    import train
    from agents.runs import vec_env_wrapper

    lowpass = yaml.safe_load(open(train.HYPERPARAMS_DIR / "ppo_lowpass.yml"))["GimBallFast-v3"]
    ladder = yaml.safe_load(open(train.HYPERPARAMS_DIR / "ppo.yml"))["GimBallFast-v3"]
    assert lowpass.pop("vec_env_wrapper") == "agents.action_filter.LowPassAction"
    assert lowpass == ladder
    assert vec_env_wrapper({"hyperparams": {"vec_env_wrapper": "agents.action_filter.LowPassAction"}}) is LowPassAction
