baseline: oracle_ice_v3
label: oracle (model-based, plans with the profile), GimBallIce-v3
seed: null
hash: 3a7009523a4bceddad88867fe24e3db6396f92007a2ee6a502251638ea4f23d8
train_hash: bdc3e348cd3f9739a93677733480e1a19b81abc19564586242b83b7cfa0b791a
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
protocol_wall_seconds: 23.6
