manifest: agents/baselines.yml
baseline: ice_v3_told
label: PPO told μ, GimBallIce-v3, from the fast task's run
seed: 2
run_hash: 1f6c976d6c87cd2c1d8815bc3b6d38bcd5d4e439109118f96f00d0a1c8894ba3
train_hash: 99bd194bbf69f76bc9b2138652ec698a38512bb6499fcd972a11bd439b3858db
commit: 03eaab0ce684c337211b4b0be4880b8d21cc3411+dirty
record: benchmarks/results/baselines/ice_v3_told/s2-1f6c976d6c87
candidate_seeds:
- 2
seeds_left_out:
  0: its run folder (the model) is not here
  1: its run folder (the model) is not here
