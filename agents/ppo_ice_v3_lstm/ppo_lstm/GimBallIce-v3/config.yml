batch_size: 256
clip_range: 0.2
ent_coef: 0.0
gae_lambda: 0.95
gamma: 0.99
learning_rate: lin_3e-4
max_grad_norm: 0.5
n_envs: 8
n_epochs: 10
n_steps: 512
n_timesteps: 1000000
normalize: dict(norm_obs=True, norm_reward=True, gamma=0.99)
policy: MlpLstmPolicy
policy_kwargs: dict(log_std_init=-1.0, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[128,
  128], vf=[128, 128]), lstm_hidden_size=64, n_lstm_layers=1, enable_critic_lstm=False,
  shared_lstm=False)
vf_coef: 0.5
