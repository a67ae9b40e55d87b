algo: ppo_lstm
env: GimBallFast-v3
env_kwargs: null
log_folder: agents
n_envs: 8
n_timesteps: 1000000
seed: 2
trained_agent: ''
