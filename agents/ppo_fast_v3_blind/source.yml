manifest: agents/baselines.yml
baseline: fast_v3_blind
label: PPO, blind MLP, GimBallFast-v3
seed: 2
run_hash: 79ed5395f4ed352070b8412823ba94b842ad521d5d9586d4ded0f93fcda56048
train_hash: 45229699dd22c2d67a67f0f084d076a3ca4c799e96afebddcbc58040ca644e5a
commit: b291f814f46465a29e77d7dbaca129506890a79a
record: benchmarks/results/baselines/fast_v3_blind/s2-79ed5395f4ed
candidate_seeds:
- 2
seeds_left_out:
  0: its run folder (the model) is not here
  1: its run folder (the model) is not here
