algo: ppo_lstm
env: GimBallIce-v3
env_kwargs: null
log_folder: agents
n_envs: 8
n_timesteps: 1000000
seed: 0
trained_agent: ''
