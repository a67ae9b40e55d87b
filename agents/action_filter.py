"""A first-order low-pass filter between a policy and the robot: the robot gets
``a_t = a_{t-1} + ALPHA (u_t - a_{t-1})``, with ``u_t`` the policy's action and ``a_{t-1}`` the
command the robot got the step before (0 at an episode's start, as the env's own previous
action). The env observes ``a_{t-1}`` (its "previous action" entries), so the filtered task
stays Markov for the policy.

Why it was tried: a PPO policy from scratch changes its command in large steps from one env
step to the next where the oracle's glides, and at mu 0.05 even the task's gentle cells, with no
bend to slow for, slide 4-6.5 % of their time (the success rule allows 5 %). The filter bounds
the command's rate and turns PPO's white exploration noise into noise correlated over about
1 / ALPHA steps at a third of its size (the variance of filtered white noise is ALPHA /
(2 - ALPHA) of it): temporally correlated exploration, as Eberhard et al. 2023 ("Pink noise is
all you need") and the smoothness priors of Mysore et al. 2021 (CAPS) ask for, without a change
to PPO itself. What it gave (told mu on GimBallFast-v3, two seeds): the gentle cells pass, the
bends at mu 0.05 still slide, so no rung uses it (docs/baselines.md, "Told μ: what else was
tried"; agents/hyperparams/ppo_lowpass.yml has the command).

It is a VecEnv wrapper in the rl-zoo's sense, named by the ``vec_env_wrapper`` hyperparameter,
as :mod:`agents.residual` is, so every reader of a run (the protocol, ``load_agent``, the viewer,
``agents.ship``) wraps its envs the same way, below VecNormalize.
"""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper


def low_pass(previous, action, alpha: float) -> np.ndarray:
    """The filtered command: ``previous + alpha (action - previous)``, in float64, with
    ``action`` clipped to the action box [-1, 1] first (a convex combination stays inside)."""
    p = np.asarray(previous, np.float64)
    return p + alpha * (np.clip(np.asarray(action, np.float64), -1.0, 1.0) - p)


class LowPassAction(VecEnvWrapper):
    """``venv`` driven by the low-pass filter of the actions given (one filter state per env,
    zeroed with its env's episodes)."""

    ALPHA = 0.25  # the filter's gain a step: a time constant of about 4 steps (0.2 s at 50 ms)

    def __init__(self, venv):
        super().__init__(venv)
        self.command = np.zeros((venv.num_envs,) + venv.action_space.shape, venv.action_space.dtype)

    def reset(self):
        self.command[:] = 0.0
        return self.venv.reset()

    def step_async(self, actions):
        # the filter's state is the command as the env gets it (in the action space's dtype)
        self.command = low_pass(self.command, actions, self.ALPHA).astype(self.venv.action_space.dtype)
        self.venv.step_async(self.command)

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        self.command[np.asarray(dones, bool)] = 0.0  # its env has reset: the new episode starts from rest
        return obs, rewards, dones, infos
