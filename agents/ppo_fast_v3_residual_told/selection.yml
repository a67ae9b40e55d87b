rule: highest success rate of each run's final model on the validation set (the test
  protocol's cells on the validation seeds), ties broken by mean return
validation_seeds_from: 500000000
episodes_per_cell: 3
runs:
- run: runs/baselines/fast_v3_residual_told/s0-74a924d89922/ppo/GimBallFast-v3_1
  seed: 0
  success: 1.0
  return_mean: 512.97
  episodes: 54
- run: runs/baselines/fast_v3_residual_told/s1-e015ed175d02/ppo/GimBallFast-v3_2
  seed: 1
  success: 1.0
  return_mean: 512.05
  episodes: 54
- run: runs/baselines/fast_v3_residual_told/s2-1587ddd4697d/ppo/GimBallFast-v3_1
  seed: 2
  success: 1.0
  return_mean: 512.15
  episodes: 54
shipped: runs/baselines/fast_v3_residual_told/s0-74a924d89922/ppo/GimBallFast-v3_1
