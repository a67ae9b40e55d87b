algo: ppo
env: GimBall-v0
env_kwargs:
  contact_model: patch
log_folder: agents
n_envs: 8
n_timesteps: 1000000
seed: 2
trained_agent: ''
