rule: highest success rate of each run's final model on the validation set (the test
  protocol's cells on the validation seeds), ties broken by mean return
validation_seeds_from: 500000000
episodes_per_cell: 3
runs:
- run: runs/baselines/ice_v2_lstm/s1-950438dd6184/ppo_lstm/GimBallIce-v2_1
  seed: 1
  success: 0.5741
  return_mean: 1403.82
  episodes: 54
- run: runs/baselines/ice_v2_lstm/s2-03dc678e5eb9/ppo_lstm/GimBallIce-v2_1
  seed: 2
  success: 0.7222
  return_mean: 1419.43
  episodes: 54
shipped: runs/baselines/ice_v2_lstm/s2-03dc678e5eb9/ppo_lstm/GimBallIce-v2_1
