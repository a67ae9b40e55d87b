algo: ppo_lstm
env: GimBallIce-v0
env_kwargs:
  slip_weight: 30
log_folder: agents
n_envs: 8
n_timesteps: 500000
seed: 1
trained_agent: ''
