manifest: agents/baselines.yml
baseline: ice_v3_floor_ahead
label: PPO, floor ahead, GimBallIce-v3, from the fast task's run
seed: 2
run_hash: 228b5e000f239f32eadee9866adf4bafd9fd9e2696b232ce43b70b7d3d98c7fe
train_hash: 2c753ab63efeaff79e26748c7f97320a9c2a454e918da6999fcd2fea3a9e36f4
commit: be5329f567b9d6d102e407a298c7f5af0f064b2a
record: benchmarks/results/baselines/ice_v3_floor_ahead/s2-228b5e000f23
candidate_seeds:
- 2
seeds_left_out:
  0: its run folder (the model) is not here
  1: its run folder (the model) is not here
