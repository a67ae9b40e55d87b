baseline: oracle_ice_v1
label: oracle (model-based, plans with the profile), GimBallIce-v1
seed: null
hash: 948eafd283b3dc17418f5b4c124c1f3bb47d7b5dfc19906c88fffb5f86510439
train_hash: 0ba1e2330673f9adfde61673bb7c0201e2f9921808fa4c7b9fbd06e7a5d4056a
config:
  env_id: GimBallIce-v1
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
protocol_wall_seconds: 66.1
