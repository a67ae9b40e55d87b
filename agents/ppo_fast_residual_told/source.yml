manifest: agents/baselines.yml
baseline: fast_v2_residual_told
label: residual PPO over the model-based controller, told μ, GimBallFast-v2
seed: 0
run_hash: aa2489edc26d6a05c534b37bd95ceda9349c3af4b67def259e1295d0bc3a1a88
train_hash: 6eb1f227cbd805233984db9a5afcc2c0adbedc8f9979f0855558590c7d7e28ee
commit: 5a507d72aaa6fcc229cae79af6e3a20e09197626
record: benchmarks/results/baselines/fast_v2_residual_told/s0-aa2489edc26d
