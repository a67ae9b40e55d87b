"""GimBall: a MuJoCo simulator and RL benchmark of a pendulum-driven spherical robot."""

from gymnasium.envs.registration import register

from gimball_env.params import V3_SIM, ContactParams, RobotParams, SimParams

__version__ = "0.1.0"

from gimball_env.task import DEFAULT_EPISODE_STEPS as MAX_EPISODE_STEPS  # 30 s at the default dt = 0.05 s

# The fast, tight task where friction binds (the friction-robust baselines' task): 1 m/s on
# paths of curvature up to 1/m, either contact model and mu in [0.05, 1] drawn per episode.
FAST_KWARGS = {"contact_model": ("point", "patch"), "friction": (0.05, 1.0), "target_speed": 1.0, "max_curvature": 1.0}
# ... with one to three low-friction zones per episode near the path, mu not observed.
ICE_KWARGS = {**FAST_KWARGS, "friction_zones": "random"}

# v1: the same tasks with the progress reward paid against the feasible speed profile under the
# robot (gimball_env.reference) instead of the fixed target speed
FAST_V1_KWARGS = {**FAST_KWARGS, "reward_speed": "reference"}
ICE_V1_KWARGS = {**ICE_KWARGS, "reward_speed": "reference"}
# v2: paid against the speed of the profile's reference point at the episode's time (the schedule
# the profile sets), because under the robot the from-rest profile is 0 at the path's start: a v1
# robot that never moves earns the whole progress term (1499 of the 1500 an episode can pay; the
# v1 PPO runs of the ladder learnt exactly that, tests/test_reward.py)
FAST_V2_KWARGS = {**FAST_KWARGS, "reward_speed": "schedule"}
ICE_V2_KWARGS = {**ICE_KWARGS, "reward_speed": "schedule"}

# v3: a reward whose return is protocol v2's score (gimball_env.scoring.reward_terms). The v2 reward
# paid cross-track and heading to a robot standing on the path (two thirds of the oracle's return)
# and asked a robot behind its reference for the reference's speed on the floor ahead. v3's one
# income is the distance gained along the path, up to the feasible profile's speed at the robot's
# own position (overspeed costs), lost on a step spent slipping; tracking and heading are costs;
# the lag behind 90 % of the reference distance (the success rule's share) costs each step (the
# share of it short) and at the end (its final shortfall, as a potential's rise: lag_form
# "share+final"; capped flat at 2 m a step, PPO from scratch stood still); an
# early end costs a fixed charge and every cost of standing still there to the horizon
# (benchmarks/reward_order.py: the ordering).
V3_REWARD = {
    "reward_form": "progress",
    "reward_speed": "reference",
    "slip_weight": 5.0,
    "slipping_weight": 1.0,
    "lag_weight": 1.0,
    "lag_form": "share+final",
    "termination_weight": 10.0,
}
# ... stepped with RK4 at 50/12 ms, 12 substeps an env step (gimball_env.params.V3_SIM: 2.1x less
# physics per step than 2 ms at the same 50 ms dt)
V3_STEP = {"timestep": V3_SIM.timestep, "integrator": V3_SIM.integrator, "frame_skip": round(0.05 / V3_SIM.timestep)}
FAST_V3_KWARGS = {**FAST_KWARGS, **V3_REWARD, **V3_STEP}
ICE_V3_KWARGS = {**ICE_KWARGS, **V3_REWARD, **V3_STEP}

for _id, _kwargs in (
    ("GimBall-v0", {}),
    ("GimBallFast-v0", FAST_KWARGS),
    ("GimBallIce-v0", ICE_KWARGS),
    ("GimBallFast-v1", FAST_V1_KWARGS),
    ("GimBallIce-v1", ICE_V1_KWARGS),
    ("GimBallFast-v2", FAST_V2_KWARGS),
    ("GimBallIce-v2", ICE_V2_KWARGS),
    ("GimBallFast-v3", FAST_V3_KWARGS),
    ("GimBallIce-v3", ICE_V3_KWARGS),
):
    register(
        id=_id,
        entry_point="gimball_env.env:GimBallEnv",
        vector_entry_point="gimball_env.vector:GimBallVectorEnv",  # gym.make_vec(..., vectorization_mode="vector_entry_point")
        max_episode_steps=MAX_EPISODE_STEPS,
        kwargs=_kwargs,
    )

__all__ = ["ContactParams", "RobotParams", "SimParams", "MAX_EPISODE_STEPS"]
