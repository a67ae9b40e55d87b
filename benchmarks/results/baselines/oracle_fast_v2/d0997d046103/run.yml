baseline: oracle_fast_v2
label: oracle (model-based, plans with the profile), GimBallFast-v2
seed: null
hash: d0997d0461033472fd57baa04199ee7ba8b8d1a8d03ca48c7b20c3e2fa226fde
train_hash: 65e04f9d1f265b815a93dd4e01095dcada0c914a6c4091095f4aaa0fe6686368
config:
  env_id: GimBallFast-v2
  env_kwargs: {}
  controller: model-based
  protocol:
    version: 2
    episodes: 5
commit: 27c3bd0bd278b618d50cffb666859093a2e6f5dc
versions:
  python: 3.11.7
  gymnasium: 1.4.0
  mujoco: 4.1.0
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  torch: 2.13.0+cpu
  numpy: 2.4.6
protocol_wall_seconds: 28.9
