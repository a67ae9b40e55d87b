rule: highest success rate of each run's final model on the validation set (the test
  protocol's cells on the validation seeds), ties broken by mean return
validation_seeds_from: 500000000
episodes_per_cell: 3
runs:
- run: runs/baselines/ice_v2_told/s0-fed13d39042e/ppo/GimBallIce-v2_1
  seed: 0
  success: 0.3704
  return_mean: 1385.07
  episodes: 54
- run: runs/baselines/ice_v2_told/s1-1bbf6db51339/ppo/GimBallIce-v2_1
  seed: 1
  success: 0.2037
  return_mean: 1299.56
  episodes: 54
- run: runs/baselines/ice_v2_told/s2-77d57494007a/ppo/GimBallIce-v2_1
  seed: 2
  success: 0.0
  return_mean: 978.62
  episodes: 54
shipped: runs/baselines/ice_v2_told/s0-fed13d39042e/ppo/GimBallIce-v2_1
