# PPO hyperparameters for GimBall, in rl-baselines3-zoo's format (keyed by env id):
#   python train.py                                   (this project's entry point)
#   python -m rl_zoo3.train --algo ppo --env GimBall-v0 --gym-packages gimball_env -conf agents/hyperparams/ppo.yml
GimBall-v0: &gimball
  n_envs: 8
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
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
  policy_kwargs: "dict(log_std_init=-1.0, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[128, 128], vf=[128, 128]))"

# The fast, tight tasks (where friction binds): the same PPO, 1M steps as the shipped
# friction-robust baselines (ppo_robust, ppo_robust_blind) were trained for.
GimBallFast-v0:
  <<: *gimball
  n_timesteps: !!float 1e6
GimBallIce-v0:
  <<: *gimball
  n_timesteps: !!float 1e6
# v1: the same tasks with the progress reward paid against the feasible speed profile
GimBallFast-v1:
  <<: *gimball
  n_timesteps: !!float 1e6
GimBallIce-v1:
  <<: *gimball
  n_timesteps: !!float 1e6
# v2: the v1 tasks with the progress reward following the profile in time
GimBallFast-v2:
  <<: *gimball
  n_timesteps: !!float 1e6
GimBallIce-v2:
  <<: *gimball
  n_timesteps: !!float 1e6
# v3: the reward whose return is the score. The learning rate decays linearly to 0 (the zoo's
# lin_ schedule): on GimBallFast-v3 told mu, seeds 0 and 1, the final models' test success rose
# from 44 % / 52 % (a constant 3e-4) to 81 % / 71 % (docs/baselines.md, "The v3 learning rate").
GimBallFast-v3: &v3
  <<: *gimball
  n_timesteps: !!float 1e6
  learning_rate: lin_3e-4
GimBallIce-v3:
  <<: *v3
