env_id: GimBallIce-v3
algo: ppo_lstm
ppo_resolved:
  policy: RecurrentActorCriticPolicy
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  target_kl: null
  normalize_advantage: true
  use_sde: false
  sde_sample_freq: -1
  learning_rate: linear from 0.0003 at the start to 0 at the end
  clip_range: 0.2
  policy_kwargs:
    log_std_init: -1.0
    ortho_init: true
    activation_fn: torch.nn.modules.activation.Tanh
    net_arch:
      pi:
      - 128
      - 128
      vf:
      - 128
      - 128
    lstm_hidden_size: 64
    n_lstm_layers: 1
    enable_critic_lstm: false
    shared_lstm: false
  normalize:
    norm_obs: true
    norm_reward: true
    clip_obs: 10.0
    clip_reward: 10.0
    gamma: 0.99
    epsilon: 1.0e-08
env_kwargs: {}
hyperparams:
  n_envs: 8
  n_timesteps: 1000000
  policy: MlpLstmPolicy
  normalize: dict(norm_obs=True, norm_reward=True, gamma=0.99)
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
  policy_kwargs: dict(log_std_init=-1.0, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[128,
    128], vf=[128, 128]), lstm_hidden_size=64, n_lstm_layers=1, enable_critic_lstm=False,
    shared_lstm=False)
hyperparams_file: agents/hyperparams/ppo_lstm.yml
n_envs: 8
total_timesteps: 1000000
seed: 0
vec_env: batch
resumed_from: null
resumed_at_timesteps: null
versions:
  python: 3.11.7
  gymnasium: 1.4.0
  mujoco: 4.2.0
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  torch: 2.13.0+cpu
  numpy: 2.4.6
overrides: null
trained_from:
  model: runs/baselines/fast_v3_lstm/s0-d9be980291e7/ppo_lstm/GimBallFast-v3_1/GimBallFast-v3.zip
  sha256: e72ff04259cb511ac949acfb02e5312ac992df46a534068d1427f2477735b1f9
  timesteps: 1003520
  stats: runs/baselines/fast_v3_lstm/s0-d9be980291e7/ppo_lstm/GimBallFast-v3_1/GimBallFast-v3/vecnormalize.pkl
  widened_to_frame_stack: null
command: python train.py --env-id GimBallIce-v3 --algo ppo_lstm --env-kwargs --timesteps
  1000000 --nthread 2 --seed 0 --hyperparams agents/hyperparams/ppo_lstm.yml --log-dir
  runs/baselines/ice_v3_lstm/s0-bcb2b713471b --trained-agent runs/baselines/fast_v3_lstm/s0-d9be980291e7/ppo_lstm/GimBallFast-v3_1/GimBallFast-v3.zip
  --no-progress
