rule: highest success rate of each run's final model on the validation set (the test
  protocol's cells on the validation seeds), ties broken by mean return
validation_seeds_from: 500000000
episodes_per_cell: 3
runs:
- run: runs/baselines/fast_v2_told/s0-4a084394fd56/ppo/GimBallFast-v2_1
  seed: 0
  success: 0.9259
  return_mean: 1466.25
  episodes: 54
- run: runs/baselines/fast_v2_told/s1-02d2a44e6c04/ppo/GimBallFast-v2_1
  seed: 1
  success: 0.9074
  return_mean: 1458.23
  episodes: 54
- run: agents/ppo_fast_told (as shipped before this choice)
  seed: 2
  success: 0.8704
  return_mean: 1465.2
  episodes: 54
shipped: runs/baselines/fast_v2_told/s0-4a084394fd56/ppo/GimBallFast-v2_1
