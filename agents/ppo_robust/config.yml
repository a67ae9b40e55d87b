env_id: GimBall-v0
env_kwargs:
  contact_model:
  - point
  - patch
  friction:
  - 0.05
  - 1.0
  slip_weight: 30
  target_speed: 1.0
  max_curvature: 1.0
  observe_friction: true
hyperparams:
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
  policy_kwargs: dict(log_std_init=-1.0, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[128,
    128], vf=[128, 128]))
hyperparams_file: agents/hyperparams/ppo.yml
n_envs: 8
total_timesteps: 1500000
seed: 12
vec_env: dummy
resumed_from: null
command: python train.py --log-dir runs/fast_aware --no-progress --seed 12 --timesteps
  1500000 --env-kwargs 'contact_model=('"'"'point'"'"','"'"'patch'"'"')' 'friction=(0.05,1.0)'
  slip_weight=30 target_speed=1.0 max_curvature=1.0 observe_friction=True
