rule: highest success rate of each run's final model on the validation set (the test
  protocol's cells on the validation seeds), ties broken by mean return
validation_seeds_from: 500000000
episodes_per_cell: 3
runs:
- run: runs/baselines/fast_v3_lstm/s0-d9be980291e7/ppo_lstm/GimBallFast-v3_5
  seed: 0
  success: 0.2778
  return_mean: -149.8
  episodes: 54
- run: runs/baselines/fast_v3_lstm/s1-85cf287c878c/ppo_lstm/GimBallFast-v3_1
  seed: 1
  success: 0.2222
  return_mean: 267.29
  episodes: 54
- run: runs/baselines/fast_v3_lstm/s2-56f646df72e3/ppo_lstm/GimBallFast-v3_1
  seed: 2
  success: 0.4259
  return_mean: 62.29
  episodes: 54
shipped: runs/baselines/fast_v3_lstm/s2-56f646df72e3/ppo_lstm/GimBallFast-v3_1
