baseline: fast_v3_told
env_id: GimBallFast-v3
env_kwargs:
  observe_friction: true
budget:
  trials: 6
  timesteps_per_trial: 1000000
  validation_episodes_per_cell: 1
  seed: 0
sampler: optuna TPESampler
objective: 'validation success rate (ties broken by mean return) and the trial''s
  CPU seconds; best: the cheapest trial of the Pareto front whose success is at least
  the entry''s (trial 0)'
start:
  number: 0
  params:
    n_envs: 8
    n_steps: 512
    batch_size: 256
    n_epochs: 10
    learning_rate: 0.0003
trials:
- number: 0
  params:
    n_envs: 8
    n_steps: 512
    batch_size: 256
    n_epochs: 10
    learning_rate: 0.0003
  success: 0.722222
  return: 328.84
  cpu_seconds: 377.1
  wall_seconds: 613.2
- number: 1
  params:
    n_envs: 16
    n_steps: 512
    batch_size: 2048
    n_epochs: 5
    learning_rate: 0.00046823892083856507
  success: 0.666667
  return: -134.68
  cpu_seconds: 279.2
  wall_seconds: 407.6
- number: 2
  params:
    n_envs: 16
    n_steps: 128
    batch_size: 512
    n_epochs: 5
    learning_rate: 0.0002636984791176975
  success: 0.0
  return: -1524.0
  cpu_seconds: 285.4
  wall_seconds: 430.3
- number: 3
  params:
    n_envs: 16
    n_steps: 512
    batch_size: 256
    n_epochs: 5
    learning_rate: 0.00012221634728708963
  success: 0.666667
  return: 244.95
  cpu_seconds: 291.2
  wall_seconds: 380.8
- number: 4
  params:
    n_envs: 8
    n_steps: 128
    batch_size: 256
    n_epochs: 10
    learning_rate: 0.00019661386853761192
  success: 0.0
  return: -1277.8
  cpu_seconds: 361.4
  wall_seconds: 383.1
- number: 5
  params:
    n_envs: 64
    n_steps: 64
    batch_size: 2048
    n_epochs: 3
    learning_rate: 0.0005946120272201709
  success: 0.111111
  return: -966.16
  cpu_seconds: 242.6
  wall_seconds: 243.6
pareto_front:
- 5
- 1
- 3
- 0
best:
  number: 0
  hyperparams:
    GimBallFast-v3:
      n_envs: 8
      n_timesteps: 1000000.0
      policy: MlpPolicy
      normalize: dict(norm_obs=True, norm_reward=True, gamma=0.99)
      n_steps: 512
      batch_size: 256
      gamma: 0.99
      gae_lambda: 0.95
      n_epochs: 10
      ent_coef: 0.0
      learning_rate: 0.0003
      clip_range: 0.2
      max_grad_norm: 0.5
      vf_coef: 0.5
      policy_kwargs: dict(log_std_init=-1.0, ortho_init=True, activation_fn=nn.Tanh,
        net_arch=dict(pi=[128, 128], vf=[128, 128]))
