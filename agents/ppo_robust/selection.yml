rule: highest success rate of each run's best model on the validation set (the test
  protocol's cells on the validation seeds), ties broken by mean return
validation_seeds_from: 500000000
episodes_per_cell: 3
runs:
- run: agents/ppo_robust (as shipped before this choice)
  seed: 12
  success: 0.7963
  return_mean: 1432.41
  episodes: 54
- run: runs/robust_s13/ppo/GimBall-v0_1
  seed: 13
  success: 0.8148
  return_mean: 1413.56
  episodes: 54
- run: runs/robust_s15/ppo/GimBall-v0_1
  seed: 15
  success: 0.7593
  return_mean: 1414.8
  episodes: 54
shipped: runs/robust_s13/ppo/GimBall-v0_1
