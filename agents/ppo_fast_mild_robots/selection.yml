rule: highest success rate of each run's final model on the validation set (the test
  protocol's cells on the validation seeds), ties broken by mean return
validation_seeds_from: 500000000
episodes_per_cell: 3
runs:
- run: runs/baselines/fast_v2_floor_ahead_mild/s0-f5bccd6c0379/ppo/GimBallFast-v2_1
  seed: 0
  success: 0.8704
  return_mean: 1449.77
  episodes: 54
- run: runs/baselines/fast_v2_floor_ahead_mild/s1-d32dde37f3dd/ppo/GimBallFast-v2_1
  seed: 1
  success: 0.8704
  return_mean: 1432.38
  episodes: 54
- run: runs/baselines/fast_v2_floor_ahead_mild/s2-91dedae8422a/ppo/GimBallFast-v2_1
  seed: 2
  success: 0.9074
  return_mean: 1466.79
  episodes: 54
shipped: runs/baselines/fast_v2_floor_ahead_mild/s2-91dedae8422a/ppo/GimBallFast-v2_1
