"""A residual policy over the model-based controller: the robot gets the controller's action
plus the policy's, clipped to the action box (an analytic prior with a learnt correction, as
Rotunbot's PPO residual over its model).

It is a VecEnv wrapper in the rl-zoo's sense, named by the zoo's ``vec_env_wrapper``
hyperparameter (``agents/hyperparams/ppo_residual.yml``), so that SB3 trains the policy on
``clip(controller(obs) + action)`` and every reader of the run (``agents.evaluate``'s
``SB3Policy``, the protocol, ``load_agent``, the viewer) wraps its envs the same way, below
VecNormalize: the controller reads the raw observation and the robot's task (its path, the
feasible profile, the contact), the policy the normalised observation. A policy that outputs
zero drives exactly as the controller does (``tests/test_residual.py``).
"""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper


class RobotView:
    """What the model-based controller reads of robot ``i`` of a batched env (its
    ``gimball_env.core.Tasks``), under the single env's names."""

    def __init__(self, tasks, i: int):
        self._tasks, self._i = tasks, i

    @property
    def robot(self):
        """Robot i's robot this episode (drawn, under robot_randomization)."""
        return self._tasks.robots.params[self._i]

    @property
    def task(self):
        return self._tasks.task

    @property
    def dt(self) -> float:
        return self._tasks.dt

    @property
    def target_speed(self) -> float:
        return self._tasks.task.target_speed

    @property
    def reference(self):
        return self._tasks.tracking.profiles[self._i]

    @property
    def path_index(self) -> int:
        return int(self._tasks.tracking.hint[self._i])

    @property
    def contact(self):
        return self._tasks.floor.contacts[self._i]


def robot_views(venv) -> list:
    """One view per env of ``venv`` (a GimBallVecEnv: its batch's rows; SB3's DummyVecEnv:
    each env's unwrapped GimBallEnv)."""
    base = venv
    while hasattr(base, "venv"):
        base = base.venv
    if hasattr(base, "engine"):
        return [RobotView(base.engine.tasks, i) for i in range(base.num_envs)]
    if hasattr(base, "envs"):
        return [e.unwrapped for e in base.envs]
    raise TypeError(
        f"the residual wrapper needs GimBall's envs (a GimBallVecEnv or a DummyVecEnv of them), got {base!r}"
    )


def make_controller():
    from agents.model_based import ModelBasedController

    return ModelBasedController()


def residual_action(base, action, scale: float = 1.0) -> np.ndarray:
    """The robot's action: the controller's plus ``scale`` x the policy's, clipped to [-1, 1]
    (in float64: the controller's float32 command plus a zero action is the command itself, and
    a scale of 1 leaves the policy's action's bits as they are)."""
    return np.clip(np.asarray(base, np.float64) + scale * np.asarray(action, np.float64), -1.0, 1.0)


class ModelBasedResidual(VecEnvWrapper):
    """``venv`` driven by the model-based controller plus ``SCALE`` x the actions given (one
    controller per env, reset with its env's episodes)."""

    SCALE = 1.0  # the residual's authority: the most it moves a command (the action box is [-1, 1])

    def __init__(self, venv):
        super().__init__(venv)
        self.views = robot_views(venv)
        self.controllers = [make_controller() for _ in self.views]
        self._obs = None

    def reset(self):
        self._obs = self.venv.reset()
        for c, v in zip(self.controllers, self.views):
            c.reset(v)
        return self._obs

    def step_async(self, actions):
        base = [c(o, v) for c, o, v in zip(self.controllers, self._obs, self.views)]
        self.venv.step_async(residual_action(base, actions, self.SCALE))

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        for i in np.flatnonzero(dones).tolist():  # its env has reset: the new episode's controller
            self.controllers[i].reset(self.views[i])
        self._obs = obs
        return obs, rewards, dones, infos


class ModelBasedResidualCost(ModelBasedResidual):
    """:class:`ModelBasedResidual` whose training reward also charges the residual's size,
    ``RESIDUAL_COST`` x |action|^2 a step, so that PPO's updates leave the controller's
    command where it already scores (the v3 ladder's residual rungs, with PPO's ``target_kl``;
    the env's own reward, its ``info`` and the protocol's returns are untouched).

    From 600 k-step pilots of the residual told mu on GimBallIce-v3 (one seed each, 5
    evaluation episodes every 25 k steps): with no charge its deterministic policy went from
    the oracle's 1-2 cm and 0 % slipping to 3-5 cm and 4-10 % slipping within 150 k steps;
    with a charge of 1, or with log_std_init -3.5, likewise; with 10 and target_kl 0.01 it
    stayed at 1.5-2.6 cm and 0.1-2.6 % through 250 k steps. Not yet checked on the ladder."""

    RESIDUAL_COST = 10.0

    def step_async(self, actions):
        self._cost = self.RESIDUAL_COST * np.square(np.asarray(actions, np.float64)).sum(axis=1)
        super().step_async(actions)

    def step_wait(self):
        obs, rewards, dones, infos = super().step_wait()
        return obs, rewards - self._cost.astype(rewards.dtype), dones, infos


class ModelBasedResidualSmall(ModelBasedResidualCost):
    """:class:`ModelBasedResidualCost` with a residual of a tenth of the action box (``SCALE``
    0.1): the policy's exploration noise and any drift of its mean reach the robot at a tenth
    of their size (residual RL's usual bound on the correction, as Johannink et al. 2019 and
    Silver et al. 2018 scale theirs). On GimBallIce-v3 a tilt noise of 0.03 already makes the
    oracle slip 21 % of its time (docs/baselines.md), so PPO's noise of 0.135 on an unscaled
    residual is what its updates learn to make up for.

    The v3 residual rungs' wrapper. A pilot, told mu on GimBallIce-v3, seed 0, 1 M steps
    (``agents/hyperparams/ppo_residual.yml``'s entry with this wrapper): 100 % success in every
    cell of the test protocol (``python -m agents.evaluate --protocol test``), as the oracle;
    ModelBasedResidualCost's recorded run of the same seed succeeded in 59 % of them."""

    SCALE = 0.1
