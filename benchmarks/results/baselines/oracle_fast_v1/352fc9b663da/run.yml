baseline: oracle_fast_v1
label: oracle (model-based, plans with the profile), GimBallFast-v1
seed: null
hash: 352fc9b663dae62f0a6f06cde3515fccc617bc9e6af277349e3812f84f46464d
train_hash: be16df537d67fc100e791451f751230ee2379af982d9ae827be3de4681fa7b04
config:
  env_id: GimBallFast-v1
  env_kwargs: {}
  controller: model-based
  protocol:
    version: 2
    episodes: 5
commit: 0e977db5d146a51ccc63732e6aac74a59fc54e3f
versions:
  python: 3.11.7
  gymnasium: 1.4.0
  mujoco: 4.1.0
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  torch: 2.13.0+cpu
  numpy: 2.4.6
protocol_wall_seconds: 28.8
