!!python/object/apply:collections.OrderedDict
- - - batch_size
    - 256
  - - buffer_size
    - 100000
  - - gamma
    - 0.98
  - - gradient_steps
    - 1
  - - learning_rate
    - 0.0003
  - - learning_starts
    - 1000
  - - n_envs
    - 1
  - - n_timesteps
    - 20000
  - - normalize
    - gamma: 0.98
      norm_obs: true
      norm_reward: true
  - - policy
    - MlpPolicy
  - - policy_kwargs
    - dict(net_arch=[64, 64])
  - - tau
    - 0.02
  - - train_freq
    - 1
