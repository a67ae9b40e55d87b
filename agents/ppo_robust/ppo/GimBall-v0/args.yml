algo: ppo
env: GimBall-v0
env_kwargs:
  contact_model:
  - point
  - patch
  friction:
  - 0.05
  - 1.0
  max_curvature: 1.0
  observe_friction: true
  slip_weight: 30
  target_speed: 1.0
log_folder: agents
n_envs: 8
n_timesteps: 1500000
seed: 13
trained_agent: ''
