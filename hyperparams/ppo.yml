# RL Zoo style: one entry per env id; everything but n_timesteps, policy, n_envs and
# normalize goes to the algorithm's constructor.
DrillString-v0:
  n_timesteps: 30000
  policy: MlpPolicy
  n_envs: 4
  normalize: true
  n_steps: 256
  batch_size: 128
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs:
    net_arch: [64, 64]
