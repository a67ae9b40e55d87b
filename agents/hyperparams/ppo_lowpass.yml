# The ladder's PPO entry (agents/hyperparams/ppo.yml's GimBallFast-v3) with a low-pass filter
# between the policy and the robot (agents.action_filter.LowPassAction, below VecNormalize as the
# zoo's vec_env_wrapper): an experiment, not a rung (docs/baselines.md, "Told mu: what else was
# tried"). Told mu, seeds 0 and 1, 1 M steps:
#   python train.py --env-id GimBallFast-v3 --algo ppo --env-kwargs observe_friction=True --timesteps 1000000 --nthread 1 --seed S --hyperparams agents/hyperparams/ppo_lowpass.yml
GimBallFast-v3:
  n_envs: 8
  n_timesteps: !!float 1e6
  vec_env_wrapper: agents.action_filter.LowPassAction
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=True, gamma=0.99)"
  n_steps: 512
  batch_size: 256
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: lin_3e-4
  clip_range: 0.2
  max_grad_norm: 0.5
  vf_coef: 0.5
  policy_kwargs: "dict(log_std_init=-1.0, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[128, 128], vf=[128, 128]))"
