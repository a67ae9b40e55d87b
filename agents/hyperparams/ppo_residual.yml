# PPO as a residual over the model-based controller (agents/residual.py): the robot gets the
# controller's action plus the policy's, clipped. The zoo's vec_env_wrapper key wraps the
# envs below VecNormalize, as rl_zoo3 does; otherwise agents/hyperparams/ppo.yml's entry, with
# the policy's initial action noise smaller (log_std_init -2: a std of 0.14 around the
# controller's command, where the MLP from scratch starts at 0.37 around zero).
#   python train.py --env-id GimBallFast-v1 --hyperparams agents/hyperparams/ppo_residual.yml --env-kwargs observe_friction=True
GimBallFast-v1: &residual
  n_envs: 8
  n_timesteps: !!float 1e6
  vec_env_wrapper: agents.residual.ModelBasedResidual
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
  policy_kwargs: "dict(log_std_init=-2.0, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[128, 128], vf=[128, 128]))"
GimBallIce-v1:
  <<: *residual
GimBall-v0:
  <<: *residual
  n_timesteps: !!float 3e5
# v2: the v1 tasks with the progress reward following the profile in time
GimBallFast-v2:
  <<: *residual
GimBallIce-v2:
  <<: *residual
# v3: the residual's size charged in training and PPO's updates held to a KL of 0.01
# (agents.residual.ModelBasedResidualCost: without them the residual left the oracle's level)
GimBallFast-v3:
  <<: *residual
  vec_env_wrapper: agents.residual.ModelBasedResidualSmall
  target_kl: 0.01
GimBallIce-v3:
  <<: *residual
  vec_env_wrapper: agents.residual.ModelBasedResidualSmall
  target_kl: 0.01
