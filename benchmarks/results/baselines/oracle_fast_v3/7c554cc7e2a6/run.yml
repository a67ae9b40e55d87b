baseline: oracle_fast_v3
label: oracle (model-based, plans with the profile), GimBallFast-v3
seed: null
hash: 7c554cc7e2a63350505f74f5dfb5023a3d76a65d26e1a6fd0b06e62d913bb0f4
train_hash: a617ed0056d730c6794a3b9d84acc7dfd10416685dc4d8a1e2737440a0453d1d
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
    termination_weight: 10.0
    timestep: 0.004166666666666667
    integrator: RK4
    frame_skip: 12
  controller: model-based
  protocol:
    version: 2
    episodes: 5
commit: 9e26b0a9f8c9960c6612fa55d5ab9aa7e760ab66
versions:
  python: 3.11.7
  gymnasium: 1.4.0
  mujoco: 4.2.0
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  torch: 2.13.0+cpu
  numpy: 2.4.6
protocol_wall_seconds: 13.0
