!!python/object/apply:collections.OrderedDict
- - - batch_size
    - 128
  - - clip_range
    - 0.2
  - - ent_coef
    - 0.0
  - - gae_lambda
    - 0.95
  - - gamma
    - 0.98
  - - learning_rate
    - 0.0003
  - - n_envs
    - 4
  - - n_epochs
    - 10
  - - n_steps
    - 256
  - - n_timesteps
    - 80000
  - - normalize
    - gamma: 0.98
      norm_obs: true
      norm_reward: true
  - - policy
    - MlpLstmPolicy
  - - policy_kwargs
    - dict(lstm_hidden_size=32, n_lstm_layers=1, enable_critic_lstm=False, shared_lstm=True,
      net_arch=dict(pi=[64], vf=[64]))
