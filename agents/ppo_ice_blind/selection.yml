rule: highest success rate of each run's final model on the validation set (the test
  protocol's cells on the validation seeds), ties broken by mean return
validation_seeds_from: 500000000
episodes_per_cell: 3
runs:
- run: runs/baselines/ice_v2_blind/s0-c0ef01f63310/ppo/GimBallIce-v2_1
  seed: 0
  success: 0.0
  return_mean: 939.88
  episodes: 54
- run: runs/baselines/ice_v2_blind/s1-8cde1a8c287b/ppo/GimBallIce-v2_1
  seed: 1
  success: 0.2222
  return_mean: 1399.86
  episodes: 54
- run: agents/ppo_ice_blind (as shipped before this choice)
  seed: 2
  success: 0.6111
  return_mean: 1428.29
  episodes: 54
shipped: agents/ppo_ice_blind (as shipped before this choice)
