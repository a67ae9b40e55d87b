baseline: oracle_ice_v3
label: oracle (model-based, plans with the profile), GimBallIce-v3
seed: null
hash: 5dbbf791387e33dbfb4f395ebc6e47c921b4cb4f2e7fb21c66b29085846e0bba
train_hash: 81120d99a22f3a96c548239e7e7fdea345136980878b3ec6c21bb9e57d11a9df
config:
  env_id: GimBallIce-v3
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
    friction_zones: random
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
protocol_wall_seconds: 25.3
