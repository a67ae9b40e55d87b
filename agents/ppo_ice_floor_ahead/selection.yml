rule: highest success rate of each run's final model on the validation set (the test
  protocol's cells on the validation seeds), ties broken by mean return
validation_seeds_from: 500000000
episodes_per_cell: 3
runs:
- run: runs/baselines/ice_v2_floor_ahead/s0-74b54cc095c1/ppo/GimBallIce-v2_1
  seed: 0
  success: 0.5556
  return_mean: 1420.01
  episodes: 54
- run: runs/baselines/ice_v2_floor_ahead/s1-23fab703dbee/ppo/GimBallIce-v2_1
  seed: 1
  success: 0.6296
  return_mean: 1407.99
  episodes: 54
- run: runs/baselines/ice_v2_floor_ahead/s2-02c326a83036/ppo/GimBallIce-v2_1
  seed: 2
  success: 0.0
  return_mean: 936.32
  episodes: 54
shipped: runs/baselines/ice_v2_floor_ahead/s1-23fab703dbee/ppo/GimBallIce-v2_1
