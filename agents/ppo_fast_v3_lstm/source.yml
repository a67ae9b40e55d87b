manifest: agents/baselines.yml
baseline: fast_v3_lstm
label: RecurrentPPO, LSTM, GimBallFast-v3
seed: 1
run_hash: a0db36a2b40f6675ec7e7f2dddb64027a683365c3c96b6ea85acc8347ffd6e1d
train_hash: 85cf287c878c6cdd6642225f4ae74401ab06daa10d9c5ef177a469b3a5264fe5
commit: 03eaab0ce684c337211b4b0be4880b8d21cc3411
record: benchmarks/results/baselines/fast_v3_lstm/s1-a0db36a2b40f
candidate_seeds:
- 1
seeds_left_out:
  0: its run folder (the model) is not here
  2: not trained yet
