DrillString-v0:
  n_timesteps: 30000
  policy: MlpPolicy
  n_envs: 4
  normalize: true
  n_steps: 16
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 7.0e-4
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]
