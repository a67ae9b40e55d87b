rule: highest success rate of each run's final model on the validation set (the test
  protocol's cells on the validation seeds), ties broken by mean return
validation_seeds_from: 500000000
episodes_per_cell: 3
runs:
- run: runs/baselines/fast_v2_floor_ahead/s0-70cbdf9b44a5/ppo/GimBallFast-v2_1
  seed: 0
  success: 0.9074
  return_mean: 1462.58
  episodes: 54
- run: runs/baselines/fast_v2_floor_ahead/s1-3cba08ed26f0/ppo/GimBallFast-v2_1
  seed: 1
  success: 0.9444
  return_mean: 1431.49
  episodes: 54
- run: runs/baselines/fast_v2_floor_ahead/s2-0e5df9b45d34/ppo/GimBallFast-v2_1
  seed: 2
  success: 0.4815
  return_mean: 1278.59
  episodes: 54
shipped: runs/baselines/fast_v2_floor_ahead/s1-3cba08ed26f0/ppo/GimBallFast-v2_1
