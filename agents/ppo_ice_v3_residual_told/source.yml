manifest: agents/baselines.yml
baseline: ice_v3_residual_told
label: residual PPO over the model-based controller, told μ, GimBallIce-v3
seed: 1
run_hash: f6242c782e5ff4d7096fa04266fbf46b84c929648f2421f140e47e287edb152a
train_hash: 213c9ca4097d777c3eeb53b77ff1591526c8f17dc802e9bbd363f23eeadb5c80
commit: 7ac8f2c3f603c7bdc7f90fd3cf3c1488b541cc3e
record: benchmarks/results/baselines/ice_v3_residual_told/s1-f6242c782e5f
