baseline: oracle_fast_v3
label: oracle (model-based, plans with the profile), GimBallFast-v3
seed: null
hash: a87420bf7fa77863eb2e7880ae62eec3b8b44d9cb15a056d8f2a91f68057b058
train_hash: 43c1fec031750469b729654965c17a390a62bebfe8c215b13e962b755aac5d0e
config:
  env_id: GimBallFast-v3
  env_kwargs: {}
  registered_kwargs:
    contact_model:
    - point
    - patch
    friction:
    - 0.05
    - 1.0
    target_speed: 1.0
    max_curvature: 1.0
    reward_form: progress
    reward_speed: reference
    slip_weight: 5.0
    slipping_weight: 1.0
    lag_weight: 1.0
    lag_form: share+final
    termination_weight: 10.0
    timestep: 0.004166666666666667
    integrator: RK4
    frame_skip: 12
  controller: model-based
  protocol:
    version: 2
    episodes: 5
commit: 77073a0ee6fee4655190ebe8d29b1bc8e03330e2
versions:
  python: 3.11.7
  gymnasium: 1.4.0
  mujoco: 4.2.0
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  torch: 2.13.0+cpu
  numpy: 2.4.6
protocol_wall_seconds: 11.6
