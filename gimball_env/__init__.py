"""GimBall: a MuJoCo simulator and RL benchmark of a pendulum-driven spherical robot."""

from gymnasium.envs.registration import register

from gimball_env.params import ContactParams, RobotParams, SimParams

__version__ = "0.1.0"

from gimball_env.task import DEFAULT_EPISODE_STEPS as MAX_EPISODE_STEPS  # 30 s at the default dt = 0.05 s

register(
    id="GimBall-v0",
    entry_point="gimball_env.env:GimBallEnv",
    vector_entry_point="gimball_env.vector:GimBallVectorEnv",  # gym.make_vec(..., vectorization_mode="vector_entry_point")
    max_episode_steps=MAX_EPISODE_STEPS,
)

__all__ = ["ContactParams", "RobotParams", "SimParams", "MAX_EPISODE_STEPS"]
