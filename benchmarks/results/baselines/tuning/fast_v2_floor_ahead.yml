baseline: fast_v2_floor_ahead
env_id: GimBallFast-v2
env_kwargs:
  observe_floor_ahead: true
budget:
  trials: 20
  timesteps_per_trial: 300000
  validation_episodes_per_cell: 1
  seed: 0
sampler: optuna TPESampler
objective: validation success rate, ties broken by mean return
start:
  number: 0
  params:
    learning_rate: 0.0003
    n_epochs: 10
    batch_size: 256
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 1.0e-08
trials:
- number: 0
  params:
    learning_rate: 0.0003
    n_epochs: 10
    batch_size: 256
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 1.0e-08
  success: 0.777778
  return: 1412.81
- number: 1
  params:
    learning_rate: 0.00035384535909065536
    n_epochs: 5
    batch_size: 256
    gamma: 0.99
    gae_lambda: 0.9
    clip_range: 0.1
    ent_coef: 1.3222402845895915e-08
  success: 0.0
  return: 945.12
- number: 2
  params:
    learning_rate: 0.0006801737161546005
    n_epochs: 20
    batch_size: 128
    gamma: 0.99
    gae_lambda: 0.9
    clip_range: 0.2
    ent_coef: 2.5739712587324903e-05
  success: 0.0
  return: 816.7
- number: 3
  params:
    learning_rate: 0.00010442146944938355
    n_epochs: 5
    batch_size: 128
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.3
    ent_coef: 2.6374280606393165e-05
  success: 0.222222
  return: 1187.8
- number: 4
  params:
    learning_rate: 0.000274537398149403
    n_epochs: 5
    batch_size: 256
    gamma: 0.98
    gae_lambda: 0.95
    clip_range: 0.3
    ent_coef: 3.8247905243798514e-08
  success: 0.555556
  return: 1168.99
- number: 5
  params:
    learning_rate: 0.0006885649427795251
    n_epochs: 10
    batch_size: 128
    gamma: 0.99
    gae_lambda: 0.98
    clip_range: 0.3
    ent_coef: 2.5096243830717808e-05
  success: 0.0
  return: 904.06
- number: 6
  params:
    learning_rate: 0.00018424236126262682
    n_epochs: 20
    batch_size: 128
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.1
    ent_coef: 4.1691530571310753e-07
  success: 0.0
  return: 1111.75
- number: 7
  params:
    learning_rate: 0.0005434930841285982
    n_epochs: 5
    batch_size: 128
    gamma: 0.98
    gae_lambda: 0.98
    clip_range: 0.2
    ent_coef: 0.0019516959959177051
  success: 0.666667
  return: 1375.7
- number: 8
  params:
    learning_rate: 0.0004926421762678353
    n_epochs: 20
    batch_size: 128
    gamma: 0.995
    gae_lambda: 0.95
    clip_range: 0.3
    ent_coef: 3.5094298642809395e-05
  success: 0.0
  return: 498.01
- number: 9
  params:
    learning_rate: 0.00037525392964069817
    n_epochs: 5
    batch_size: 128
    gamma: 0.98
    gae_lambda: 0.95
    clip_range: 0.1
    ent_coef: 9.439687300068822e-08
  success: 0.444445
  return: 1354.39
- number: 10
  params:
    learning_rate: 0.0003620766569240947
    n_epochs: 10
    batch_size: 512
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 1.3632029743314784e-06
  success: 0.0
  return: 1011.86
- number: 11
  params:
    learning_rate: 0.0003678227959797864
    n_epochs: 10
    batch_size: 256
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.004306181641012651
  success: 0.444445
  return: 1352.65
- number: 12
  params:
    learning_rate: 0.0008718384120522251
    n_epochs: 5
    batch_size: 128
    gamma: 0.98
    gae_lambda: 0.98
    clip_range: 0.2
    ent_coef: 9.379383717557112e-05
  success: 0.111111
  return: 1379.22
- number: 13
  params:
    learning_rate: 0.0005809887271634517
    n_epochs: 10
    batch_size: 256
    gamma: 0.99
    gae_lambda: 0.9
    clip_range: 0.2
    ent_coef: 7.338316546034936e-07
  success: 0.0
  return: 947.44
- number: 14
  params:
    learning_rate: 0.00048669601964852505
    n_epochs: 20
    batch_size: 128
    gamma: 0.98
    gae_lambda: 0.98
    clip_range: 0.2
    ent_coef: 1.4376204160539767e-08
  success: 0.0
  return: 925.07
- number: 15
  params:
    learning_rate: 0.0003682044776375105
    n_epochs: 5
    batch_size: 128
    gamma: 0.98
    gae_lambda: 0.98
    clip_range: 0.1
    ent_coef: 0.00023706865433758336
  success: 0.0
  return: 1193.19
- number: 16
  params:
    learning_rate: 0.00024214572617322632
    n_epochs: 10
    batch_size: 256
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 1.6277809699592748e-08
  success: 0.0
  return: 1228.69
- number: 17
  params:
    learning_rate: 0.00023668123246531483
    n_epochs: 10
    batch_size: 256
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 1.6733562271570347e-06
  success: 0.0
  return: 1297.26
- number: 18
  params:
    learning_rate: 0.0006351149456435025
    n_epochs: 10
    batch_size: 256
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.0028189871382775576
  success: 0.0
  return: 1030.25
- number: 19
  params:
    learning_rate: 0.0008432817490100051
    n_epochs: 10
    batch_size: 256
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 1.4124348970566103e-08
  success: 0.0
  return: 1335.48
best:
  number: 0
  hyperparams:
    GimBallFast-v2:
      n_envs: 8
      n_timesteps: 1000000.0
      policy: MlpPolicy
      normalize: dict(norm_obs=True, norm_reward=True, gamma=0.99)
      n_steps: 512
      batch_size: 256
      gamma: 0.99
      gae_lambda: 0.95
      n_epochs: 10
      ent_coef: 1.0e-08
      learning_rate: 0.0003
      clip_range: 0.2
      max_grad_norm: 0.5
      vf_coef: 0.5
      policy_kwargs: dict(log_std_init=-1.0, ortho_init=True, activation_fn=nn.Tanh,
        net_arch=dict(pi=[128, 128], vf=[128, 128]))
