manifest: agents/baselines.yml
baseline: fast_v3_residual_told
label: residual PPO over the model-based controller, told μ, GimBallFast-v3
seed: 0
run_hash: 1379d72236bdf0ee37932b0385b00c85d592a9414e287f69db3cb6055286b94e
train_hash: 74a924d899222c4a603720e80c0733be7a023c808c2b273f0674b38143c782f9
commit: 77073a0ee6fee4655190ebe8d29b1bc8e03330e2
record: benchmarks/results/baselines/fast_v3_residual_told/s0-1379d72236bd
