manifest: agents/baselines.yml
baseline: ice_v2_blind
label: PPO, blind MLP, GimBallIce-v2
seed: 2
run_hash: 4e85010fbc7fc5135d2dc19a15af080cad1f9a1ab15a76fea8b273320265a8fe
train_hash: 8bde1bc1f5beb3d049aac40aa28c59bef56f00d7ab024fd085338f2d08851a4e
commit: 860840a41116abfbcd61d0f20a4c4887a379e1c8
record: benchmarks/results/baselines/ice_v2_blind/s2-4e85010fbc7f
