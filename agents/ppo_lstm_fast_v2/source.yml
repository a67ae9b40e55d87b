manifest: agents/baselines.yml
baseline: fast_v2_lstm
label: RecurrentPPO, LSTM, GimBallFast-v2
seed: 0
run_hash: d477d75c927e15632386742f04bf1979845324f831079c3afe5e6b5a84a1e706
train_hash: e2e46554dac6befd86b745f049eb8d70dd5360e6840b64815b1e62cc564e8344
commit: 16fa8362c4ac27e3f196cf081f3cf58937bd7461
record: benchmarks/results/baselines/fast_v2_lstm/s0-d477d75c927e
candidate_seeds:
- 0
seeds_left_out:
  1: its run folder (the model) is not here
  2: its run folder (the model) is not here
