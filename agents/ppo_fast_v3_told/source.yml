manifest: agents/baselines.yml
baseline: fast_v3_told
label: PPO told μ, GimBallFast-v3
seed: 2
run_hash: 926f8ea99a6593b2e66f447188071fffdc2b035257eccff80dfc21afd3329249
train_hash: 3999b007b63a0c034f6993447dae08cf99264c8fe80f035a498e46495714c4fe
commit: be5329f567b9d6d102e407a298c7f5af0f064b2a
record: benchmarks/results/baselines/fast_v3_told/s2-926f8ea99a65
candidate_seeds:
- 2
seeds_left_out:
  0: its run folder (the model) is not here
  1: its run folder (the model) is not here
