# Recurrent PPO (sb3-contrib RecurrentPPO, an LSTM policy) in rl-baselines3-zoo's format:
#   python train.py --algo ppo_lstm --env-id GimBallIce-v0 --env-kwargs slip_weight=30
#   python -m rl_zoo3.train --algo ppo_lstm --env GimBallIce-v0 --gym-packages gimball_env -conf agents/hyperparams/ppo_lstm.yml
# The PPO entry's values (agents/hyperparams/ppo.yml) with a 64-unit LSTM on the actor and an
# MLP critic (enable_critic_lstm=False): a critic with its own LSTM (sb3-contrib's default)
# trains at 0.25 of the blind MLP's steps/s on this project's 2-core machine, this one at 0.41
# (python benchmarks/memory_policy_speed.py -> benchmarks/results/memory_policy_speed.md).
GimBallIce-v0: &lstm
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: 'MlpLstmPolicy'
  normalize: "dict(norm_obs=True, norm_reward=True, gamma=0.99)"
  n_steps: 512
  batch_size: 256
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  clip_range: 0.2
  max_grad_norm: 0.5
  vf_coef: 0.5
  policy_kwargs: "dict(log_std_init=-1.0, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[128, 128], vf=[128, 128]), lstm_hidden_size=64, n_lstm_layers=1, enable_critic_lstm=False, shared_lstm=False)"
GimBallFast-v0:
  <<: *lstm
GimBall-v0:
  <<: *lstm
  n_timesteps: !!float 3e5
GimBallFast-v1:
  <<: *lstm
GimBallIce-v1:
  <<: *lstm
# v2: the v1 tasks with the progress reward following the profile in time
GimBallFast-v2:
  <<: *lstm
GimBallIce-v2:
  <<: *lstm
# v3: the PPO entry's linear learning-rate decay (agents/hyperparams/ppo.yml)
GimBallFast-v3: &lstm_v3
  <<: *lstm
  learning_rate: lin_3e-4
GimBallIce-v3:
  <<: *lstm_v3
