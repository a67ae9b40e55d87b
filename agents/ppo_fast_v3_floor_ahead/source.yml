manifest: agents/baselines.yml
baseline: fast_v3_floor_ahead
label: PPO, floor ahead, GimBallFast-v3
seed: 2
run_hash: f75e7d480beeaba61b03cb5174ff5418a302891da0ff13153f300f6981a49531
train_hash: e254b157e1fc6f0bf0f4fcd2638e1d772cbf9c1997adaeffaeb33232cbe1bc80
commit: be5329f567b9d6d102e407a298c7f5af0f064b2a
record: benchmarks/results/baselines/fast_v3_floor_ahead/s2-f75e7d480bee
candidate_seeds:
- 2
seeds_left_out:
  0: its run folder (the model) is not here
  1: its run folder (the model) is not here
