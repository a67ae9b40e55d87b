"""PPO baselines, the model-based controller and their evaluation for GimBall-v0."""
