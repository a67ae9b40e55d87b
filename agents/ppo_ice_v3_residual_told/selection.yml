rule: highest success rate of each run's final model on the validation set (the test
  protocol's cells on the validation seeds), ties broken by mean return
validation_seeds_from: 500000000
episodes_per_cell: 3
runs:
- run: runs/baselines/ice_v3_residual_told/s0-7e7a51e67816/ppo/GimBallIce-v3_1
  seed: 0
  success: 1.0
  return_mean: 501.09
  episodes: 54
- run: runs/baselines/ice_v3_residual_told/s1-213c9ca4097d/ppo/GimBallIce-v3_1
  seed: 1
  success: 1.0
  return_mean: 505.94
  episodes: 54
- run: runs/baselines/ice_v3_residual_told/s2-58fa2f16e26c/ppo/GimBallIce-v3_1
  seed: 2
  success: 1.0
  return_mean: 503.85
  episodes: 54
shipped: runs/baselines/ice_v3_residual_told/s1-213c9ca4097d/ppo/GimBallIce-v3_1
