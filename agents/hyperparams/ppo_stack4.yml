# PPO with the last 4 observations stacked (the rl-zoo's frame_stack: VecFrameStack over the
# normalised observations): a blind policy with a short memory of how the ball answered its
# last commands. Otherwise agents/hyperparams/ppo.yml's entry.
#   python train.py --env-id GimBallIce-v0 --hyperparams agents/hyperparams/ppo_stack4.yml --env-kwargs slip_weight=30
GimBallIce-v0: &stack
  n_envs: 8
  n_timesteps: !!float 1e6
  frame_stack: 4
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
GimBallFast-v0:
  <<: *stack
GimBall-v0:
  <<: *stack
  n_timesteps: !!float 3e5
GimBallFast-v1:
  <<: *stack
GimBallIce-v1:
  <<: *stack
# v2: the v1 tasks with the progress reward following the profile in time
GimBallFast-v2:
  <<: *stack
GimBallIce-v2:
  <<: *stack
GimBallFast-v3:
  <<: *stack
GimBallIce-v3:
  <<: *stack
