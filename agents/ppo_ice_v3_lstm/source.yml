manifest: agents/baselines.yml
baseline: ice_v3_lstm
label: RecurrentPPO, LSTM, GimBallIce-v3, from the fast task's run
seed: 0
run_hash: ab965e95804d9087f55b6434253acd93a03dec69105da2ec3bc7996ae412bba7
train_hash: bcb2b713471b4bf0d0ad21c2a2a8414e9e1b8b13ff5e95c2aa2556fa47198e8e
commit: 5c5c137dcea76c1b5ab6104962cca763197ec488+dirty
record: benchmarks/results/baselines/ice_v3_lstm/s0-ab965e95804d
candidate_seeds:
- 0
seeds_left_out:
  1: its run folder (the model) is not here
  2: its run folder (the model) is not here
