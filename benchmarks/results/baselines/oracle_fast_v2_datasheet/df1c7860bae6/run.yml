baseline: oracle_fast_v2_datasheet
label: oracle planning with the nominal robot (the datasheet), GimBallFast-v2
seed: null
hash: df1c7860bae642cfad21bd9ae5e6947d7d70efb7212b531dbb51b7d892eeb875
train_hash: bbfba05f7d77c2ee4d7aee6801fb07875399cdf88782a84dd4e3661bc3ee4c3f
config:
  env_id: GimBallFast-v2
  env_kwargs: {}
  controller: model-based-nominal
  protocol:
    version: 2
    episodes: 5
    robots:
    - nominal
    - perturbed
commit: 134e21dbbe6f9b0548d5136a889bb572866e4e21
versions:
  python: 3.11.7
  gymnasium: 1.4.0
  mujoco: 4.1.0
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  torch: 2.13.0+cpu
  numpy: 2.4.6
protocol_wall_seconds: 81.1
