baseline: oracle_ice_v2
label: oracle (model-based, plans with the profile), GimBallIce-v2
seed: null
hash: 9811f9a3515025d6c7d247a6e894d32b543240386c5c34086e69543cda0675bd
train_hash: 818394283617b00eb1596ffb2594d93fc4e46cfa24942f22692d9bb55736ab1d
config:
  env_id: GimBallIce-v2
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
protocol_wall_seconds: 69.5
