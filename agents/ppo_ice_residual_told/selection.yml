rule: highest success rate of each run's final model on the validation set (the test
  protocol's cells on the validation seeds), ties broken by mean return
validation_seeds_from: 500000000
episodes_per_cell: 3
runs:
- run: runs/baselines/ice_v2_residual_told/s0-2e3ca05388fa/ppo/GimBallIce-v2_1
  seed: 0
  success: 0.3333
  return_mean: 1181.32
  episodes: 54
- run: runs/baselines/ice_v2_residual_told/s1-82fc3f47aa69/ppo/GimBallIce-v2_1
  seed: 1
  success: 0.5
  return_mean: 1328.91
  episodes: 54
- run: runs/baselines/ice_v2_residual_told/s2-a522a884ed89/ppo/GimBallIce-v2_1
  seed: 2
  success: 0.4259
  return_mean: 1216.92
  episodes: 54
shipped: runs/baselines/ice_v2_residual_told/s1-82fc3f47aa69/ppo/GimBallIce-v2_1
