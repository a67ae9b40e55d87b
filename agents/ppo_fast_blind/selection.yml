rule: highest success rate of each run's final model on the validation set (the test
  protocol's cells on the validation seeds), ties broken by mean return
validation_seeds_from: 500000000
episodes_per_cell: 3
runs:
- run: runs/baselines/fast_v2_blind/s0-7bfcb2c0f4c9/ppo/GimBallFast-v2_1
  seed: 0
  success: 0.0
  return_mean: 980.46
  episodes: 54
- run: runs/baselines/fast_v2_blind/s1-816c1494da13/ppo/GimBallFast-v2_1
  seed: 1
  success: 0.8889
  return_mean: 1439.76
  episodes: 54
- run: agents/ppo_fast_blind (as shipped before this choice)
  seed: 2
  success: 1.0
  return_mean: 1465.67
  episodes: 54
shipped: agents/ppo_fast_blind (as shipped before this choice)
