baseline: oracle_fast_v2
label: oracle (model-based, plans with the profile), GimBallFast-v2
seed: null
hash: 06ce7c6de54da1374b0a68edafdf3bb1210a18c2b324e51d67d5c5ede7a5fcce
train_hash: 65e04f9d1f265b815a93dd4e01095dcada0c914a6c4091095f4aaa0fe6686368
config:
  env_id: GimBallFast-v2
  env_kwargs: {}
  controller: model-based
  protocol:
    version: 2
    episodes: 5
    robots:
    - nominal
    - perturbed
commit: e0efd06c93064456e3e8bedb49702bc7bce5da23
versions:
  python: 3.11.7
  gymnasium: 1.4.0
  mujoco: 4.1.0
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  torch: 2.13.0+cpu
  numpy: 2.4.6
protocol_wall_seconds: 119.3
