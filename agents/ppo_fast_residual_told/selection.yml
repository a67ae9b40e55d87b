rule: highest success rate of each run's final model on the validation set (the test
  protocol's cells on the validation seeds), ties broken by mean return
validation_seeds_from: 500000000
episodes_per_cell: 3
runs:
- run: runs/baselines/fast_v2_residual_told/s0-6eb1f227cbd8/ppo/GimBallFast-v2_1
  seed: 0
  success: 1.0
  return_mean: 1479.35
  episodes: 54
- run: runs/baselines/fast_v2_residual_told/s1-82ccbabe7f43/ppo/GimBallFast-v2_1
  seed: 1
  success: 0.9074
  return_mean: 1468.92
  episodes: 54
- run: runs/baselines/fast_v2_residual_told/s2-d8e45d5674bb/ppo/GimBallFast-v2_1
  seed: 2
  success: 0.7778
  return_mean: 1451.46
  episodes: 54
shipped: runs/baselines/fast_v2_residual_told/s0-6eb1f227cbd8/ppo/GimBallFast-v2_1
